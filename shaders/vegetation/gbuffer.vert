#include "vegetation/instance.glsl"

uniform mat4 u_view_proj;

out vec2 v_uv;
out vec3 v_normal;

void main() {
    v_uv = in_uv;
    v_normal = instance_rotation() * in_normal;
    gl_Position = u_view_proj * vec4(instance_world_position(), 1.0);
}
