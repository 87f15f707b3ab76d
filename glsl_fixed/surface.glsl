// Not a 1999 stage: the surface a pixel shows. The mesh's interpolated normal and position, or,
// for a sphere scene with [mesh] normals = "exact", the sphere's own normal and point where the
// pixel's ray meets it (an analytic normal for an analytic shape: the image then measures the
// technique, not the tessellation). The mesh is inscribed in the sphere, so every pixel it
// covers has a ray that meets the sphere. A pipeline made for one scene has u_orthographic and
// u_exact_sphere as constants (SceneSetup.constants()), and the branches fold away.
uniform vec3 u_eye;
uniform vec3 u_forward;
uniform int u_orthographic;
uniform vec4 u_exact_sphere;    // centre, radius; radius 0: the mesh's own

void surface(inout vec3 n, inout vec3 p) {
    if (u_exact_sphere.w <= 0.0) return;
    vec3 d = u_orthographic == 1 ? u_forward : normalize(p - u_eye);     // the ray through p
    vec3 oc = p - u_exact_sphere.xyz;
    float b = dot(oc, d);
    float t = -b - sqrt(max(b * b - dot(oc, oc) + u_exact_sphere.w * u_exact_sphere.w, 0.0));
    p += t * d;
    n = (p - u_exact_sphere.xyz) / u_exact_sphere.w;
}

// The unit direction from the surface point p to the viewer.
vec3 to_viewer(vec3 p) {
    return u_orthographic == 1 ? -u_forward : normalize(u_eye - p);
}
