// One tile of the split-screen buffer view: colour, linearised depth or a normal map.
in vec2 v_uv;
uniform sampler2D t_source;
uniform int u_mode;
out vec4 o_colour;

void main() {
    vec4 v = texture(t_source, v_uv);
    if (u_mode == 1) {
        float linear = 1.0 - pow(v.r, 64.0);
        o_colour = vec4(vec3(linear), 1.0);
    } else if (u_mode == 2) {
        o_colour = vec4(v.xyz * 0.5 + 0.5, 1.0);
    } else {
        o_colour = vec4(v.rgb, 1.0);
    }
}
