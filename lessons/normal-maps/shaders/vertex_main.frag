in vec3 v_coords;
out vec4 frag_color;

void main() { frag_color = vec4(pixel_texture_at(v_coords), 1.0); }
