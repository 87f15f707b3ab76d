// Torrance–Sparrow as two tables: your GLSL part. Read lessons/torrance-sparrow/README.md first.
// u_t1, u_t2, u_t1_size, u_t2_size, u_roughness, u_eta, u_ambient, u_diffuse, u_specular and
// u_light_color are declared for you. Do not add a #version line.
//
// n: interpolated normal (not normalised), l: unit vector to the light, v: unit vector to the viewer.
vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    float ca = max(dot(n, l), 0.0);
    return u_ambient + u_light_color * u_diffuse * ca;   // TODO: add T1 * T2
}
