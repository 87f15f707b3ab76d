// The prefilter pass: one output texel a fragment. The target holds the output map's images side
// by side — a paraboloid's two halves (front, back) or a cube's six faces (+X, −X, +Y, −Y, +Z,
// −Z) — each u_out_res² texels; this computes the direction of the fragment's texel centre and
// hands it to the student's prefilter() with the lobe's exponent.
uniform int u_out_kind;         // 0 paraboloid (with its guard band past the rim), 1 cube
uniform int u_out_res;
uniform float u_exponent;
out vec4 frag_color;

vec3 texel_dir(int image, vec2 st) {
    vec2 xy = 2.0 * st - 1.0;
    if (u_out_kind == 0) {               // the paraboloid's formula, also past the rim
        float rho2 = dot(xy, xy);
        return normalize(vec3(2.0 * xy, (image == 0 ? 1.0 : -1.0) * (1.0 - rho2)));
    }
    float s = xy.x, t = xy.y;            // the GL cube-face table (envmap.cube_map_dir)
    vec3 d = image == 0 ? vec3(1.0, -t, -s) : image == 1 ? vec3(-1.0, -t, s)
           : image == 2 ? vec3(s, 1.0, t) : image == 3 ? vec3(s, -1.0, -t)
           : image == 4 ? vec3(s, -t, 1.0) : vec3(-s, -t, -1.0);
    return normalize(d);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    int image = p.x / u_out_res;
    // GL's row y is t = (y + ½)/res: read back top row first, that is a paraboloid half as the
    // playground stores it; a cube face's rows (row i at t = (i + ½)/res) are the read-back ones
    // in reverse
    vec2 st = (vec2(p.x - image * u_out_res, p.y) + 0.5) / float(u_out_res);
    vec3 c = prefilter(texel_dir(image, st), u_exponent);
    frag_color = vec4(c, 1.0);
}
