// Declared for the student's shade() by the lesson (do not redeclare them in fresnel.frag).
uniform sampler2D u_fresnel;    // the F table: u_fresnel_size texels in one row, RGB; texel i
uniform float u_fresnel_size;   //   holds F(c_i), c_i = i / (u_fresnel_size - 1); GL_LINEAR, CLAMP
uniform int u_variant;          // 0: L = F·Lm + Ld;  1: L = F·Lm + (1 - F)·Ld
uniform vec3 u_diffuse;         // k_d: Ld = k_d · env_irradiance(n)

#ifdef PROBE
// The checker's probe: a smooth analytic environment (the same functions as the lesson's
// truth.py), so that every pixel of the probe can be checked number by number.
vec3 env_radiance(vec3 r) {
    return vec3(1.2 + 0.8 * r.x + 0.3 * r.y * r.z, 0.9 + 0.6 * r.y - 0.2 * r.x * r.x,
                0.7 + 0.5 * r.z + 0.25 * r.x * r.y);
}
vec3 env_irradiance(vec3 n) {
    return vec3(0.5 + 0.3 * n.y, 0.4 + 0.2 * n.x, 0.6 - 0.25 * n.z);
}
#else
uniform samplerCube u_env_radiance;     // the environment, world directions
uniform samplerCube u_env_irradiance;   // E(n)/π of the same environment
// textureLod: no mipmaps; a world direction, as every vector of the shader is
vec3 env_radiance(vec3 r) { return textureLod(u_env_radiance, r, 0.0).rgb; }
vec3 env_irradiance(vec3 n) { return textureLod(u_env_irradiance, n, 0.0).rgb; }
#endif
