// Fresnel: your GLSL part. Read lessons/fresnel/README.md first. Do not add a #version line.
// Declared for you: u_fresnel (the table, u_fresnel_size texels in one row, RGB), u_fresnel_size,
// u_variant (0: L = F·Lm + Ld, 1: L = F·Lm + (1 - F)·Ld), u_diffuse (k_d), and
// vec3 env_radiance(vec3 r) (the environment seen along r) and vec3 env_irradiance(vec3 n)
// (the irradiance about n over π).
//
// n: interpolated surface normal (not normalised!), v: unit vector towards the viewer.
vec3 shade(vec3 n, vec3 v) {
    return vec3(0.0);      // TODO: F·Lm plus the diffuse term, as u_variant says
}
