// Not a 1999 stage: the checker's helper buffer of per-pixel n·l, n·v and coverage, used to say
// where an error sits (silhouette, grazing light, highlight).
uniform vec3 u_light_dir;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    n = normalize(n);
    vec3 v = to_viewer(p);
    frag_color = vec4(dot(n, u_light_dir), dot(n, v), 1.0, 1.0);
}
