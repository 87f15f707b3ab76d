// Glossy reflection and transmission from prefiltered environment maps (reference solution).
// Declared for you (shaders/uniforms.glsl): PI, u_samples, u_eta, u_transmissive, u_thin,
// u_albedo, hammersley(), env_lod(), source_texel_solid_angle(), fresnel_table(),
// glossy_reflection(), glossy_transmission(), diffuse().

// The normalised Phong lobe at the cosine c to its axis: (n + 1)/(2π) · max(c, 0)^n.
float phong_lobe(float c, float n) {
    return c > 0.0 ? (n + 1.0) / (2.0 * PI) * pow(c, n) : 0.0;
}

// A direction about +z drawn with the density phong_lobe(cos θ, n): cos θ = u.x^(1/(n + 1)),
// φ = 2π u.y.
vec3 sample_lobe(vec2 u, float n) {
    float c = pow(u.x, 1.0 / (n + 1.0));
    float s = sqrt(max(1.0 - c * c, 0.0));
    float phi = 2.0 * PI * u.y;
    return vec3(s * cos(phi), s * sin(phi), c);
}

// The source mip level for one of `count` samples of density pdf (per steradian) where a
// level-0 texel covers texel_omega: each sample stands for 1/(count·pdf) sr, a level-L texel
// for 4^L texel_omega, so L = ½ log2(1/(count·pdf·texel_omega)), never below 0.
float sample_lod(float pdf, int count, float texel_omega) {
    return max(0.5 * log2(1.0 / (float(count) * pdf * texel_omega)), 0.0);
}

// P_n(r) = ∫ L(ω) phong_lobe(ω·r, n) dω by filtered importance sampling: u_samples directions
// drawn from the lobe about r, each looked up at the mip level of its share of the lobe.
vec3 prefilter(vec3 r, float n) {
    vec3 w = normalize(r);
    vec3 a = abs(w.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 u = normalize(cross(a, w)), v = cross(w, u);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < u_samples; ++i) {
        vec2 h = hammersley(i, u_samples);
        vec3 l = sample_lobe(h, n);
        vec3 d = l.x * u + l.y * v + l.z * w;                // unit: u, v, w are orthonormal
        // phong_lobe(l.z, n) without its pow(): cos θ^(n+1) = h.x, so cos θ^n = h.x / cos θ
        float pdf = (n + 1.0) / (2.0 * PI) * h.x / l.z;
        float lod = sample_lod(pdf, u_samples, source_texel_solid_angle(d));
        sum += env_lod(d, lod);
    }
    return sum / float(u_samples);
}

// n: unit normal on the viewer's side, v: unit vector towards the viewer. Glossy reflection
// along r weighted by Fresnel's F, and below it, weighted by 1 - F, the glossy transmission
// along the refracted direction (glass) or the diffuse albedo (an opaque coated object).
vec3 shade(vec3 n, vec3 v) {
    vec3 r = reflect(-v, n);
    float F = fresnel_table(dot(n, v));
    vec3 below;
    if (u_transmissive == 1) {
        vec3 t = u_thin == 1 ? -v : refract(-v, n, 1.0 / u_eta);
        below = glossy_transmission(t);
    } else {
        below = u_albedo * diffuse(n);
    }
    return F * glossy_reflection(r) + (1.0 - F) * below;
}
