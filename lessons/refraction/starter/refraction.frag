// Refraction: your GLSL part. Read lessons/refraction/README.md first. Do not add a #version line.
// Declared for you: u_eta (the index behind the surface over the index on the viewer's side) and
// vec3 env_radiance(vec3 d) (the environment seen along d). Keep the three signatures.

// The transmitted direction for v (unit, towards the viewer) at a surface with unit normal n on
// v's side (n·v >= 0), eta = n_far / n_near; vec3(0.0) under total internal reflection.
vec3 refract_dir(vec3 v, vec3 n, float eta) {
    return -v;              // TODO: Snell's law (not GLSL's refract())
}

// Unpolarised reflectance (R_s + R_p)/2 at cosine c = n·v; 1 under total internal reflection.
float fresnel(float c, float eta) {
    return 0.0;             // TODO
}

// n: unit normal towards the viewer's side, v: unit vector towards the viewer.
vec3 shade(vec3 n, vec3 v) {
    return vec3(0.0);       // TODO: reflection and refraction, weighted by F and 1 - F
}
