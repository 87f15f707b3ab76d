// Not a 1999 stage: the surface a pixel shows. The mesh's interpolated normal and position, or,
// for a sphere scene with [mesh] normals = "exact", the sphere's own normal and point where the
// pixel's ray meets it (an analytic normal for an analytic shape: the image then measures the
// technique, not the tessellation). The mesh is inscribed in the sphere, so every pixel it
// covers has a ray that meets the sphere.
uniform vec4 u_exact_sphere;    // centre, radius; radius 0: the mesh's own

void surface(inout vec3 n, inout vec3 p, vec3 eye, vec3 forward, int orthographic) {
    if (u_exact_sphere.w <= 0.0) return;
    vec3 d = orthographic == 1 ? forward : normalize(p - eye);     // the ray through p
    vec3 oc = p - u_exact_sphere.xyz;
    float b = dot(oc, d);
    float t = -b - sqrt(max(b * b - dot(oc, oc) + u_exact_sphere.w * u_exact_sphere.w, 0.0));
    p += t * d;
    n = (p - u_exact_sphere.xyz) / u_exact_sphere.w;
}
