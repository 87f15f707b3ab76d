// GL 1.2 + ARB_multitexture, single pass: two texture units in GL_MODULATE, so
// Cf = primary * T0(s0, t0) * T1(s1, t1), then GL_RGB_SCALE (ARB_texture_env_combine; 1, 2 or 4
// per unit on 1999 hardware, so up to 16 for two units) to restore tables stored scaled down.
uniform sampler2D u_unit0;      // GL_LUMINANCE tables, GL_LINEAR, GL_CLAMP_TO_EDGE
uniform sampler2D u_unit1;
uniform float u_rgb_scale;

in vec3 v_primary;
in vec2 v_texcoord0;
in vec2 v_texcoord1;
out vec4 frag_color;

void main() {
    vec3 c = texenv_modulate(v_primary, vec3(texture(u_unit0, v_texcoord0).r));
    c = texenv_modulate(c, vec3(texture(u_unit1, v_texcoord1).r));
    frag_color = vec4(c * u_rgb_scale, 1.0);
}
