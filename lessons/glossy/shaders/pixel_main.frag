// The lesson's per-pixel entry point: the unit normal, turned to face the viewer where an
// interpolated normal points away at a silhouette, and the direction to the viewer, to the
// student's shade() (or a debug view of its parts).
uniform int u_output;     // 0 shade(); 1 glossy_reflection(r); 2 the term below; 3 F as grey
uniform float u_reflect_exponent;   // PER_PIXEL: the reflection filtered here by prefilter()

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);                          // glsl_fixed/surface.glsl
    vec3 v = to_viewer(p);
    n = normalize(n);
    if (dot(n, v) < 0.0) n = gl_FrontFacing ? normalize(n - dot(n, v) * v) : -n;
    vec3 r = reflect(-v, n);
    vec3 t = u_thin == 1 ? -v : refract(-v, n, 1.0 / u_eta);
#ifdef PER_PIXEL
    vec3 c = prefilter(r, u_reflect_exponent);     // the bench's filtering at render time
#else
    // statements, not one ?: chain, which a compiler may evaluate whole (a select)
    vec3 c;
    if (u_output == 0) c = shade(n, v);
    else if (u_output == 1) c = glossy_reflection(r);
    else if (u_output == 2) c = u_transmissive == 1 ? glossy_transmission(t) : u_albedo * diffuse(n);
    else c = vec3(fresnel_table(dot(n, v)));
#endif
    frag_color = vec4(c, 1.0);
}
