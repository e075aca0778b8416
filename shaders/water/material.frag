// The one water material of the sea, the lakes and the river, drawn over the lit scene:
// a per-texel depth test against the scene's depth (terrain and plants in front hide it),
// wave normals, Schlick Fresnel between the reflected sky and the refracted scene (offset
// by the normal), Beer-Lambert absorption along the real water path down to the bed from
// the depth buffer, a shoreline fade where that path is short, the sun's highlight, fog.
uniform samplerCube t_sky_environment;  // the sky feature's environment cubemap
in vec3 v_world;
uniform sampler2D t_hdr;
uniform sampler2D t_depth;
uniform mat4 u_view_proj;
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_color;
uniform vec2 u_resolution;
uniform float u_time;
uniform vec3 u_absorption;   // 1/m
uniform vec3 u_scatter;      // deep water colour (linear)
uniform float u_refraction;  // screen offset per unit of normal slope
uniform float u_shore;       // metres of water path over which the shore fades in
uniform float u_waves;       // wave slope amplitude
uniform int u_debug;         // 1: output the Fresnel reflectance (water.debug = fresnel)
out vec4 o_colour;

vec3 world_at(vec2 uv, float depth) {
    vec4 w = u_inv_view_proj * vec4(uv * 2.0 - 1.0, depth * 2.0 - 1.0, 1.0);
    return w.xyz / w.w;
}

void main() {
    vec2 uv = gl_FragCoord.xy / u_resolution;
    float scene_depth = texture(t_depth, uv).r;
    if (gl_FragCoord.z >= scene_depth)
        discard;  // terrain or plants in front of the water
    vec2 p = v_world.xz;
    float t = u_time;
    vec2 slope = u_waves * (vec2(cos(p.x * 0.11 + t * 1.3), cos(p.y * 0.13 + t * 1.1))
                 + 0.6 * vec2(cos((p.x + p.y) * 0.31 + t * 2.1), cos((p.x - p.y) * 0.27 + t * 1.7)));
    vec3 n = normalize(vec3(-slope.x, 1.0, -slope.y));
    vec3 to_surface = v_world - u_camera_pos;
    float dist = length(to_surface);
    vec3 dir = to_surface / dist;
    // the refracted scene, offset by the normal where what lies there is under the water
    vec2 ruv = clamp(uv + slope * u_refraction, vec2(0.0), vec2(1.0));
    float rdepth = texture(t_depth, ruv).r;
    if (rdepth <= gl_FragCoord.z) {
        ruv = uv;
        rdepth = scene_depth;
    }
    vec3 behind = texture(t_hdr, ruv).rgb;
    float path = rdepth >= 1.0 ? 1e4 : max(distance(world_at(ruv, rdepth), v_world), 0.0);
    float day = smoothstep(-0.1, 0.2, u_sun_dir.y);
    vec3 transmit = exp(-u_absorption * path);
    vec3 refraction = behind * transmit + u_scatter * (0.15 + 0.85 * day) * (1.0 - transmit);
    float cos_v = clamp(dot(n, -dir), 0.0, 1.0);
    float fresnel = 0.02 + 0.98 * pow(1.0 - cos_v, 5.0);
    if (u_debug == 1) {
        o_colour = vec4(vec3(fresnel), 1.0);
        return;
    }
    vec3 r = reflect(dir, n);
    r.y = abs(r.y);
    vec3 reflection = texture(t_sky_environment, normalize(r)).rgb;
    vec3 h = normalize(u_sun_dir - dir);
    vec3 spec = u_sun_color * pow(max(dot(n, h), 0.0), 300.0) * 3.0 * day
              * step(0.0, u_sun_dir.y);
    vec3 colour = mix(refraction, reflection, fresnel) + spec;
    float fog = 1.0 - exp(-dist * 0.00035);
    vec3 haze = texture(t_sky_environment, normalize(vec3(dir.x, 0.02, dir.z))).rgb;
    colour = mix(colour, haze, fog);
    // shoreline: where the water path to the bed is short, the water fades into the scene
    float shore = u_shore > 0.0 ? smoothstep(0.0, u_shore, path) : 1.0;
    o_colour = vec4(mix(texelFetch(t_hdr, ivec2(gl_FragCoord.xy), 0).rgb, colour, shore), 1.0);
}
