// Not a 1999 stage: per-pixel surface data for float64 references computed in numpy.
// u_what = 0: the interpolated normal, normalised (w = 1 where covered); 1: the world position
// (both a sphere's exact ones where the scene asks, surface.glsl).
uniform int u_what;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    frag_color = u_what == 0 ? vec4(normalize(n), 1.0) : vec4(p, 1.0);
}
