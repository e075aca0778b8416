// The sea: a flat grid at sea level, centred under the camera, out to `u_radius`.
in vec2 in_xz;
uniform mat4 u_view_proj;
uniform vec3 u_camera_pos;
uniform float u_sea_level;
uniform float u_radius;
out vec3 v_world;

void main() {
    vec2 xz = u_camera_pos.xz + in_xz * u_radius;
    v_world = vec3(xz.x, u_sea_level, xz.y);
    gl_Position = u_view_proj * vec4(v_world, 1.0);
}
