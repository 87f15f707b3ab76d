// The lesson's per-pixel entry point: the student's map_normal() on the interpolated (not
// normalised) normal and tangent, then the pixel-texture tables at that normal's cosines; or,
// for a debug view (u_output), that normal, the tangent or the tables' coordinates as colours.
uniform int u_output;           // 0 shade, 1 the normal, 2 the tangent (darker: w < 0), 3 coords
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;
out vec4 frag_color;

void main() {
    vec3 n = map_normal(v_normal, v_tangent, v_uv);
    vec3 c = u_output == 0 ? pixel_texture(n)
           : u_output == 1 ? 0.5 * n + 0.5
           : u_output == 2 ? (0.5 * normalize(v_tangent.xyz) + 0.5) * (v_tangent.w < 0.0 ? 0.5 : 1.0)
           : clamp(pixel_texture_coords(n), 0.0, 1.0);
    frag_color = vec4(c, 1.0);
}
