// Phong as a lookup table: my GLSL part.
vec3 shade(vec3 n, vec3 l, vec3 v) {
    n = normalize(n);
    float nl = dot(n, l);
    float c = u_model == 0 ? dot(reflect(-l, n), v) : dot(n, normalize(l + v));
    // from the first texel's centre to the last one's
    float half_texel = 0.5 / u_table_size;
    float u = mix(half_texel, 1.0 - half_texel, 0.5 * (c + 1.0));
    float spec = nl > 0.0 ? texture(u_table, vec2(u, 0.5)).r : 0.0;
    return u_ambient + u_light_color * (u_diffuse * max(nl, 0.0) + u_specular * spec);
}
