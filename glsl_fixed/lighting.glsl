// GL 1.2 per-vertex colour: fixed-function lighting for one directional light (GL_LIGHT0, w = 0),
// diffuse only (the specular part comes from textures, which is the point of the paper), or,
// with lighting disabled, the current colour (glColor). Either way clamped to [0, 1], as GL does.
uniform vec3 u_light_dir;       // towards the light, unit length
uniform vec3 u_light_color;
uniform vec3 u_diffuse;         // GL_DIFFUSE material colour
uniform vec3 u_ambient;         // GL_LIGHT_MODEL_AMBIENT * GL_AMBIENT
uniform int u_lighting_disabled;  // 0: glEnable(GL_LIGHTING) (the default); 1: glDisable
uniform vec3 u_color;           // glColor3f, used when lighting is disabled

vec3 ff_lighting(vec3 n) {
    vec3 c = u_lighting_disabled == 1 ? u_color
           : u_ambient + u_diffuse * u_light_color * max(dot(normalize(n), u_light_dir), 0.0);
    return clamp(c, 0.0, 1.0);
}
