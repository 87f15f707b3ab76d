// Refraction: Snell's law, the exact Fresnel term with total internal reflection, and the
// single-interface lookup (reference solution). u_eta and env_radiance() are declared for you.

// The transmitted direction for v (unit, towards the viewer) at a surface with unit normal n on
// v's side, eta = n_far / n_near; vec3(0.0) under total internal reflection.
vec3 refract_dir(vec3 v, vec3 n, float eta) {
    return refract(v, n, 1.0 / eta);
}

// Unpolarised reflectance (R_s + R_p)/2 at cosine c = n·v; 1 under total internal reflection.
float fresnel(float c, float eta) {
    float k = 1.0 - (1.0 - c * c) / (eta * eta);
    if (k <= 0.0) return 1.0;
    float ct = sqrt(k);
    float rs = (c - eta * ct) / (c + eta * ct);
    float rp = (eta * c - ct) / (eta * c + ct);
    return 0.5 * (rs * rs + rp * rp);
}

vec3 shade(vec3 n, vec3 v) {
    vec3 r = reflect(-v, n);
    vec3 t = refract_dir(v, n, u_eta);
    if (t == vec3(0.0)) return env_radiance(r);         // total internal reflection: F = 1
    float F = fresnel(dot(n, v), u_eta);
    return F * env_radiance(r) + (1.0 - F) * env_radiance(t);
}
