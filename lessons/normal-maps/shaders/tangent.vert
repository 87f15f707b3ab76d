// The lesson's vertex stage: positions, the mesh's normal and UV, and the student's tangent
// frame (xyz, w = handedness) per vertex, interpolated across each triangle; UVs scaled by the
// scene's [map] uv_scale (a negative scale mirrors).
in vec3 a_position;
in vec3 a_normal;
in vec2 a_uv;
in vec4 a_tangent;
uniform mat4 u_view_projection;
uniform vec2 u_uv_scale;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_uv;

void main() {
    v_normal = a_normal;
    v_tangent = a_tangent;
    v_uv = a_uv * u_uv_scale;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
