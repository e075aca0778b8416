// The report's bright pass at half size: the average of the 2x2 texels under this one,
// kept where its luminance is over the threshold.
#include "bloom/bloom_threshold.glsl"
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_threshold;
uniform float u_knee;
out vec4 o_colour;

void main() {
    vec3 c = texture(t_source, v_uv).rgb;  // bilinear at the 2x2 centre: their average
    o_colour = vec4(bloom_bright(c, u_threshold, u_knee), 1.0);
}
