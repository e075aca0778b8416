// Aerial-perspective LUT (after Hillaire 2020's camera volume, kept in the sky view's
// directions so that it follows the sun and the camera's height, not the view): the light
// scattered in (rgb, per unit sun illuminance) and the transmittance along a ray from the
// camera, by direction (aerial_uv in sky/atmosphere.glsl) in AERIAL_SLICES tiles side by
// side, tile k for the distance u_aerial_distance * (k / (AERIAL_SLICES - 1))^2.
#define SAMPLES_TRANSMITTANCE
#define SAMPLES_MULTISCATTER
#define AERIAL_LAYOUT
#include "sky/atmosphere.glsl"
uniform vec3 u_sky_sun;          // unit vector to the sun
uniform float u_sky_radius;      // the camera's distance from the planet's centre, km
uniform float u_aerial_distance; // km the last tile reaches
layout(location = AERIAL_INSCATTER_OUT) out vec4 o_inscatter;
layout(location = AERIAL_TRANSMITTANCE_OUT) out vec4 o_transmittance;
void main() {
    float slice = floor(gl_FragCoord.x / float(AERIAL_AZIMUTH));
    float x = (gl_FragCoord.x - slice * float(AERIAL_AZIMUTH)) / float(AERIAL_AZIMUTH);
    float v = gl_FragCoord.y / float(AERIAL_LATITUDE);
    vec3 dir = aerial_direction(vec2(x, v), u_sky_sun);
    float k = slice / float(AERIAL_SLICES - 1);
    vec3 trans;
    vec3 lum = integrate(vec3(0.0, u_sky_radius, 0.0), dir, u_aerial_distance * k * k, u_sky_sun,
                         AERIAL_STEPS, trans);
    o_inscatter = vec4(lum, 1.0);
    o_transmittance = vec4(trans, 1.0);
}
