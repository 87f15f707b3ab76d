// GL 1.2, one texture unit in GL_MODULATE: Cf = primary * T(s, t). Combined with earlier passes
// by framebuffer blending (see playground.passes.MULTIPLY, ADD).
uniform sampler2D u_unit0;      // a GL_LUMINANCE table, GL_LINEAR, GL_CLAMP_TO_EDGE

in vec3 v_primary;
in vec2 v_texcoord0;
out vec4 frag_color;

void main() {
    frag_color = vec4(texenv_modulate(v_primary, vec3(texture(u_unit0, v_texcoord0).r)), 1.0);
}
