// Normal maps: reference solution.
vec3 map_normal(vec3 n, vec4 t, vec2 uv) {
    n = normalize(n);
    vec3 m = texture(u_normal_map, uv).xyz * 2.0 - 1.0;     // decode: c·2 − 1
    // filtering averages texels: renormalise; a texel that averages to nothing has no direction
    if (dot(m, m) < 1e-6) return n;
    m = normalize(m);
    if (u_object_space == 1) return m;
    vec3 B = t.w * normalize(cross(n, t.xyz));   // cross(n, t) is across n already
    vec3 T = t.w * cross(B, n);
    return normalize(m.x * T + m.y * B + m.z * n);
}
