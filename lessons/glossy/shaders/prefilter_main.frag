// The prefilter pass: one output texel a fragment. The target holds the output map's images side
// by side — a paraboloid's two halves (front, back) or a cube's six faces (+X, −X, +Y, −Y, +Z,
// −Z) — each u_out_res² texels; this computes the direction of the fragment's texel centre and
// hands it to the student's prefilter() with the lobe's exponent.
uniform int u_out_kind;         // 0 paraboloid (with its guard band past the rim), 1 cube
uniform int u_out_res;
uniform float u_exponent;
// 1: hand prefilter() the sharper exponent whose lobe, blurred by the bilinear lookups (a tent
// of one source texel: variance h²/6 an axis, h² the texel's solid angle), has the variance of
// the lobe asked for (1/n an axis) — the benchmark's lobe-sized method; the scenes leave it 0
uniform int u_sharpen;
out vec4 frag_color;

// A paraboloid texel whose centre lies over three texels past the rim is never reached by a
// lookup (bilinear reads one texel about the point, the cubic resampling of a coarse map two):
// it is left 0, not filtered — a seventh of the map's fragments at 128² (the guard band kept)
const float BAND_TEXELS = 3.0;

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
    if (u_out_kind == 0 && length(2.0 * st - 1.0) > 1.0 + 2.0 * BAND_TEXELS / float(u_out_res))
        discard;                          // the pass clears its target to 0
    vec3 r = texel_dir(image, st);
    float n = u_exponent;
    if (u_sharpen == 1) n /= max(1.0 - n * source_texel_solid_angle(r) / 6.0, 1e-3);
    vec3 c = prefilter(r, n);
    frag_color = vec4(c, 1.0);
}
