// Fresnel: the mirror term weighted by F from a 1D table, and the two blend variants (reference
// solution). The uniforms and env_radiance() / env_irradiance() are declared for you.

vec3 fresnel(float c) {
    // c = 0 on texel 0's centre, c = 1 on the last one's
    float u = (clamp(c, 0.0, 1.0) * (u_fresnel_size - 1.0) + 0.5) / u_fresnel_size;
    return texture(u_fresnel, vec2(u, 0.5)).rgb;
}

vec3 shade(vec3 n, vec3 v) {
    n = normalize(n);
    vec3 F = fresnel(dot(n, v));                       // n·v: the mirror's own cosine
    vec3 Lm = env_radiance(reflect(-v, n));
    vec3 Ld = u_diffuse * env_irradiance(n);
    return u_variant == 0 ? F * Lm + Ld : F * Lm + (1.0 - F) * Ld;
}
