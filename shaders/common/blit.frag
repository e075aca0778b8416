// Copies a texture to the bound framebuffer (present to the window).
in vec2 v_uv;
uniform sampler2D t_source;
out vec4 o_colour;

void main() {
    o_colour = texture(t_source, v_uv);
}
