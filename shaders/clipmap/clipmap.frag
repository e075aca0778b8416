// Geometry clipmap fragment shader: texture splatting of the procedural layers by the
// interpolated material weights, normal mapping in the vertex tangent frame, G-buffer out.
// The material table (layer, tint, specular per id) comes as uniforms from
// engine.terrain.clipmap.splat.MATERIAL_LAYERS.
#include "common/gbuffer.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec3 v_tangent;
in vec3 v_bitangent;
in vec4 v_mat0;
in vec4 v_mat1;
in float v_alpha;

uniform sampler2DArray t_clipmap_splat_albedo;
uniform sampler2DArray t_clipmap_splat_normal;
uniform int u_debug;      // 0 shaded, 1 colour by level
uniform int u_level;
uniform float u_tile_m;   // metres per texture repeat
const int MATERIAL_COUNT = CLIPMAP_MATERIAL_SLOTS;
uniform int u_material_layer[MATERIAL_COUNT];
uniform vec3 u_material_tint[MATERIAL_COUNT];
uniform vec2 u_material_spec[MATERIAL_COUNT];

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

const vec3 LEVEL_COLOURS[6] = vec3[6](vec3(0.9, 0.2, 0.2), vec3(0.2, 0.8, 0.2),
    vec3(0.2, 0.4, 0.95), vec3(0.95, 0.85, 0.2), vec3(0.8, 0.3, 0.9), vec3(0.2, 0.85, 0.9));

void main() {
    float w[MATERIAL_COUNT];
    for (int i = 0; i < 4; ++i) { w[i] = v_mat0[i]; w[i + 4] = v_mat1[i]; }
    float total = 0.0;
    int dominant = 0;
    for (int i = 0; i < MATERIAL_COUNT; ++i) {
        total += w[i];
        if (w[i] > w[dominant]) dominant = i;
    }
    total = max(total, 1e-4);
    vec2 uv = v_world.xz / u_tile_m;
    vec3 albedo = vec3(0.0);
    vec3 tn = vec3(0.0);
    vec2 spec = vec2(0.0);
    for (int i = 0; i < MATERIAL_COUNT; ++i) {
        float wi = w[i] / total;
        if (wi < 0.002) continue;
        vec3 st = vec3(uv, float(u_material_layer[i]));
        albedo += wi * u_material_tint[i] * texture(t_clipmap_splat_albedo, st).rgb;
        tn += wi * (texture(t_clipmap_splat_normal, st).xyz * 2.0 - 1.0);
        spec += wi * u_material_spec[i];
    }
    vec3 n = normalize(v_normal);
    vec3 t = normalize(v_tangent - n * dot(n, v_tangent));
    vec3 b = normalize(v_bitangent - n * dot(n, v_bitangent) - t * dot(t, v_bitangent));
    vec3 mapped = normalize(t * tn.x + b * tn.y + n * max(tn.z, 0.05));
    if (u_debug == 1) {
        albedo = LEVEL_COLOURS[u_level % 6] * mix(1.0, 0.6, v_alpha);
    }
    o_albedo = vec4(albedo, 1.0);
    o_normal = vec4(mapped, 1.0);
    o_material = pack_material(spec.x, spec.y, float(dominant));
}
