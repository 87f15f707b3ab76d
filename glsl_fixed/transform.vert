// GL 1.2 vertex stage: the modelview-projection transform, per-vertex lighting (see lighting.glsl),
// and a texture matrix applied to each of two per-vertex texture coordinates computed in software
// (glMultiTexCoord2f for units 0 and 1). Outputs are interpolated linearly across each triangle,
// exactly what the 1999 rasteriser did.
in vec3 a_position;
in vec3 a_normal;
in vec2 a_uv;
in vec2 a_texcoord0;            // unit 0 (a 1D coordinate leaves t = 0)
in vec2 a_texcoord1;            // unit 1

uniform mat4 u_view_projection;
uniform vec4 u_texture_matrix0; // glMatrixMode(GL_TEXTURE), diagonal: (s, t) * xy + zw
uniform vec4 u_texture_matrix1;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out vec2 v_texcoord0;
out vec2 v_texcoord1;
out vec3 v_primary;             // the primary (vertex) colour

void main() {
    v_position = a_position;
    v_normal = a_normal;
    v_uv = a_uv;
    v_texcoord0 = a_texcoord0 * u_texture_matrix0.xy + u_texture_matrix0.zw;
    v_texcoord1 = a_texcoord1 * u_texture_matrix1.xy + u_texture_matrix1.zw;
    v_primary = ff_lighting(a_normal);
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
