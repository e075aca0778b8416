// Luminance of hdr at half size: r log2 (its mips average to the log-average, the auto
// exposure's input), g linear (its mips are the blurs of Reinhard's local operator).
in vec2 v_uv;
uniform sampler2D t_source;
out vec4 o_lum;

void main() {
    float l = max(dot(texture(t_source, v_uv).rgb, vec3(0.2126, 0.7152, 0.0722)), 1e-6);
    o_lum = vec4(log2(l), l, 0.0, 1.0);
}
