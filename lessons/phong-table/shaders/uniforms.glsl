// Declared for the student's shade() by the lesson (do not redeclare them in phong.frag).
uniform sampler2D u_table;      // phong_table(): u_table_size texels in one row, texel i holds c_i
uniform float u_table_size;     //   with c_i = -1 + 2 i / (u_table_size - 1); GL_LINEAR, CLAMP_TO_EDGE
uniform int u_model;            // 0: Phong, cosine r·v;  1: Blinn-Phong, cosine n·h
uniform float u_exponent;       // the Phong exponent n (for an analytic shader)
uniform vec3 u_ambient;
uniform vec3 u_diffuse;         // k_d
uniform vec3 u_specular;        // k_s
uniform vec3 u_light_color;
