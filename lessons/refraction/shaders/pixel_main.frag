// The lesson's per-pixel entry point (the paper's single interface): the unit normal, turned to
// face the viewer where an interpolated normal points away at a silhouette (it is then made
// perpendicular to v: grazing), and the direction to the viewer, to the student's shade().
uniform int u_output;           // 0 shade(); debug views: 1 refract_dir() as (t + 1)/2 (black
                                // under TIR), 2 fresnel(n·v) as grey

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    vec3 v = to_viewer(p);
    n = normalize(n);
    if (dot(n, v) < 0.0) n = gl_FrontFacing ? normalize(n - dot(n, v) * v) : -n;
    vec3 t = refract_dir(v, n, u_eta);
    vec3 c = u_output == 0 ? shade(n, v)
           : u_output == 1 ? (t == vec3(0.0) ? vec3(0.0) : 0.5 * t + 0.5)
           : vec3(fresnel(max(dot(n, v), 0.0), u_eta));
    frag_color = vec4(c, 1.0);
}
