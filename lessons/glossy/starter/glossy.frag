// Glossy reflection and transmission: your GLSL part. Read lessons/glossy/README.md first. Do not
// add a #version line. Declared for you (shaders/uniforms.glsl): PI, u_samples, u_eta,
// u_transmissive, u_thin, u_albedo, hammersley(i, count), env_lod(d, lod),
// source_texel_solid_angle(d), fresnel_table(c), glossy_reflection(d), glossy_transmission(d),
// diffuse(n). Keep the five signatures.

// The normalised Phong lobe at the cosine c to its axis: (n + 1)/(2π) · max(c, 0)^n.
float phong_lobe(float c, float n) {
    return 0.0;             // TODO
}

// A direction about +z drawn with the density phong_lobe(cos θ, n), from u in [0, 1)²:
// cos θ = u.x^(1/(n + 1)), φ = 2π u.y.
vec3 sample_lobe(vec2 u, float n) {
    return vec3(0.0, 0.0, 1.0);     // TODO
}

// The source mip level for one of `count` samples drawn with density pdf (per steradian), where
// one level-0 source texel covers texel_omega steradians: ½ log2(Ω_sample / Ω_texel), >= 0.
float sample_lod(float pdf, int count, float texel_omega) {
    return 0.0;             // TODO
}

// P_n(r) = ∫ L(ω) phong_lobe(ω·r, n) dω: u_samples samples of the lobe about r, each looked up
// with env_lod() at its mip level.
vec3 prefilter(vec3 r, float n) {
    return env_lod(r, 0.0); // TODO: the mirror lookup is not a glossy one
}

// n: unit normal on the viewer's side, v: unit vector towards the viewer.
vec3 shade(vec3 n, vec3 v) {
    return glossy_reflection(reflect(-v, n));   // TODO: Fresnel, and what lies below
}
