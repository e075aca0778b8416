// Exposure tone mapping (the report's variable exposure) with an ACES-style curve, then sRGB.
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_exposure;   // adapted log2 average luminance (auto exposure)
uniform float u_exposure;
uniform int u_auto;             // 0: no auto exposure this frame
uniform float u_key;

out vec4 o_colour;

#include "post/night_vision.glsl"

vec3 aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
    float exposure = u_exposure;
    if (u_auto != 0)
        exposure *= u_key / exp2(texelFetch(t_exposure, ivec2(0), 0).r);
    vec3 hdr = night_vision(texture(t_source, v_uv).rgb * exposure);
    vec3 ldr = pow(aces(hdr), vec3(1.0 / 2.2));
    o_colour = vec4(ldr, 1.0);
}
