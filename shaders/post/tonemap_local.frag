// Local tone mapping. OPERATOR 1: the report's variable exposure adapted per pixel from
// its 24 neighbours (5x5 mean luminance), through 1 - exp(-x). OPERATOR 2: Reinhard et al.
// 2002 dodging-and-burning: the largest centre-surround scale without strong contrast
// (the mips of the linear luminance as blurs) sets the pixel's adaptation, L / (1 + V1).
// OPERATOR 3: exposure fusion (Mertens et al. 2007, for games Wronski 2022): the pixel at
// nine exposures 2^-8..2^8 through the ACES curve, blended with weights for how well
// exposed each is in the pixel's neighbourhood (the geometric mean luminance of a coarse
// mip), so the chosen exposure varies smoothly and the detail inside a region keeps its
// contrast.
#ifndef OPERATOR
#define OPERATOR 1
#endif
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_exposure;   // adapted log2 average luminance (auto exposure)
#if OPERATOR >= 2
uniform sampler2D t_luminance;  // r log2, g linear luminance at half size, with mips
uniform int u_levels;
#endif
uniform float u_exposure;
uniform int u_auto;
uniform float u_key;
uniform float u_local;          // report: weight of the neighbourhood in the exposure
out vec4 o_colour;

float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

vec3 aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
    float exposure = u_exposure;
    if (u_auto != 0)
        exposure *= u_key / exp2(texelFetch(t_exposure, ivec2(0), 0).r);
    vec3 c = texture(t_source, v_uv).rgb * exposure;
    float l = max(luminance(c), 1e-6);
#if OPERATOR == 1
    ivec2 size = textureSize(t_source, 0);
    ivec2 p = ivec2(v_uv * vec2(size));  // the source's texel: it may be smaller (render scale)
    float sum = 0.0;
    for (int j = -2; j <= 2; ++j)
        for (int i = -2; i <= 2; ++i)
            sum += luminance(texelFetch(t_source, clamp(p + ivec2(i, j), ivec2(0), size - 1), 0).rgb);
    float local = max(sum / 25.0 * exposure, 1e-6);
    // the neighbourhood's mean is brought towards the key, by u_local
    float e = pow(u_key / local, u_local);
    vec3 mapped = 1.0 - exp(-c * e * 2.0);
#elif OPERATOR == 3
    float around = exp2(textureLod(t_luminance, v_uv, 3.0).r) * exposure;
    vec3 sum = vec3(0.0);
    float weights = 0.0;
    for (int k = -4; k <= 4; ++k) {
        float e = exp2(2.0 * float(k));
        float m = pow(aces(vec3(around * e)).r, 1.0 / 2.2);  // its display value, 0..1
        float w = exp(-(m - 0.5) * (m - 0.5) / (2.0 * 0.2 * 0.2)) + 1e-5;
        sum += w * aces(c * e);
        weights += w;
    }
    vec3 mapped = sum / weights;
#else
    const float phi = 8.0, eps = 0.05;
    float v1 = l;
    for (int i = 0; i < u_levels - 1; ++i) {
        float s = exp2(float(i + 1));  // the scale in full-size pixels
        float a = textureLod(t_luminance, v_uv, float(i)).g * exposure;
        float b = textureLod(t_luminance, v_uv, float(i + 1)).g * exposure;
        float activity = (a - b) / (exp2(phi) * u_key / (s * s) + a);
        if (abs(activity) > eps)
            break;
        v1 = a;
    }
    vec3 mapped = c / (1.0 + v1);
#endif
    o_colour = vec4(pow(clamp(mapped, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
