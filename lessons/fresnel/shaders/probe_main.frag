// The checker's probe: pixel i evaluates shade() on the i-th test input (n, v), so the shader
// can be checked number by number, including inputs no scene contains (unnormalised n, n·v < 0).
uniform sampler2D u_probe_n;
uniform sampler2D u_probe_v;
out vec4 frag_color;

void main() {
    ivec2 i = ivec2(int(gl_FragCoord.x), 0);
    frag_color = vec4(shade(texelFetch(u_probe_n, i, 0).xyz, texelFetch(u_probe_v, i, 0).xyz), 1.0);
}
