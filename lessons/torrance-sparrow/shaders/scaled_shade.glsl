// For the singularity analysis: the solution's per-pixel lookup with tables stored scaled down
// into [0, 1] (8-bit) and the scale factors restored in the combine step.
uniform float u_t1_scale;
uniform float u_t2_scale;

vec2 table_uv(vec2 c, vec2 size) {
    return (c * (size - 1.0) + 0.5) / size;
}

vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    vec3 h = l + v;
    h = dot(h, h) > 1e-12 ? normalize(h) : vec3(0.0);
    float ca = dot(n, l), cb = dot(n, v), cd = dot(n, h), ct = dot(h, l);
    float spec = 0.0;
    if (ca > 0.0 && cb > 0.0) {
        spec = u_t1_scale * texture(u_t1, table_uv(vec2(ct, cd), u_t1_size)).r
             * u_t2_scale * texture(u_t2, table_uv(vec2(ca, cb), u_t2_size)).r;
    }
    return u_ambient + u_light_color * (u_diffuse * max(ca, 0.0) + u_specular * spec);
}
