// The per-pixel analytic path, for the speed-against-error benchmark: the same π-form
// Torrance–Sparrow as playground.brdf, evaluated in float32 per pixel without tables.
const float PI = 3.14159265358979;

float fresnel(float c, float eta) {
    c = clamp(c, 0.0, 1.0);
    float g = sqrt(eta * eta - 1.0 + c * c);
    float a = (g - c) / (g + c), b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    return c > 0.0 ? 0.5 * a * a * (1.0 + b * b) : 1.0;
}

float beckmann(float c, float m) {
    if (c <= 0.0) return 0.0;
    float c2 = c * c;
    return exp(-(1.0 - c2) / (c2 * m * m)) / (m * m * c2 * c2);
}

vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    vec3 h = l + v;
    h = dot(h, h) > 1e-12 ? normalize(h) : vec3(0.0);
    float ca = dot(n, l), cb = dot(n, v);
    float spec = 0.0;
    if (ca > 0.0 && cb > 0.0) {
        float k = u_roughness * sqrt(2.0 / PI);
        float g1a = ca / (ca * (1.0 - k) + k);
        spec = fresnel(dot(h, l), u_eta) * beckmann(dot(n, h), u_roughness)
             * g1a / (PI * (cb * (1.0 - k) + k));
    }
    return u_ambient + u_light_color * (u_diffuse * max(ca, 0.0) + u_specular * spec);
}
