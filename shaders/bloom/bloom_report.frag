// The report's bloom composite: base + level * (bright + blur1 + blur2 + blur3 + blur4).
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_bloom_bright;
uniform sampler2D t_bloom_blur1;
uniform sampler2D t_bloom_blur2;
uniform sampler2D t_bloom_blur3;
uniform sampler2D t_bloom_blur4;
uniform float u_level;
out vec4 o_colour;

void main() {
    vec3 bloom = texture(t_bloom_bright, v_uv).rgb + texture(t_bloom_blur1, v_uv).rgb
               + texture(t_bloom_blur2, v_uv).rgb + texture(t_bloom_blur3, v_uv).rgb
               + texture(t_bloom_blur4, v_uv).rgb;
    o_colour = vec4(texture(t_source, v_uv).rgb + u_level * bloom, 1.0);
}
