// Deferred Blinn-Phong lighting from the sun plus ambient, sky where nothing was drawn,
// and distance fog towards the horizon colour.
#include "common/sky.glsl"

in vec2 v_uv;
uniform sampler2D t_albedo;
uniform sampler2D t_normal;
uniform sampler2D t_material;
uniform sampler2D t_depth;
uniform sampler2D t_ao;         // ambient occlusion (r), 1 where there is none
uniform sampler2D t_shadow_map;
uniform mat4 u_light_view_proj;
uniform int u_shadows;          // 0: no shadow map this frame (shadows off)
uniform float u_shadow_texel;   // 1 / shadow-map resolution

// Fraction of sunlight reaching p: 5x5 comparisons around its shadow-map texel.
float sunlight(vec3 p, vec3 n, vec3 l) {
    if (u_shadows == 0)
        return 1.0;
    vec3 offset = n * (0.3 + 1.2 * (1.0 - max(dot(n, l), 0.0)));  // normal-offset bias, metres
    vec4 s = u_light_view_proj * vec4(p + offset, 1.0);
    vec3 c = s.xyz / s.w * 0.5 + 0.5;
    if (any(lessThan(c.xy, vec2(0.0))) || any(greaterThan(c.xy, vec2(1.0))) || c.z > 1.0)
        return 1.0;
    float lit = 0.0;
    for (int i = -2; i <= 2; ++i)
        for (int j = -2; j <= 2; ++j)
            lit += step(c.z - 0.0005, texture(t_shadow_map, c.xy + vec2(i, j) * u_shadow_texel).r);
    return lit / 25.0;
}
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
    vec3 albedo = pow(texture(t_albedo, v_uv).rgb, vec3(2.2));  // stored as sRGB
    vec4 mat = texture(t_material, v_uv);
    vec3 l = normalize(u_sun_dir);
    vec3 v = normalize(u_camera_pos - p);
    vec3 h = normalize(l + v);
    float day = smoothstep(-0.1, 0.1, l.y);
    float shadow = sunlight(p, n, l);
    float ndl = max(dot(n, l), 0.0) * day * shadow;
    float spec = pow(max(dot(n, h), 0.0), mat.g * 256.0) * mat.r * step(0.0, dot(n, l)) * day * shadow;
    vec3 ambient = albedo * mix(vec3(0.03, 0.04, 0.07), vec3(0.18, 0.22, 0.3), day)
                 * (0.6 + 0.4 * n.y) * texture(t_ao, v_uv).r;
    vec3 colour = ambient + albedo * u_sun_color * ndl + u_sun_color * spec;
    float dist = length(p - u_camera_pos);
    float fog = 1.0 - exp(-dist * 0.00035);
    vec3 haze = sky_colour(normalize(vec3(view_dir.x, 0.02, view_dir.z)), u_sun_dir);
    o_colour = vec4(mix(colour, haze, fog), 1.0);
}
