// The checker's probe: pixel i runs map_normal() on the i-th test input (n, t, uv) and writes
// the normal it returns, so the shader can be checked number by number.
uniform sampler2D u_probe_n;
uniform sampler2D u_probe_t;
uniform sampler2D u_probe_uv;
out vec4 frag_color;

void main() {
    ivec2 i = ivec2(int(gl_FragCoord.x), 0);
    frag_color = vec4(map_normal(texelFetch(u_probe_n, i, 0).xyz, texelFetch(u_probe_t, i, 0),
                                 texelFetch(u_probe_uv, i, 0).xy), 1.0);
}
