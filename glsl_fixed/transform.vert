// GL 1.2 vertex stage: the modelview-projection transform, per-vertex lighting (see lighting.glsl),
// and the texture matrix applied to a per-vertex texture coordinate computed in software.
// Outputs are interpolated linearly across each triangle, exactly what the 1999 rasteriser did.
in vec3 a_position;
in vec3 a_normal;
in vec2 a_uv;
in float a_texcoord;            // glTexCoord1f: one software-computed coordinate per vertex

uniform mat4 u_view_projection;
uniform vec2 u_texture_matrix;  // glMatrixMode(GL_TEXTURE): s' = scale * s + bias

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out float v_texcoord;
out vec3 v_primary;             // the primary (vertex) colour

void main() {
    v_position = a_position;
    v_normal = a_normal;
    v_uv = a_uv;
    v_texcoord = u_texture_matrix.x * a_texcoord + u_texture_matrix.y;
    v_primary = ff_lighting(a_normal);
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
