// Example mod effect: shimmer the lower half of the image.
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_strength;
uniform float u_time;
out vec4 o_colour;

void main() {
    float w = (1.0 - smoothstep(0.3, 0.6, v_uv.y)) * u_strength;
    vec2 offset = vec2(sin(v_uv.y * 180.0 + u_time), cos(v_uv.x * 140.0 + u_time * 0.7)) * w;
    o_colour = texture(t_source, v_uv + offset);
}
