// GL 1.2 fixed-function lighting for one directional light (GL_LIGHT0 with w = 0), diffuse only:
// the specular part comes from a texture, which is the point of the paper.
uniform vec3 u_light_dir;       // towards the light, unit length
uniform vec3 u_light_color;
uniform vec3 u_diffuse;         // GL_DIFFUSE material colour
uniform vec3 u_ambient;         // GL_LIGHT_MODEL_AMBIENT * GL_AMBIENT

vec3 ff_lighting(vec3 n) {
    return u_ambient + u_diffuse * u_light_color * max(dot(normalize(n), u_light_dir), 0.0);
}
