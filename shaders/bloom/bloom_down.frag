// 13-tap downsample (Jimenez 2014): four overlapping 2x2 boxes around the centre and
// the centre box, weighted 0.5 and 4 x 0.125; the weights sum to 1, so the level keeps
// its mean (its light). PREFILTER: the first level applies the soft-knee threshold.
#include "bloom/bloom_threshold.glsl"
#ifndef PREFILTER
#define PREFILTER 0
#endif
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_threshold;
uniform float u_knee;
out vec4 o_colour;

vec3 tap(vec2 uv) {
    vec3 c = texture(t_source, uv).rgb;
#if PREFILTER
    c = bloom_bright(c, u_threshold, u_knee);
#endif
    return c;
}

void main() {
    vec2 t = 1.0 / vec2(textureSize(t_source, 0));
    vec3 a = tap(v_uv + t * vec2(-2, 2)), b = tap(v_uv + t * vec2(0, 2)), c = tap(v_uv + t * vec2(2, 2));
    vec3 d = tap(v_uv + t * vec2(-2, 0)), e = tap(v_uv), f = tap(v_uv + t * vec2(2, 0));
    vec3 g = tap(v_uv + t * vec2(-2, -2)), h = tap(v_uv + t * vec2(0, -2)), i = tap(v_uv + t * vec2(2, -2));
    vec3 j = tap(v_uv + t * vec2(-1, 1)), k = tap(v_uv + t * vec2(1, 1));
    vec3 l = tap(v_uv + t * vec2(-1, -1)), m = tap(v_uv + t * vec2(1, -1));
    vec3 sum = (j + k + l + m) * 0.125;
    sum += (a + b + d + e) * 0.03125 + (b + c + e + f) * 0.03125;
    sum += (d + e + g + h) * 0.03125 + (e + f + h + i) * 0.03125;
    o_colour = vec4(sum, 1.0);
}
