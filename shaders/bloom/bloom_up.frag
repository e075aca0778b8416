// Upsample with a 3x3 tent (weights 1 2 1 / 2 4 2 / 1 2 1, / 16) of the coarser level,
// blended with this level's downsample: mix(down, up, scatter) keeps the light.
#ifndef LEVEL
#define LEVEL t_bloom_down1
#endif
in vec2 v_uv;
uniform sampler2D t_source;      // the coarser level (upsampled)
uniform sampler2D LEVEL;         // this level's downsample, t_bloom_down<i>
uniform float u_scatter;
out vec4 o_colour;

vec3 tent(vec2 uv) {
    vec2 t = 1.0 / vec2(textureSize(t_source, 0));
    vec3 s = texture(t_source, uv).rgb * 4.0;
    s += (texture(t_source, uv + vec2(t.x, 0)).rgb + texture(t_source, uv - vec2(t.x, 0)).rgb
        + texture(t_source, uv + vec2(0, t.y)).rgb + texture(t_source, uv - vec2(0, t.y)).rgb) * 2.0;
    s += texture(t_source, uv + t).rgb + texture(t_source, uv - t).rgb
       + texture(t_source, uv + vec2(t.x, -t.y)).rgb + texture(t_source, uv + vec2(-t.x, t.y)).rgb;
    return s / 16.0;
}

void main() {
    vec3 down = texture(LEVEL, v_uv).rgb;
    o_colour = vec4(mix(down, tent(v_uv), u_scatter), 1.0);
}
