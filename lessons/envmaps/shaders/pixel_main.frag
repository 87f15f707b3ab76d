// The lesson's per-pixel entry point (the modern path): the reflection vector and the map lookup
// per fragment, with the student's reflect_dir(), paraboloid_st() and sphere_st(). Compiled with
// "#define MAP_KIND 0/1/2" (sphere, cube, paraboloid): only the sampler the scene's map needs
// exists, since GL forbids a 2D and a cube sampler on one texture unit.
uniform mat3 u_world_to_map;     // the map's frame: a sphere map's eye space, else the world

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

#if MAP_KIND == 0
uniform sampler2D u_sphere;
#elif MAP_KIND == 1
uniform samplerCube u_cube;
#else
uniform sampler2D u_front;
uniform sampler2D u_back;
#endif

void main() {
    vec3 n = v_normal, q = v_position;
    surface(n, q);                          // glsl_fixed/surface.glsl
    n = normalize(n);
    vec3 v = to_viewer(q);
    vec3 r = u_world_to_map * reflect_dir(n, v);
    // textureLod: no mipmaps, and no implicit derivatives inside the branches below
#if MAP_KIND == 0
    vec3 p = vec3(sphere_st(r), 0.0);
    vec3 c = textureLod(u_sphere, p.xy, 0.0).rgb;
#elif MAP_KIND == 1
    vec3 p = r;
    vec3 c = textureLod(u_cube, r, 0.0).rgb;
#else
    vec3 p = paraboloid_st(r);
    vec3 c = p.z < 0.5 ? textureLod(u_front, p.xy, 0.0).rgb : textureLod(u_back, p.xy, 0.0).rgb;
#endif
    // a lookup at NaN coordinates returns some texel, silently: show it as the NaN it is
    bool bad = any(isnan(p)) || any(isinf(p)) || any(isnan(r));
    frag_color = bad ? vec4(uintBitsToFloat(0x7fc00000u)) : vec4(c, 1.0);
}
