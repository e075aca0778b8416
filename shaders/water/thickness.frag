// Additive thickness: each sphere adds the length of the view ray inside it (metres),
// up to the scene's depth, so particles behind terrain add nothing.
#include "water/fluid.glsl"
in vec3 v_pos;
flat in vec3 v_centre;
uniform float u_radius;
uniform sampler2D t_depth;
uniform vec2 u_target_size;
out vec4 o_thickness;

void main() {
    vec3 entry;
    float chord;
    if (!hit_sphere(v_pos, v_centre, u_radius, entry, chord))
        discard;
    float z = -entry.z;
    float scene = eye_depth(texture(t_depth, gl_FragCoord.xy / u_target_size).r);
    if (z >= scene)
        discard;
    vec3 d = normalize(v_pos);
    float to_scene = (scene - z) / max(-d.z, 1e-4);  // ray length from entry to the scene
    o_thickness = vec4(min(chord, to_scene), 0.0, 0.0, 1.0);
}
