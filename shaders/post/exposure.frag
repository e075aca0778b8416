// Eye adaptation: this frame's log-average luminance (the last mip of the log2
// luminance chain), clamped; the pass blends it over the previous value with alpha
// u_rate = 1 - exp(-speed dt), so the stored value follows it exponentially.
uniform sampler2D t_luminance;
uniform float u_rate;
uniform float u_min_ev;
uniform float u_max_ev;
uniform float u_lod;
out vec4 o_value;

void main() {
    float avg = textureLod(t_luminance, vec2(0.5), u_lod).r;
    o_value = vec4(clamp(avg, u_min_ev, u_max_ev), 0.0, 0.0, u_rate);
}
