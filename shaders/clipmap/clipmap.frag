// Geometry clipmap fragment shader: texture splatting of the procedural layers by the
// interpolated material weights, normal mapping in the tangent frame of the interpolated
// normal, G-buffer out. The material table comes from engine.terrain.clipmap.splat: each
// id's layer as a constant (material_defines), its colour and specular as uniforms
// (material_uniforms); the vertex shader weights what is linear in the weights (the
// colour at texel red 0, the specular values, the per-layer weights).
// Each layer is one packed texel (r mixes the material's dark and light colour, gba is the
// normal), and only the SPLAT_TAPS layers of largest weight are sampled: a triangle
// between vertices of one material each has at most three. The software rasteriser runs
// every tap of a loop whatever the weight, so the number of taps is what costs; indices
// stay constant where they can (a per-pixel index into an array is a gather there).
#include "common/gbuffer.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec4 v_mat0;
in vec4 v_mat1;
in vec4 v_layer0;  // layer weights 0..3 (the material weights summed per layer)
in vec2 v_layer1;  // layer weights 4..5
in vec3 v_base;    // the weighted materials' albedo at texel red 0
in vec2 v_spec;    // their specular strength and shininess
in float v_alpha;

uniform sampler2DArray t_clipmap_splat;
uniform int u_debug;      // 0 shaded, 1 colour by level
uniform int u_level;
uniform float u_tile_m;   // metres per texture repeat
const int MATERIAL_COUNT = CLIPMAP_MATERIAL_SLOTS;
const int LAYER_COUNT = CLIPMAP_SPLAT_LAYERS;
const int SPLAT_TAPS = CLIPMAP_SPLAT_TAPS;
const int MATERIAL_LAYER[MATERIAL_COUNT] = CLIPMAP_MATERIAL_LAYERS;
uniform vec3 u_material_range[MATERIAL_COUNT];  // albedo = base + range * texel.r

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

const vec3 LEVEL_COLOURS[6] = vec3[6](vec3(0.9, 0.2, 0.2), vec3(0.2, 0.8, 0.2),
    vec3(0.2, 0.4, 0.95), vec3(0.95, 0.85, 0.2), vec3(0.8, 0.3, 0.9), vec3(0.2, 0.85, 0.9));

void main() {
    // the weights sum to 1 at every vertex, so nothing here divides by their total
    float w[MATERIAL_COUNT];
    for (int i = 0; i < 4; ++i) { w[i] = v_mat0[i]; w[i + 4] = v_mat1[i]; }
    int dominant = 0;
    float top = w[0];
    for (int i = 1; i < MATERIAL_COUNT; ++i) if (w[i] > top) { top = w[i]; dominant = i; }
    float lw[LAYER_COUNT];
    for (int i = 0; i < 4; ++i) lw[i] = v_layer0[i];
    for (int i = 4; i < LAYER_COUNT; ++i) lw[i] = v_layer1[i - 4];
    vec2 uv = v_world.xz / u_tile_m;
    // red of each layer sampled; a layer left out (a fourth one or more, only in transition
    // bands) keeps the middle of its colour range, and its normal is renormalised away
    float red[LAYER_COUNT];
    for (int i = 0; i < LAYER_COUNT; ++i) red[i] = 0.5;
    vec3 tn = vec3(0.0);
    float taken = 0.0;
    for (int k = 0; k < SPLAT_TAPS; ++k) {
        int best = 0;
        float wk = lw[0];
        for (int i = 1; i < LAYER_COUNT; ++i) if (lw[i] > wk) { wk = lw[i]; best = i; }
        wk = max(wk, 0.0);
        vec4 texel = texture(t_clipmap_splat, vec3(uv, float(best)));
        for (int i = 0; i < LAYER_COUNT; ++i) {
            red[i] = i == best ? texel.r : red[i];
            lw[i] = i == best ? -1.0 : lw[i];
        }
        tn += wk * (texel.gba * 2.0 - 1.0);
        taken += wk;
    }
    vec3 albedo = v_base;
    for (int i = 0; i < MATERIAL_COUNT; ++i) albedo += (w[i] * red[MATERIAL_LAYER[i]]) * u_material_range[i];
    tn /= max(taken, 1e-4);
    // the surface's tangent along x, (1, dh/dx, 0) with dh/dx = -n.x / n.y (scaled by n.y),
    // orthonormal to the normal; the bitangent (along z) completes the frame
    vec3 n = normalize(v_normal);
    vec3 t = vec3(max(n.y, 1e-3), -n.x, 0.0);
    t = normalize(t - n * dot(n, t));
    vec3 b = cross(t, n);
    vec3 mapped = normalize(t * tn.x + b * tn.y + n * max(tn.z, 0.05));
    if (u_debug == 1) {
        albedo = LEVEL_COLOURS[u_level % 6] * mix(1.0, 0.6, v_alpha);
    }
    o_albedo = vec4(albedo, 1.0);
    o_normal = vec4(mapped, 1.0);
    o_material = pack_material(v_spec.x, v_spec.y, float(dominant));
}
