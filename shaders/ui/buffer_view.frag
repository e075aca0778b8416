// One tile of the split-screen buffer view: colour, depth (camera or light), a normal map,
// a single channel as grey, or layer 0 of a texture array (ARRAY).
in vec2 v_uv;
#if ARRAY
uniform sampler2DArray t_source;
#else
uniform sampler2D t_source;
#endif
uniform int u_mode;
out vec4 o_colour;

void main() {
#if ARRAY
    vec4 v = texture(t_source, vec3(v_uv, 0.0));
#else
    vec4 v = texture(t_source, v_uv);
#endif
    if (u_mode == 1) {         // perspective depth: linearise towards the near plane
        o_colour = vec4(vec3(1.0 - pow(v.r, 64.0)), 1.0);
    } else if (u_mode == 3) {  // orthographic depth (shadow map): linear, stretched
        o_colour = vec4(vec3(v.r >= 1.0 ? 1.0 : smoothstep(0.45, 1.0, v.r)), 1.0);
    } else if (u_mode == 4) {  // one channel: grey
        o_colour = vec4(vec3(v.r), 1.0);
    } else if (u_mode == 5) {  // eye depth in metres (0: nothing): bright near, dark far
        o_colour = vec4(vec3(v.r > 0.0 ? 0.15 + 0.85 * exp(-v.r / 80.0) : 0.0), 1.0);
    } else if (u_mode == 6) {  // thickness in metres
        o_colour = vec4(vec3(1.0 - exp(-v.r / 4.0)), 1.0);
    } else if (u_mode == 2) {
        o_colour = vec4(v.xyz * 0.5 + 0.5, 1.0);
    } else {
        o_colour = vec4(v.rgb, 1.0);
    }
}
