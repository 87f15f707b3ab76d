// lookup.frag: reflection vector and environment-map coordinates (reference solution)
// All vectors point away from the surface and are unit length: n the normal, v towards the viewer.

// The mirror direction of v about n: r = 2 (n·v) n − v. GLSL's reflect(I, N) wants the incident
// vector I = −v, so reflect(-v, n) would do as well.
vec3 reflect_dir(vec3 n, vec3 v) {
    return 2.0 * dot(n, v) * n - v;
}

// Dual paraboloid lookup: (s, t, half). Half 0 (front) for r_z >= 0, 1 (back) for r_z < 0; both
// halves (s, t) = 0.5 (r_x, r_y) / (1 + |r_z|) + 0.5, the back half not mirrored.
vec3 paraboloid_st(vec3 r) {
    float back = r.z < 0.0 ? 1.0 : 0.0;
    return vec3(0.5 * r.xy / (1.0 + abs(r.z)) + 0.5, back);
}

// GL_SPHERE_MAP of an eye-space r: m = 2 sqrt(r_x² + r_y² + (r_z + 1)²), (s, t) = r.xy / m + ½.
// At r = −z (m = 0) every rim point is right; near it, r_z + 1 is computed without cancellation.
vec2 sphere_st(vec3 r) {
    float rxy2 = dot(r.xy, r.xy);
    float q = r.z >= 0.0 ? 1.0 + r.z : rxy2 / (1.0 - r.z);
    float m = 2.0 * sqrt(rxy2 + q * q);
    return m > 0.0 ? r.xy / m + 0.5 : vec2(1.0, 0.5);
}
