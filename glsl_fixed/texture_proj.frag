// GL 1.2 one texture unit, GL_MODULATE, projective coordinates: Cf = primary * T(s/q, t/q), with
// the texel's alpha times the vertex alpha as the fragment's alpha (for GL_BLEND with GL_SRC_ALPHA). Compile with
// "#define CUBE" for a cube map (ARB_texture_cube_map), which takes (s, t, r) as a direction.
in vec3 v_primary;
in float v_alpha;
in vec4 v_texcoord0;
out vec4 frag_color;

#ifdef CUBE
uniform samplerCube u_unit0;
void main() {
    vec4 c = texture(u_unit0, v_texcoord0.xyz);
    frag_color = vec4(texenv_modulate(v_primary, c.rgb), c.a * v_alpha);
}
#else
uniform sampler2D u_unit0;
void main() {
    vec4 c = textureProj(u_unit0, v_texcoord0.xyw);      // (s/q, t/q): the per-fragment divide
    frag_color = vec4(texenv_modulate(v_primary, c.rgb), c.a * v_alpha);
}
#endif
