// Declared for the student's functions by the lesson (do not redeclare them in refraction.frag).
uniform float u_eta;            // n_far / n_near: the index behind the surface over the viewer's

#ifdef PROBE
// The checker's probe: a smooth analytic environment (the same function as the lesson's
// truth.py), odd in every axis, so that a lookup along -t, r or v instead of t shows; NaN along
// a zero vector (total internal reflection's t), which no lookup may use, even weighted by 0.
vec3 env_radiance(vec3 d) {
    if (dot(d, d) < 0.25) return vec3(uintBitsToFloat(0x7fc00000u));
    return vec3(1.2 + 0.8 * d.x + 0.3 * d.y * d.z, 0.9 + 0.6 * d.y - 0.2 * d.x * d.x,
                0.7 + 0.5 * d.z + 0.25 * d.x * d.y);
}
#else
uniform samplerCube u_env_radiance;     // the environment, world directions
vec3 env_radiance(vec3 d) { return textureLod(u_env_radiance, d, 0.0).rgb; }
#endif
