// Occlusion mask for the god rays: sky dim, the sun's disc and glow bright, every
// G-buffer surface (terrain, plants, sea) black.
in vec2 v_uv;
uniform sampler2D t_depth;
uniform sampler2D t_normal;
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;
out vec4 o_mask;

void main() {
    float d = texture(t_depth, v_uv).r;
    if (d < 1.0 && texture(t_normal, v_uv).w >= 0.5) {
        o_mask = vec4(0.0);
        return;
    }
    vec4 far = u_inv_view_proj * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 view_dir = normalize(far.xyz / far.w - u_camera_pos);
    float c = max(dot(view_dir, normalize(u_sun_dir)), 0.0);
    float disc = smoothstep(0.9990, 0.9996, c);
    float glow = pow(c, 96.0);
    o_mask = vec4(clamp(0.05 + 0.6 * glow + disc, 0.0, 1.0), 0.0, 0.0, 1.0);
}
