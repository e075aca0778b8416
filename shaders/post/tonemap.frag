// Exposure tone mapping (the report's variable exposure) with an ACES-style curve, then sRGB.
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_exposure;

out vec4 o_colour;

vec3 aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
    vec3 hdr = texture(t_source, v_uv).rgb * u_exposure;
    vec3 ldr = pow(aces(hdr), vec3(1.0 / 2.2));
    o_colour = vec4(ldr, 1.0);
}
