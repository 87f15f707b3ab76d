// Phong as a lookup table: your GLSL part. Read lessons/phong-table/README.md first.
// The uniforms u_table, u_table_size, u_model, u_exponent, u_ambient, u_diffuse, u_specular and
// u_light_color are declared for you (see the README). Do not add a #version line.
//
// n: interpolated surface normal (not normalised!), l: unit vector towards the light,
// v: unit vector towards the viewer. Return the linear radiance of this pixel.
vec3 shade(vec3 n, vec3 l, vec3 v) {
    float nl = max(dot(n, l), 0.0);
    return u_ambient + u_light_color * u_diffuse * nl;   // TODO: add the table-driven highlight
}
