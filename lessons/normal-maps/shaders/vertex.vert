// The 1999 per-vertex path: the colour matrix applied to each vertex's normal (GL computed
// texture coordinates per vertex only), interpolated across each triangle. No map: a vertex
// has one normal, so the map's detail between vertices cannot show.
in vec3 a_position;
in vec3 a_normal;
uniform mat4 u_view_projection;
out vec3 v_coords;

void main() {
    v_coords = pixel_texture_coords(normalize(a_normal));
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
