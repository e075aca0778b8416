// The scene as it was, copied into the pass's fresh HDR texture (every texel), at the far
// end of the pass's depth range so that the water surfaces drawn next pass the depth test.
in vec2 v_uv;
uniform sampler2D t_hdr;
out vec4 o_colour;

void main() {
    o_colour = texelFetch(t_hdr, ivec2(gl_FragCoord.xy), 0);  // exact, texel for texel
    gl_FragDepth = 0.99999;
}
