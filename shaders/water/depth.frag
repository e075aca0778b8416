// Sphere impostor depth: the nearest sphere surface per texel, as eye depth in r and as
// correct gl_FragDepth; spheres behind the scene's depth are dropped.
#include "water/fluid.glsl"
in vec3 v_pos;
flat in vec3 v_centre;
uniform float u_radius;
uniform sampler2D t_depth;   // the scene's depth (full resolution)
uniform vec2 u_target_size;
out vec4 o_depth;

void main() {
    vec3 entry;
    float chord;
    if (!hit_sphere(v_pos, v_centre, u_radius, entry, chord))
        discard;
    float z = -entry.z;
    float scene = eye_depth(texture(t_depth, gl_FragCoord.xy / u_target_size).r);
    if (z >= scene)
        discard;
    vec4 clip = u_proj * vec4(entry, 1.0);
    gl_FragDepth = clip.z / clip.w * 0.5 + 0.5;
    o_depth = vec4(z, 0.0, 0.0, 1.0);
}
