// Example mod effect: film grain, stronger in the mid-tones, changing every frame.
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_intensity;  // relative brightness change of a grain
uniform float u_size;       // grain size in pixels
uniform float u_time;       // the frame's time, s
out vec4 o_colour;

float hash(vec2 p) {
    vec3 q = fract(vec3(p.xyx) * 0.1031);
    q += dot(q, q.yzx + 33.33);
    return fract((q.x + q.y) * q.z);
}

void main() {
    vec4 c = texture(t_source, v_uv);
    vec2 cell = floor(gl_FragCoord.xy / u_size);
    float n = hash(cell + floor(u_time * 24.0) * vec2(17.0, 59.0)) - 0.5;
    float luma = dot(c.rgb, vec3(0.2126, 0.7152, 0.0722));
    float midtones = 1.0 - abs(2.0 * clamp(luma / (1.0 + luma), 0.0, 1.0) - 1.0);
    o_colour = vec4(c.rgb * (1.0 + 2.0 * n * u_intensity * midtones), c.a);
}
