// Torrance–Sparrow as two tables: my GLSL part.
vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    vec3 h = l + v;
    h = dot(h, h) > 1e-12 ? normalize(h) : vec3(0.0);
    float ca = dot(n, l), cb = dot(n, v), cd = dot(n, h), ct = dot(h, l);
    float spec = 0.0;
    if (ca > 0.0 && cb > 0.0) {
        spec = texture(u_t1, vec2(ct, cd)).r * texture(u_t2, vec2(ca, cb)).r;
    }
    return u_ambient + u_light_color * (u_diffuse * max(ca, 0.0) + u_specular * spec);
}
