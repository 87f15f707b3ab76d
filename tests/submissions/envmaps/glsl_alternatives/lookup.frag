// lookup.frag: a correct variant: GLSL's reflect, the projective paraboloid form, the half-vector sphere map
// All vectors point away from the surface and are unit length: n the normal, v towards the viewer.

vec3 reflect_dir(vec3 n, vec3 v) {
    return reflect(-v, n);                       // GLSL wants the incident vector
}

// (s, t) = ((r_x, r_y) + (1 + |r_z|)) / (2 (1 + |r_z|)): what the texture matrix computes
vec3 paraboloid_st(vec3 r) {
    float q = 1.0 + abs(r.z);
    return vec3((r.xy + q) / (2.0 * q), step(r.z, 0.0));   // r_z = 0 may go either way
}

// m = 2 |r + z|: the sphere map is (h_x, h_y)/2 + 1/2 for the half vector h of r and +z
vec2 sphere_st(vec3 r) {
    vec3 h = r + vec3(0.0, 0.0, 1.0);
    float len = length(h);
    return len > 1e-20 ? 0.5 * h.xy / len + 0.5 : vec2(0.5, 1.0);
}
