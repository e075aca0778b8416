#include "vegetation/instance.glsl"

uniform mat4 u_light_view_proj;

out vec2 v_uv;

void main() {
    v_uv = in_uv;
    gl_Position = u_light_view_proj * vec4(instance_world_position(), 1.0);
}
