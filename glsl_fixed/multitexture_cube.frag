// GL 1.3 + ARB_texture_cube_map, single pass: unit 0 a cube map (texgen coordinates, see
// texgen.vert), unit 1 a 2D table (the application's coordinates), both GL_MODULATE. An RGB
// texture on unit 1 modulates the colour, Cf = primary * T0 * T1; an alpha texture (GL_ALPHA,
// compiled with "#define UNIT1_ALPHA"; its value is read from the table's first channel)
// modulates only the alpha, Af = alpha * A1, and leaves the colour T0's — the fragment a blend
// with GL_SRC_ALPHA then weights.
uniform samplerCube u_unit0;
uniform sampler2D u_unit1;

in vec3 v_primary;
in float v_alpha;
in vec4 v_texcoord0;
in vec4 v_texcoord1;
out vec4 frag_color;

void main() {
    vec4 c = vec4(texenv_modulate(v_primary, texture(u_unit0, v_texcoord0.xyz).rgb), v_alpha);
    vec3 t = texture(u_unit1, v_texcoord1.xy).rgb;
#ifdef UNIT1_ALPHA
    c.a *= t.r;
#else
    c.rgb = texenv_modulate(c.rgb, t);
#endif
    frag_color = c;
}
