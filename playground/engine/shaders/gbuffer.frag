// Not a 1999 stage: per-pixel surface data for float64 references computed in numpy.
// u_what = 0: the interpolated normal, normalised (w = 1 where covered); 1: the world position.
uniform int u_what;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    frag_color = u_what == 0 ? vec4(normalize(v_normal), 1.0) : vec4(v_position, 1.0);
}
