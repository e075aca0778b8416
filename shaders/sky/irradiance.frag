// Diffuse environment light as 9 spherical-harmonics coefficients (one per texel of a 9x1
// target): the environment cubemap (sky and clouds) above the horizon, the ground lit by
// the sun and sky below. The cube holds radiance already scaled by the sun's illuminance;
// the coefficients are per unit illuminance, as the lighting pass expects.
#define SAMPLES_TRANSMITTANCE
#include "sky/atmosphere.glsl"
#include "sky/sh.glsl"
uniform samplerCube t_sky_environment;
uniform float u_sun_illuminance;
uniform vec3 u_sky_sun;
uniform float u_sky_radius;
out vec4 o_colour;
void main() {
    int k = int(gl_FragCoord.x);
    const int NT = 16, NP = 32;
    vec3 acc = vec3(0.0);
    vec3 ground = GROUND_ALBEDO / PI * sun_transmittance(ATMOSPHERE_BOTTOM + 0.01, u_sky_sun.y) * max(u_sky_sun.y, 0.0);
    float scale = 1.0 / (PI * max(u_sun_illuminance, 1e-6));  // back to per unit illuminance
    vec3 zenith = texture(t_sky_environment, vec3(0.0, 1.0, 0.0)).rgb * scale;
    for (int a = 0; a < NT; ++a)
        for (int b = 0; b < NP; ++b) {
            float ct = 1.0 - 2.0 * (float(a) + 0.5) / float(NT);
            float st = sqrt(1.0 - ct * ct);
            float phi = 2.0 * PI * (float(b) + 0.5) / float(NP);
            vec3 d = vec3(st * cos(phi), ct, st * sin(phi));
            vec3 l = texture(t_sky_environment, d).rgb * scale;
            if (d.y < 0.0)
                l += ground + GROUND_ALBEDO * zenith * 0.5;  // sunlit ground and sky bounce
            acc += l * sh_basis(d, k);
        }
    o_colour = vec4(acc * (4.0 * PI / float(NT * NP)), 1.0);
}
