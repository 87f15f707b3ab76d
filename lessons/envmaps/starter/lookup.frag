// lookup.frag: reflection vector and environment-map coordinates (your code)
// All vectors point away from the surface and are unit length: n the normal, v towards the viewer.

// The mirror direction of v about n (pointing away from the surface, like v).
vec3 reflect_dir(vec3 n, vec3 v) {
    return n;                                   // TODO
}

// Dual paraboloid lookup: return (s, t, half) with half 0.0 (front, r_z >= 0) or 1.0 (back).
// See the lesson text for the formula and its orientation.
vec3 paraboloid_st(vec3 r) {
    return vec3(0.5, 0.5, 0.0);                 // TODO
}

// GL_SPHERE_MAP: (s, t) of an eye-space reflection vector r. Mind r = (0, 0, -1).
vec2 sphere_st(vec3 r) {
    return vec2(0.5, 0.5);                      // TODO
}
