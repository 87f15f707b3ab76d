// The exact paths through the object, for comparison with the single interface: the pixel's ray
// enters the object (the student's refract_dir() and fresnel()) and meets the surface from inside
// up to u_depth times: each time the part that leaves looks up the environment along the exit
// direction, and the reflected part goes on. What is left after that is dropped (its weight is
// the product of the inner reflectances: below 1e-3 for glass after depth 4).
// Objects: u_object 0 the sphere of surface.glsl (u_exact_sphere), 1 a slab between the planes
// dot(p, u_slab_normal) = u_slab_front and = u_slab_front - u_slab_thickness. The sphere takes
// the general loop of main(); the slab the same path summed face by face (slab_exits()). The
// scene's program has u_object and u_depth as constants (passes.build).
uniform int u_object;
uniform int u_depth;
uniform vec3 u_slab_normal;
uniform float u_slab_front;
uniform float u_slab_thickness;

in vec3 v_position;
in vec3 v_normal;
out vec4 frag_color;

// From a point inside along d: the distance to the surface and the outward normal there.
// Scenes trace only the sphere with it; its slab case is the general loop's, which
// tests/test_refraction_lesson.py runs on the slabs to hold slab_exits() to it.
float exit_hit(vec3 p, vec3 d, out vec3 nout) {
    if (u_object == 0) {
        vec3 oc = p - u_exact_sphere.xyz;
        float b = dot(oc, d);
        float t = -b + sqrt(max(b * b - dot(oc, oc) + u_exact_sphere.w * u_exact_sphere.w, 0.0));
        nout = (p + t * d - u_exact_sphere.xyz) / u_exact_sphere.w;
        return t;
    }
    float dn = dot(d, u_slab_normal), h = dot(p, u_slab_normal);
    nout = dn > 0.0 ? u_slab_normal : -u_slab_normal;
    return dn > 0.0 ? (u_slab_front - h) / dn : (u_slab_front - u_slab_thickness - h) / dn;
}

// Between parallel faces every inner meeting has the cosine of the first, and the direction only
// alternates (reflected twice about one plane, it is the same again), so every exit through the
// face met first leaves along one direction and every exit through the other along a second.
// The loop adds up the weights of each, with the general loop's meetings and cut-off, and the
// environment is looked up twice where the general loop looks it up at every meeting (a slab's
// frame about 0.4× as long; tests/test_refraction_lesson.py holds the two to float32 rounding).
vec3 slab_exits(vec3 d, float w) {
    float dn = dot(d, u_slab_normal);
    vec3 n0 = dn > 0.0 ? u_slab_normal : -u_slab_normal;    // outward at the face met first
    vec3 d1 = reflect(d, n0);                               // heading for the other face
    float F0 = fresnel(max(dot(n0, d), 0.0), 1.0 / u_eta);  // seen from inside: -n0 · -d
    float F1 = fresnel(max(dot(-n0, d1), 0.0), 1.0 / u_eta);
    float a = 0.0, b = 0.0;                                 // the exits' weights, face by face
    for (int i = 0; i < u_depth && w > 1e-6; ++i) {
        bool first = (i & 1) == 0;
        float Fi = first ? F0 : F1;
        if (Fi < 1.0) {
            if (first) a += w * (1.0 - Fi); else b += w * (1.0 - Fi);
        }
        w *= Fi;                                            // total internal reflection: Fi = 1
    }
    vec3 L = vec3(0.0);
    if (a != 0.0) L += a * env_radiance(refract_dir(-d, -n0, 1.0 / u_eta));
    if (b != 0.0) L += b * env_radiance(refract_dir(-d1, n0, 1.0 / u_eta));
    return L;
}

void main() {
    vec3 n = v_normal, p = v_position;
    surface(n, p);
    vec3 v = to_viewer(p);
    n = normalize(n);
    float F = fresnel(max(dot(n, v), 0.0), u_eta);
    vec3 L = F * env_radiance(reflect(-v, n));
    vec3 d = refract_dir(v, n, u_eta);
    float w = d == vec3(0.0) ? 0.0 : 1.0 - F;
    if (u_object == 1) {
        L += slab_exits(d, w);
    } else {
        for (int i = 0; i < u_depth && w > 1e-6; ++i) {
            vec3 nout;
            p += exit_hit(p, d, nout) * d;
            vec3 vin = -d, nin = -nout;                 // seen from inside: the far side is air
            float Fi = fresnel(max(dot(nin, vin), 0.0), 1.0 / u_eta);
            if (Fi < 1.0) L += w * (1.0 - Fi) * env_radiance(refract_dir(vin, nin, 1.0 / u_eta));
            w *= Fi;                                    // total internal reflection: Fi = 1
            d = reflect(d, nout);
        }
    }
    bool bad = any(isnan(L)) || any(isinf(L));
    frag_color = bad ? vec4(uintBitsToFloat(0x7fc00000u)) : vec4(L, 1.0);
}
