// Deferred Blinn-Phong lighting from the sun plus ambient, sky where nothing was drawn,
// and distance fog towards the horizon colour.
#include "common/sky.glsl"

in vec2 v_uv;
uniform sampler2D t_albedo;
uniform sampler2D t_normal;
uniform sampler2D t_material;
uniform sampler2D t_depth;
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_color;

out vec4 o_colour;

vec3 world_position(vec2 uv, float depth) {
    vec4 clip = vec4(uv * 2.0 - 1.0, depth * 2.0 - 1.0, 1.0);
    vec4 world = u_inv_view_proj * clip;
    return world.xyz / world.w;
}

void main() {
    float depth = texture(t_depth, v_uv).r;
    vec3 far_point = world_position(v_uv, 1.0);
    vec3 view_dir = normalize(far_point - u_camera_pos);
    vec4 n4 = texture(t_normal, v_uv);
    if (depth >= 1.0 || n4.w < 0.5) {
        o_colour = vec4(sky_colour(view_dir, u_sun_dir), 1.0);
        return;
    }
    vec3 p = world_position(v_uv, depth);
    vec3 n = normalize(n4.xyz);
    vec3 albedo = texture(t_albedo, v_uv).rgb;
    vec4 mat = texture(t_material, v_uv);
    vec3 l = normalize(u_sun_dir);
    vec3 v = normalize(u_camera_pos - p);
    vec3 h = normalize(l + v);
    float day = smoothstep(-0.1, 0.1, l.y);
    float ndl = max(dot(n, l), 0.0) * day;
    float spec = pow(max(dot(n, h), 0.0), mat.g * 256.0) * mat.r * step(0.0, dot(n, l)) * day;
    vec3 ambient = albedo * mix(vec3(0.03, 0.04, 0.07), vec3(0.18, 0.22, 0.3), day)
                 * (0.6 + 0.4 * n.y);
    vec3 colour = ambient + albedo * u_sun_color * ndl + u_sun_color * spec;
    float dist = length(p - u_camera_pos);
    float fog = 1.0 - exp(-dist * 0.0009);
    vec3 haze = sky_colour(normalize(vec3(view_dir.x, 0.02, view_dir.z)), u_sun_dir);
    o_colour = vec4(mix(colour, haze, fog), 1.0);
}
