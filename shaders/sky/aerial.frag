// Aerial-perspective LUT (after Hillaire 2020's camera volume, kept in the sky view's
// directions so that it follows the sun and the camera's height, not the view): the light
// scattered in (rgb, per unit sun illuminance) and the transmittance along a ray from the
// camera, by azimuth from the sun and latitude (the sky-view mapping) in AERIAL_SLICES
// tiles side by side, tile k for the distance u_aerial_distance * (k / (AERIAL_SLICES - 1))^2.
#define SAMPLES_TRANSMITTANCE
#define SAMPLES_MULTISCATTER
#include "sky/atmosphere.glsl"
uniform vec3 u_sky_sun;          // unit vector to the sun
uniform float u_sky_radius;      // the camera's distance from the planet's centre, km
uniform float u_aerial_distance; // km the last tile reaches
layout(location = 0) out vec4 o_inscatter;
layout(location = 1) out vec4 o_transmittance;
void main() {
    float slice = floor(gl_FragCoord.x / float(AERIAL_AZIMUTH));
    float x = (gl_FragCoord.x - slice * float(AERIAL_AZIMUTH)) / float(AERIAL_AZIMUTH);
    float v = gl_FragCoord.y / float(AERIAL_LATITUDE);
    float r = u_sky_radius;
    float horizon = -acos(clamp(sqrt(r * r - ATMOSPHERE_BOTTOM * ATMOSPHERE_BOTTOM) / r, -1.0, 1.0));
    float lat = v >= 0.5 ? (v - 0.5) * (v - 0.5) * 4.0 * (0.5 * PI - horizon)
                         : -(0.5 - v) * (0.5 - v) * 4.0 * (0.5 * PI + horizon);
    float el = lat + horizon;
    float az = x * PI;
    vec2 s = normalize(u_sky_sun.xz + vec2(1e-6, 0.0));
    vec2 a = vec2(s.x * cos(az) - s.y * sin(az), s.x * sin(az) + s.y * cos(az));
    vec3 dir = vec3(a.x * cos(el), sin(el), a.y * cos(el));
    float k = slice / float(AERIAL_SLICES - 1);
    vec3 trans;
    vec3 lum = integrate(vec3(0.0, r, 0.0), dir, u_aerial_distance * k * k, u_sky_sun,
                         AERIAL_STEPS, trans);
    o_inscatter = vec4(lum, 1.0);
    o_transmittance = vec4(trans, 1.0);
}
