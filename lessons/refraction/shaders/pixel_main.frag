// The lesson's per-pixel entry point (the paper's single interface): the unit normal, turned to
// face the viewer where an interpolated normal points away at a silhouette (it is then made
// perpendicular to v: grazing), and the direction to the viewer, to the student's shade().
uniform vec3 u_eye;
uniform vec3 u_forward;
uniform int u_orthographic;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p, u_eye, u_forward, u_orthographic);     // glsl_fixed/surface.glsl
    vec3 v = u_orthographic == 1 ? -u_forward : normalize(u_eye - p);
    n = normalize(n);
    if (dot(n, v) < 0.0) n = gl_FrontFacing ? normalize(n - dot(n, v) * v) : -n;
    frag_color = vec4(shade(n, v), 1.0);
}
