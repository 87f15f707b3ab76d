// GL 1.2 with texturing disabled: Cf = primary. With glBlendFunc(GL_ONE, GL_ONE) this is the
// additive diffuse pass; with glBlendFunc(GL_DST_COLOR, GL_ONE) and primary = 1 it doubles
// the framebuffer (fb * 1 + fb), the multipass way to scale results up by powers of two.
in vec3 v_primary;
out vec4 frag_color;

void main() {
    frag_color = vec4(v_primary, 1.0);
}
