// The lesson's per-pixel entry point: hands the interpolated (NOT normalised) normal (or a
// sphere's exact one, surface.glsl) and the direction to the viewer to the student's shade().

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    vec3 v = to_viewer(p);
    frag_color = vec4(shade(n, v), 1.0);
}
