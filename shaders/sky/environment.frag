// One face of the environment cubemap: the sky (sky-view LUT), the night glow and the cloud
// layer, for directions of cube face u_face (GL's face order and orientation).
#include "sky/atmosphere.glsl"
#include "sky/clouds.glsl"
uniform sampler2D t_sky_view;
uniform int u_face;
uniform float u_size;
uniform vec3 u_sky_sun;
uniform float u_sky_radius;
uniform float u_sun_illuminance;
uniform float u_night;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 u_camera_pos;
out vec4 o_colour;

vec3 face_direction(int face, vec2 st) {
    float s = st.x, t = st.y;
    if (face == 0) return vec3(1.0, -t, -s);
    if (face == 1) return vec3(-1.0, -t, s);
    if (face == 2) return vec3(s, 1.0, t);
    if (face == 3) return vec3(s, -1.0, -t);
    if (face == 4) return vec3(s, -t, 1.0);
    return vec3(-s, -t, -1.0);
}

vec3 sky(vec3 d) {
    return texture(t_sky_view, skyview_uv(d, u_sky_sun, u_sky_radius)).rgb * (PI * u_sun_illuminance)
         + u_night * vec3(0.0025, 0.0035, 0.008);
}

void main() {
    vec2 st = gl_FragCoord.xy / u_size * 2.0 - 1.0;
    vec3 d = normalize(face_direction(u_face, st));
    vec3 colour = sky(d);
    vec4 cloud = cloud_layer(u_camera_pos, d, normalize(u_light_dir), u_light_color,
                             sky(vec3(0.0, 1.0, 0.0)) * 1.5);
    o_colour = vec4(colour * (1.0 - cloud.a) + cloud.rgb, 1.0);
}
