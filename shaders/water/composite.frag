// The fluid over the lit scene: a real per-texel depth test against the scene's depth,
// Schlick Fresnel between the reflected sky and the refracted scene (offset by the normal),
// Beer-Lambert absorption by thickness towards the water's scattering colour, the sun's
// specular highlight and foam where the water is thin. Covers every texel.
uniform samplerCube t_sky_environment;  // the sky feature's environment cubemap
in vec2 v_uv;
uniform sampler2D t_hdr;
uniform sampler2D t_depth;
uniform sampler2D t_fluid_normal;
uniform sampler2D t_fluid_thickness;
uniform mat4 u_proj;
uniform mat4 u_view;
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_color;
uniform vec3 u_absorption;   // 1/m per channel
uniform vec3 u_scatter;      // colour of deep water (linear)
uniform float u_refraction;  // texture-space offset per unit of normal
uniform float u_foam;        // thickness (m) under which water turns to foam
uniform int u_debug;         // 1: output the Fresnel reflectance where there is fluid
out vec4 o_colour;

float eye_depth(float window_z) {
    return u_proj[3][2] / (window_z * 2.0 - 1.0 + u_proj[2][2]);
}

void main() {
    vec4 scene = texelFetch(t_hdr, ivec2(gl_FragCoord.xy), 0);  // passed on exactly
    vec4 fluid = texture(t_fluid_normal, v_uv);
    float scene_z = eye_depth(texture(t_depth, v_uv).r);
    if (fluid.w <= 0.0 || fluid.w >= scene_z) {
        o_colour = scene;  // no fluid here: the scene (in the Fresnel view too)
        return;
    }
    vec3 n = normalize(fluid.xyz);
    vec4 far_point = u_inv_view_proj * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 dir = normalize(far_point.xyz / far_point.w - u_camera_pos);
    float cos_v = clamp(dot(n, -dir), 0.0, 1.0);
    float fresnel = 0.02 + 0.98 * pow(1.0 - cos_v, 5.0);
    if (u_debug == 1) {
        o_colour = vec4(vec3(fresnel), 1.0);
        return;
    }
    float thickness = texture(t_fluid_thickness, v_uv).r;
    vec3 r = reflect(dir, n);
    r.y = abs(r.y);  // what reflects below the horizon is the sky's mirror (no terrain here)
    vec3 reflection = texture(t_sky_environment, normalize(r)).rgb;
    vec3 n_view = mat3(u_view) * n;
    vec2 offset = n_view.xy * u_refraction * min(thickness, 2.0);
    vec2 ruv = clamp(v_uv - offset, vec2(0.0), vec2(1.0));
    // refract only what lies behind the water there; else the undisplaced scene
    vec3 behind = eye_depth(texture(t_depth, ruv).r) > fluid.w ? texture(t_hdr, ruv).rgb
                                                                 : scene.rgb;
    float day = smoothstep(-0.1, 0.2, u_sun_dir.y);
    vec3 transmit = exp(-u_absorption * thickness);
    vec3 refraction = behind * transmit + u_scatter * (0.15 + 0.85 * day) * (1.0 - transmit);
    vec3 h = normalize(u_sun_dir - dir);
    vec3 spec = u_sun_color * pow(max(dot(n, h), 0.0), 400.0) * 4.0 * day
              * step(0.0, dot(n, u_sun_dir));
    vec3 colour = mix(refraction, reflection, fresnel) + spec;
    float foam = u_foam > 0.0 ? 1.0 - smoothstep(0.0, u_foam, thickness) : 0.0;
    colour = mix(colour, vec3(0.8, 0.85, 0.9) * (0.2 + 0.8 * day), foam * 0.6);
    o_colour = vec4(colour, 1.0);
}
