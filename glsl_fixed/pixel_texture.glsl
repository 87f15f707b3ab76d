// GL 1.2's imaging subset with SGI's pixel textures, as Heidrich & Seidel shade per-pixel
// normals: the colour matrix (GL_COLOR_MATRIX) turns a normal, held as a pixel's colour, into
// texture coordinates, and the coordinates index lookup tables whose results the texture
// environment combines: colour = A(s0, t0) + C(s0, t0) · B(s1). Which cosines the coordinates
// are, and what the tables hold, is the application's (a lesson's) choice; this stage only
// multiplies and looks up. Today's GL does the same in the fragment shader.
uniform mat4 u_colour_matrix;   // rows: s0, t0, s1 as affine functions of the normal
uniform sampler2D u_pt_a;       // 2D, GL_LINEAR, CLAMP_TO_EDGE
uniform sampler2D u_pt_c;       // 2D, the same coordinates
uniform sampler2D u_pt_b;       // one row

vec3 pixel_texture_at(vec3 s) {
    return texture(u_pt_a, s.xy).rgb + texture(u_pt_c, s.xy).rgb * texture(u_pt_b, vec2(s.z, 0.5)).rgb;
}

vec3 pixel_texture_coords(vec3 n) { return (u_colour_matrix * vec4(n, 1.0)).xyz; }

vec3 pixel_texture(vec3 n) { return pixel_texture_at(pixel_texture_coords(n)); }
