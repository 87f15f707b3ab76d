// Torrance–Sparrow as two tables: my GLSL part.
// F, D and G evaluated per pixel from u_roughness and u_eta, no tables.
const float PI = 3.14159265358979;

float fresnel(float c, float eta) {
    c = clamp(c, 0.0, 1.0);
    float g = sqrt(eta * eta - 1.0 + c * c);
    float a = (g - c) / (g + c);
    float b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    return 0.5 * a * a * (1.0 + b * b);
}

float beckmann(float c, float m) {
    if (c <= 0.0) return 0.0;
    float c2 = c * c;
    return exp(-(1.0 - c2) / (c2 * m * m)) / (m * m * c2 * c2);
}

float g1(float c, float k) {
    return c / (c * (1.0 - k) + k);
}

vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    vec3 h = l + v;
    h = dot(h, h) > 1e-12 ? normalize(h) : vec3(0.0);
    float ca = dot(n, l), cb = dot(n, v), cd = dot(n, h), ct = dot(h, l);
    float spec = 0.0;
    if (ca > 0.0 && cb > 0.0) {
        float k = u_roughness * sqrt(2.0 / PI);
        // G1(β)/(π cos β) = 1/(π (cos β (1 - k) + k)): no division by cos β
        spec = fresnel(ct, u_eta) * beckmann(cd, u_roughness) * g1(ca, k)
             / (PI * (cb * (1.0 - k) + k));
    }
    return u_ambient + u_light_color * (u_diffuse * max(ca, 0.0) + u_specular * spec);
}
