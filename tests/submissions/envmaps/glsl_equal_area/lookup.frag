// lookup.frag: a correct variant: -reflect(v, n), one branch per paraboloid half, the sphere map as Lambert's equal-area disk
// All vectors point away from the surface and are unit length: n the normal, v towards the viewer.

// reflect(v, n) = v − 2 (n·v) n is the mirror direction behind the surface: negate it.
vec3 reflect_dir(vec3 n, vec3 v) {
    return -reflect(v, n);
}

// Each half with its own denominator: 1 + r_z in front, 1 − r_z behind.
vec3 paraboloid_st(vec3 r) {
    if (r.z >= 0.0) {
        return vec3(0.5 * r.x / (1.0 + r.z) + 0.5, 0.5 * r.y / (1.0 + r.z) + 0.5, 0.0);
    }
    return vec3(0.5 * r.x / (1.0 - r.z) + 0.5, 0.5 * r.y / (1.0 - r.z) + 0.5, 1.0);
}

// The sphere map is the equal-area disk: radius sin(θ/2) = sqrt((1 − r_z)/2) for the angle θ
// between r and +z, in the direction of (r_x, r_y); r = −z is the whole rim, r = +z the centre.
vec2 sphere_st(vec3 r) {
    float radius = sqrt(max(0.5 * (1.0 - r.z), 0.0));
    float len = length(r.xy);
    vec2 dir = len > 0.0 ? r.xy / len : vec2(1.0, 0.0);
    return 0.5 + 0.5 * radius * dir;
}
