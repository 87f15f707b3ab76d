// Declared for the student's map_normal() by the lesson (do not redeclare them in normalmap.frag).
uniform sampler2D u_normal_map; // the map, encoded c = (n + 1)/2 per texel; GL_LINEAR, GL_REPEAT
uniform int u_object_space;     // 0: a tangent-space map (x along T, y along B, z along n);
                                // 1: an object-space map (the normal itself; object = world here)
