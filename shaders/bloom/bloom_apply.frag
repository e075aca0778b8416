// Energy-conserving bloom: take the thresholded light out of the pixel and add the
// spread-out light back, hdr + intensity * (bloom - bright(hdr)).
#include "bloom/bloom_threshold.glsl"
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_bloom_up1;
uniform float u_threshold;
uniform float u_knee;
uniform float u_intensity;
out vec4 o_colour;

void main() {
    vec3 c = texture(t_source, v_uv).rgb;
    vec3 spread = texture(t_bloom_up1, v_uv).rgb;
    o_colour = vec4(c + u_intensity * (spread - bloom_bright(c, u_threshold, u_knee)), 1.0);
}
