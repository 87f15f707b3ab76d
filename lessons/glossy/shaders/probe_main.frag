// The checker's probe: pixel i evaluates one of the student's functions on the i-th test input,
// so each can be checked number by number, on inputs no scene contains. u_probe 0:
// phong_lobe(a.x, a.y); 1: sample_lobe(a.xy, a.z); 2: sample_lod(a.x, int(a.y), a.z);
// 3: shade(n = a.xyz, v = b.xyz) with the probe's analytic maps.
uniform int u_probe;
uniform sampler2D u_probe_a;
uniform sampler2D u_probe_b;
out vec4 frag_color;

void main() {
    ivec2 i = ivec2(int(gl_FragCoord.x), 0);
    vec4 a = texelFetch(u_probe_a, i, 0);
    vec4 b = texelFetch(u_probe_b, i, 0);
    vec3 c = u_probe == 0 ? vec3(phong_lobe(a.x, a.y))
           : u_probe == 1 ? sample_lobe(a.xy, a.z)
           : u_probe == 2 ? vec3(sample_lod(a.x, int(a.y + 0.5), a.z))
           : shade(a.xyz, b.xyz);
    frag_color = vec4(c, 1.0);
}
