// Normal maps: your GLSL part. Read lessons/normal-maps/README.md first.
// The uniforms u_normal_map and u_object_space are declared for you (see the README). Do not
// add a #version line.
//
// n: the interpolated geometric normal (not normalised!), t: the interpolated tangent (xyz, not
// normalised, not across n any more) and handedness (w), uv: the map's texture coordinate.
// Return the unit normal this pixel shades with, in world space.
vec3 map_normal(vec3 n, vec4 t, vec2 uv) {
    return normalize(n);             // TODO: the normal from the map
}
