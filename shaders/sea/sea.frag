// The open sea in the G-buffer: deep water colour, animated wave normals, strong specular.
in vec3 v_world;
uniform float u_time;
uniform vec3 u_colour;

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

void main() {
    vec2 p = v_world.xz;
    float t = u_time;
    vec2 slope = 0.05 * vec2(cos(p.x * 0.11 + t * 1.3), cos(p.y * 0.13 + t * 1.1))
               + 0.03 * vec2(cos((p.x + p.y) * 0.31 + t * 2.1), cos((p.x - p.y) * 0.27 + t * 1.7));
    o_albedo = vec4(u_colour, 1.0);
    o_normal = vec4(normalize(vec3(-slope.x, 1.0, -slope.y)), 1.0);
    o_material = vec4(0.9, 180.0 / 256.0, WATER_MATERIAL_ID / 255.0, 1.0);
}
