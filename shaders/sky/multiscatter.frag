// Multiple-scattering LUT (Hillaire 2020, section 5.5): for each (height, sun zenith), the
// second-order light L2 and the transfer f_ms over 64 directions; result L2 / (1 - f_ms).
#define SAMPLES_TRANSMITTANCE
#include "sky/atmosphere.glsl"
in vec2 v_uv;
out vec4 o_colour;
void main() {
    float mu_s = v_uv.x * 2.0 - 1.0;
    float r = ATMOSPHERE_BOTTOM + clamp(v_uv.y, 0.002, 0.998) * (ATMOSPHERE_TOP - ATMOSPHERE_BOTTOM);
    vec3 pos = vec3(0.0, r, 0.0);
    vec3 sun = vec3(sqrt(max(0.0, 1.0 - mu_s * mu_s)), mu_s, 0.0);
    vec3 l2 = vec3(0.0), fms = vec3(0.0);
    const int N = 8;
    const int STEPS = 16;
    for (int a = 0; a < N; ++a)
        for (int b = 0; b < N; ++b) {
            float theta = acos(1.0 - 2.0 * (float(a) + 0.5) / float(N));
            float phi = 2.0 * PI * (float(b) + 0.5) / float(N);
            vec3 dir = vec3(sin(theta) * cos(phi), cos(theta), sin(theta) * sin(phi));
            float mu = dir.y;
            bool ground;
            float len = ray_length(r, mu, ground);
            float dt = len / float(STEPS);
            vec3 trans = vec3(1.0), lum = vec3(0.0), f = vec3(0.0);
            for (int i = 0; i < STEPS; ++i) {
                vec3 p = pos + dir * ((float(i) + 0.5) * dt);
                float rr = length(p);
                Medium m = medium(rr - ATMOSPHERE_BOTTOM);
                vec3 scat = m.rayleigh + m.mie;
                vec3 ts = sun_transmittance(rr, dot(p / rr, sun));
                vec3 st = exp(-m.extinction * dt);
                vec3 w = (1.0 - st) / max(m.extinction, vec3(1e-7));
                lum += trans * ts * scat * (1.0 / (4.0 * PI)) * w;
                f += trans * scat * w;
                trans *= st;
            }
            if (ground) {  // light bounced off the ground
                vec3 p = pos + dir * len;
                float mg = max(dot(normalize(p), sun), 0.0);
                lum += trans * sun_transmittance(length(p), mg) * mg * GROUND_ALBEDO / PI;
            }
            l2 += lum / float(N * N);
            fms += f / float(N * N) * (1.0 / (4.0 * PI)) * 4.0 * PI;
        }
    o_colour = vec4(l2 / max(vec3(1.0) - fms, vec3(1e-3)), 1.0);
}
