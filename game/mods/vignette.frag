// Example mod effect: the lens's fall-off towards the corners (in HDR, before tone mapping).
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_strength;   // light lost in the corners
uniform float u_radius;     // where the fall-off starts, 1 = a corner
out vec4 o_colour;

void main() {
    float d = length(v_uv - 0.5) / length(vec2(0.5));
    float fall = smoothstep(u_radius, 1.0, d);
    vec4 c = texture(t_source, v_uv);
    o_colour = vec4(c.rgb * (1.0 - u_strength * fall), c.a);
}
