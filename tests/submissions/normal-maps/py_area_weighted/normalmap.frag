// Normal maps: reference solution.
vec3 map_normal(vec3 n, vec4 t, vec2 uv) {
    n = normalize(n);
    vec3 m = texture(u_normal_map, uv).xyz * 2.0 - 1.0;     // decode: c·2 − 1
    // filtering averages texels: renormalise; a texel that averages to nothing has no direction
    if (dot(m, m) < 1e-6) return n;
    m = normalize(m);
    if (u_object_space == 1) return m;
    vec3 T = normalize(t.xyz - dot(n, t.xyz) * n);            // across n
    vec3 B = t.w * cross(n, T);                               // mirrored UVs: w = -1
    return normalize(m.x * T + m.y * B + m.z * n);
}
