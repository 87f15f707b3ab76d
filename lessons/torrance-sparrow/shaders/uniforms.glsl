// Declared for the student's shade() by the lesson (do not redeclare them in ts.frag).
uniform sampler2D u_t1;         // T1(cos θ, cos δ) = F·D: s ↔ cos θ, t ↔ cos δ, GL_LINEAR, CLAMP
uniform sampler2D u_t2;         // T2(cos α, cos β) = G/(π cos β): s ↔ cos α, t ↔ cos β
uniform vec2 u_t1_size;         // texels (width, height) of u_t1; texel i holds c_i = i/(size-1)
uniform vec2 u_t2_size;
uniform float u_roughness;      // m (for an analytic shader)
uniform float u_eta;            // η (for an analytic shader)
uniform vec3 u_ambient;
uniform vec3 u_diffuse;         // k_d
uniform vec3 u_specular;        // k_s (1 for a plain dielectric: F is in T1)
uniform vec3 u_light_color;     // L_i
