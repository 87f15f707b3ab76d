// Probe of the student's functions: texel i of the inputs in, the function's value out.
uniform sampler2D u_probe_a;     // n for reflect_dir, r for the map coordinates
uniform sampler2D u_probe_b;     // v for reflect_dir
uniform int u_probe;             // 0: reflect_dir(a, b), 1: paraboloid_st(a), 2: sphere_st(a)
out vec4 frag_color;

void main() {
    ivec2 i = ivec2(gl_FragCoord.xy);
    vec3 a = texelFetch(u_probe_a, i, 0).xyz;
    vec3 b = texelFetch(u_probe_b, i, 0).xyz;
    vec3 o = u_probe == 0 ? reflect_dir(a, b)
           : u_probe == 1 ? paraboloid_st(a) : vec3(sphere_st(a), 0.0);
    frag_color = vec4(o, 1.0);
}
