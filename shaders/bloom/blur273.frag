// The report's blur: the 25 texels around this one weighted with its 5x5 kernel / 273.
in vec2 v_uv;
uniform sampler2D t_source;
out vec4 o_colour;

const float K[25] = float[25](1.0, 4.0, 7.0, 4.0, 1.0,
                              4.0, 16.0, 26.0, 16.0, 4.0,
                              7.0, 26.0, 41.0, 26.0, 7.0,
                              4.0, 16.0, 26.0, 16.0, 4.0,
                              1.0, 4.0, 7.0, 4.0, 1.0);

void main() {
    ivec2 size = textureSize(t_source, 0);
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 sum = vec4(0.0);
    for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 5; ++i)
            sum += K[j * 5 + i] * texelFetch(t_source, clamp(p + ivec2(i - 2, j - 2), ivec2(0),
                                                            size - 1), 0);
    o_colour = vec4(sum.rgb / 273.0, 1.0);
}
