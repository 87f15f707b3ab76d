// The lesson's per-pixel entry point: the student's map_normal() on the interpolated (not
// normalised) normal and tangent, then the pixel-texture tables at that normal's cosines.
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;
out vec4 frag_color;

void main() {
    frag_color = vec4(pixel_texture(map_normal(v_normal, v_tangent, v_uv)), 1.0);
}
