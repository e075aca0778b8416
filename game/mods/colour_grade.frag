// Example mod effect: colour grading through a LUT_SIZE^3 table stored as a strip of blue
// slices (texel (b * LUT_SIZE + r, g)), trilinear: bilinear in each slice, mixed across two.
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_colour_grade_lut;
uniform float u_amount;
out vec4 o_colour;

vec3 graded(vec3 c) {
    float n = LUT_SIZE;
    c = clamp(c, 0.0, 1.0);
    float slice = c.b * (n - 1.0);
    float s0 = floor(slice);
    float s1 = min(s0 + 1.0, n - 1.0);
    vec2 inside = vec2(c.r * (n - 1.0) + 0.5, c.g * (n - 1.0) + 0.5);
    vec2 size = vec2(n * n, n);
    vec3 a = texture(t_colour_grade_lut, (vec2(s0 * n, 0.0) + inside) / size).rgb;
    vec3 b = texture(t_colour_grade_lut, (vec2(s1 * n, 0.0) + inside) / size).rgb;
    return mix(a, b, slice - s0);
}

void main() {
    vec4 c = texture(t_source, v_uv);
    o_colour = vec4(mix(c.rgb, graded(c.rgb), u_amount), c.a);
}
