// The lesson's per-pixel entry point: hands the interpolated (NOT normalised) normal (or a
// sphere's exact one, surface.glsl), the direction to the light and the direction to the
// viewer to the student's shade().
uniform vec3 u_light_dir;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    vec3 v = to_viewer(p);
    frag_color = vec4(shade(n, u_light_dir, v), 1.0);
}
