// GL 1.2 texture environment functions (glTexEnv GL_TEXTURE_ENV_MODE).
// Cf is the incoming fragment colour, Ct the texel; 8-bit textures and framebuffers clamp to [0, 1]
// by their format, so these functions do not clamp.
vec3 texenv_modulate(vec3 cf, vec3 ct) { return cf * ct; }   // GL_MODULATE
vec3 texenv_add(vec3 cf, vec3 ct)      { return cf + ct; }   // GL_ADD (EXT_texture_env_add)
vec3 texenv_replace(vec3 cf, vec3 ct)  { return ct; }        // GL_REPLACE
