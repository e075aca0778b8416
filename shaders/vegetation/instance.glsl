// Per-instance placement shared by the G-buffer and shadow passes:
// rotate by yaw about +y, scale uniformly, move to the instance position.
in vec3 in_position;
in vec2 in_uv;
in vec3 in_normal;
in vec3 in_offset;
in float in_yaw;
in float in_scale;

mat3 instance_rotation() {
    float c = cos(in_yaw);
    float s = sin(in_yaw);
    return mat3(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c);
}

vec3 instance_world_position() {
    return instance_rotation() * (in_position * in_scale) + in_offset;
}
