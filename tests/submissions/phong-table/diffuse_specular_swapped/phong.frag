// Phong as a lookup table: my GLSL part.
vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    float nl = dot(n, l);
    float c = u_model == 0 ? dot(reflect(-l, n), v) : dot(n, normalize(l + v));
    // texel centres: c = -1 lies at u = 0.5/N and c = +1 at u = 1 - 0.5/N
    float u = (0.5 * (c + 1.0) * (u_table_size - 1.0) + 0.5) / u_table_size;
    float spec = nl > 0.0 ? texture(u_table, vec2(u, 0.5)).r : 0.0;
    return u_ambient + u_light_color * (u_specular * max(nl, 0.0) + u_diffuse * spec);
}
