// Transmittance LUT: optical depth from (r, mu) to the top of the atmosphere.
#include "sky/atmosphere.glsl"
in vec2 v_uv;
out vec4 o_colour;
void main() {
    float r, mu;
    transmittance_r_mu(v_uv, r, mu);
    float len = max(ray_sphere(r, mu, ATMOSPHERE_TOP), 0.0);
    const int STEPS = 40;
    vec3 depth = vec3(0.0);
    for (int i = 0; i < STEPS; ++i) {
        float t = (float(i) + 0.5) * len / float(STEPS);
        float h = sqrt(r * r + t * t + 2.0 * r * mu * t) - ATMOSPHERE_BOTTOM;
        depth += medium(h).extinction * (len / float(STEPS));
    }
    o_colour = vec4(exp(-depth), 1.0);
}
