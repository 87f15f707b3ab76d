// GL 1.2 fragment stage for a 1D lookup table indexed by an interpolated texture coordinate:
// Cf = primary + specular * T(s), i.e. GL_MODULATE of the texel by the specular colour, then GL_ADD.
uniform sampler2D u_table;      // a W×1 GL_LUMINANCE texture: the table, GL_LINEAR, GL_CLAMP_TO_EDGE
uniform vec3 u_specular;

in vec3 v_primary;
in vec2 v_texcoord0;
out vec4 frag_color;

void main() {
    vec3 texel = vec3(texture(u_table, v_texcoord0).r);   // luminance: L -> (L, L, L)
    frag_color = vec4(texenv_add(v_primary, texenv_modulate(u_specular, texel)), 1.0);
}
