// GL 1.2/1.3 vertex stage with automatic texture-coordinate generation for environment maps:
// glTexGen(GL_S/T/R, GL_TEXTURE_GEN_MODE, GL_REFLECTION_MAP, GL_SPHERE_MAP or GL_NORMAL_MAP) on
// unit 0, then the texture matrix (glMatrixMode(GL_TEXTURE)) applied to (s, t, r, 1); unit 1 takes
// the application's own per-vertex coordinate (glMultiTexCoord2f) through its texture matrix.
// Everything in eye space, with the eye at its origin, as GL's texgen always assumes; the result
// is interpolated linearly and divided by q per fragment (see texture_proj.frag): the 1999
// pipeline exactly.
in vec3 a_position;
in vec3 a_normal;
in vec2 a_texcoord1;             // unit 1's coordinate, computed per vertex by the application

uniform mat4 u_view_projection;
uniform mat4 u_view;             // world -> eye: the modelview matrix of a scene with no model transform
uniform int u_texgen_mode;       // 0: GL_REFLECTION_MAP, 1: GL_SPHERE_MAP, 2: GL_NORMAL_MAP
uniform mat4 u_texture_matrix;   // applied to (s, t, r, 1), GL's texture matrix for unit 0
uniform mat4 u_texture_matrix1;  // unit 1's, applied to (s1, t1, 0, 1)
// glColor4f's alpha per vertex, as the application would compute it on the CPU: 1 where
// dot(plane.xyz, r) + plane.w >= 0 for the eye-space reflection vector r, else 0; a zero plane
// gives 1 everywhere. The paraboloid passes use it to drop the triangles around a half's
// singular point (see lessons/envmaps/README.md).
uniform vec4 u_vertex_alpha_plane;

out vec4 v_texcoord0;            // (s, t, r, q) after the texture matrix
out vec4 v_texcoord1;
out vec3 v_primary;
out float v_alpha;

void main() {
    vec3 p = (u_view * vec4(a_position, 1.0)).xyz;
    vec3 n = normalize(mat3(u_view) * a_normal);   // a rotation: no inverse transpose needed
    vec3 u = normalize(p);                          // eye -> vertex
    vec3 r = u - 2.0 * dot(n, u) * n;               // GL's reflection vector, away from the surface
    vec4 gen;
    if (u_texgen_mode == 1) {
        float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
        gen = vec4(r.x / m + 0.5, r.y / m + 0.5, 0.0, 1.0);   // GL_SPHERE_MAP (s, t)
    } else {
        gen = vec4(u_texgen_mode == 2 ? n : r, 1.0);    // GL_NORMAL_MAP or GL_REFLECTION_MAP
    }
    v_texcoord0 = u_texture_matrix * gen;
    v_texcoord1 = u_texture_matrix1 * vec4(a_texcoord1, 0.0, 1.0);
    v_primary = vec3(1.0);                          // lighting off, glColor4f(1, 1, 1, alpha)
    v_alpha = u_vertex_alpha_plane == vec4(0.0) ? 1.0
            : (dot(u_vertex_alpha_plane.xyz, r) + u_vertex_alpha_plane.w >= 0.0 ? 1.0 : 0.0);
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
