// The checker's probe: pixel i evaluates one of the student's functions on the i-th test input,
// so each can be checked number by number, including inputs no scene contains (total internal
// reflection, grazing incidence, eta = 1). u_probe 0: refract_dir(v, n, eta); 1: fresnel(c, eta)
// (c = n·v); 2: shade(n, v) with u_eta.
uniform int u_probe;
uniform sampler2D u_probe_v;      // v, and the row's eta in .w
uniform sampler2D u_probe_n;
out vec4 frag_color;

void main() {
    ivec2 i = ivec2(int(gl_FragCoord.x), 0);
    vec4 a = texelFetch(u_probe_v, i, 0);
    vec3 n = texelFetch(u_probe_n, i, 0).xyz;
    vec3 c = u_probe == 0 ? refract_dir(a.xyz, n, a.w)
           : u_probe == 1 ? vec3(fresnel(dot(n, a.xyz), a.w))
           : shade(n, a.xyz);
    frag_color = vec4(c, 1.0);
}
