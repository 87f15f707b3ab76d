// Declared for the student's functions by the lesson (do not redeclare them in glossy.frag).
const float PI = 3.14159265358979;
uniform int u_samples;          // prefilter(): how many lobe samples to take
uniform float u_eta;            // shade(): n_far / n_near, the glass behind the surface (> 1)
uniform int u_transmissive;     // shade(): 1 glass (glossy transmission), 0 opaque (diffuse below)
uniform int u_thin;             // shade(): 1 a thin plate: light passes straight on, along -v
uniform vec3 u_albedo;          // shade(): the diffuse albedo under an opaque object's coat

// The i-th of `count` points of the Hammersley set in [0, 1)²: ((i + ½)/count, radical inverse
// of i in base 2), evenly spread, the same every run.
vec2 hammersley(int i, int count) {
    uint b = uint(i);
    b = (b << 16u) | (b >> 16u);
    b = ((b & 0x55555555u) << 1u) | ((b & 0xAAAAAAAAu) >> 1u);
    b = ((b & 0x33333333u) << 2u) | ((b & 0xCCCCCCCCu) >> 2u);
    b = ((b & 0x0F0F0F0Fu) << 4u) | ((b & 0xF0F0F0F0u) >> 4u);
    b = ((b & 0x00FF00FFu) << 8u) | ((b & 0xFF00FF00u) >> 8u);
    return vec2((float(i) + 0.5) / float(count), float(b) * 2.3283064365386963e-10);
}

// A dual-paraboloid lookup (the envmaps lesson's map): front half r_z >= 0, both halves
// (s, t) = ½ (r_x, r_y)/(1 + |r_z|) + ½; d need not be unit length. The map is a texture
// array (layer 0 the front half, layer 1 the back): one lookup reaches either half, where a
// branch between two textures would sample both on llvmpipe (it runs both sides, masked).
vec3 paraboloid_lookup(sampler2DArray halves, vec3 d, float lod) {
    d = normalize(d);
    vec2 st = 0.5 * d.xy / (1.0 + abs(d.z)) + 0.5;
    return textureLod(halves, vec3(st, d.z >= 0.0 ? 0.0 : 1.0), lod).rgb;
}

// The source environment prefilter() samples: a dual-paraboloid map, u_source_res² a half,
// mip-mapped (each level the 2 × 2 mean of the one above; the guard band past the rim repeats
// what lies behind it, so a lookup near the seam is seamless at every level).
uniform sampler2DArray u_source;
uniform float u_source_res;
vec3 env_lod(vec3 d, float lod) { return paraboloid_lookup(u_source, d, lod); }
// One half of the source as an image, (s, t) in [0, 1]² (half_ 0 front, 1 back).
vec3 source_half(int half_, vec2 st, float lod) {
    return textureLod(u_source, vec3(st, float(half_)), lod).rgb;
}
// The solid angle of one level-0 source texel seen along the unit d: 4 (1 + |d_z|)² / res².
float source_texel_solid_angle(vec3 d) {
    float k = 1.0 + abs(d.z);
    return 4.0 * k * k / (u_source_res * u_source_res);
}

// Fresnel's reflectance of the dielectric at c = n·v, from a table made for u_eta (the
// fresnel lesson's table: entry i of N at c = i/(N - 1), read at texel centres).
uniform sampler2D u_fresnel;
uniform float u_fresnel_size;
float fresnel_table(float c) {
    float x = (clamp(c, 0.0, 1.0) * (u_fresnel_size - 1.0) + 0.5) / u_fresnel_size;
    return texture(u_fresnel, vec2(x, 0.5)).r;
}

#ifdef PROBE
// The checker's probe: smooth analytic stand-ins for the three maps, each different and odd in
// every axis, so that a lookup with the wrong vector or into the wrong map shows; NaN along a
// zero vector.
vec3 probe_nan() { return vec3(uintBitsToFloat(0x7fc00000u)); }
vec3 glossy_reflection(vec3 d) {
    if (dot(d, d) < 0.25) return probe_nan();
    return vec3(1.2 + 0.8 * d.x + 0.3 * d.y * d.z, 0.9 + 0.6 * d.y - 0.2 * d.x * d.x,
                0.7 + 0.5 * d.z + 0.25 * d.x * d.y);
}
vec3 glossy_transmission(vec3 d) {
    if (dot(d, d) < 0.25) return probe_nan();
    return vec3(0.8 - 0.5 * d.z + 0.2 * d.x, 1.1 + 0.4 * d.x * d.z - 0.3 * d.y,
                0.9 + 0.6 * d.y + 0.1 * d.z);
}
vec3 diffuse(vec3 n) {
    if (dot(n, n) < 0.25) return probe_nan();
    return vec3(0.5 + 0.3 * n.y, 0.6 - 0.2 * n.x, 0.4 + 0.25 * n.z - 0.1 * n.y);
}
#else
// The scene's prefiltered maps, made by your prefilter() for the scene's exponents: paraboloid
// halves, or cube maps where the lesson compiles with CUBE_MAPS (one kind a pipeline, so no
// pixel samples both). Looked up along a direction (any length).
#ifdef CUBE_MAPS
uniform samplerCube u_reflection_cube, u_transmission_cube, u_diffuse_cube;
vec3 glossy_reflection(vec3 d) { return textureLod(u_reflection_cube, d, 0.0).rgb; }
vec3 glossy_transmission(vec3 d) { return textureLod(u_transmission_cube, d, 0.0).rgb; }
vec3 diffuse(vec3 n) { return textureLod(u_diffuse_cube, n, 0.0).rgb; }
#else
uniform sampler2DArray u_reflection_map, u_transmission_map, u_diffuse_map;   // halves
vec3 glossy_reflection(vec3 d) { return paraboloid_lookup(u_reflection_map, d, 0.0); }
vec3 glossy_transmission(vec3 d) { return paraboloid_lookup(u_transmission_map, d, 0.0); }
vec3 diffuse(vec3 n) {            // the map of exponent 1: E(n)/π, a white Lambertian surface
    return paraboloid_lookup(u_diffuse_map, n, 0.0);
}
#endif
#endif
