// A plant's two crossed impostor cards, placed like the full mesh (vegetation/instance.glsl).
#include "vegetation/instance.glsl"

in float in_layer;
uniform mat4 u_view_proj;

out vec3 v_uvl;
flat out mat3 v_rotation;

void main() {
    v_uvl = vec3(in_uv, in_layer);
    v_rotation = instance_rotation();
    gl_Position = u_view_proj * vec4(instance_world_position(), 1.0);
}
