// Torrance–Sparrow as two tables: my GLSL part.
vec2 table_uv(vec2 c, vec2 size) {
    // cosines in [0, 1]; texel i is exact at its centre (i + 0.5)/size
    return (c * (size - 1.0) + 0.5) / size;
}

vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    vec3 h = l + v;
    h = dot(h, h) > 1e-12 ? normalize(h) : vec3(0.0);
    float ca = dot(n, l), cb = dot(n, v), cd = dot(n, h), ct = dot(h, l);
    float spec = 0.0;
    if (ca > 0.0 && cb > 0.0) {
        spec = texture(u_t1, table_uv(vec2(ct, cd), u_t1_size)).r
             * texture(u_t2, table_uv(vec2(ca, cb), u_t2_size)).r;
    }
    return u_ambient + u_light_color * (u_diffuse * max(ca, 0.0) + spec);   // k_s is 1 for a dielectric
}
