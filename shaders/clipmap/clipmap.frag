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
// Triplanar mapping (TRIPLANAR 1, terrain.mapping=triplanar): where the ground is steep
// the layers are also sampled in the two vertical planes (x and z facing), blended by the
// normal, so a cliff keeps the texel density of flat ground instead of the top projection's
// streaks; a plane is skipped where its weight is 0. That code is compiled in only then:
// llvmpipe runs a branch's texture taps whether a pixel takes it or not, so even a branch
// never taken cost it 1.6x the pass.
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
uniform int u_debug;      // 0 shaded, 1 colour by level, 2 texel density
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

// texels per texture repeat along the most stretched direction of the surface, per
// u_tile_m metres (1 on flat ground): the smallest singular value of the map from the
// surface (an orthonormal tangent basis) to the texture coordinates of the projection of
// largest weight, from the screen-space derivatives (the texel-density debug view)
float texel_density(vec3 pw, vec3 n) {
    int axis = pw.x >= pw.y && pw.x >= pw.z ? 0 : (pw.y >= pw.z ? 1 : 2);
    vec2 uv = axis == 0 ? v_world.zy : axis == 1 ? v_world.xz : v_world.xy;
    vec3 e1 = normalize(abs(n.y) < 0.9 ? cross(n, vec3(0.0, 1.0, 0.0)) : cross(n, vec3(1.0, 0.0, 0.0)));
    vec3 e2 = cross(n, e1);
    vec3 px = dFdx(v_world), py = dFdy(v_world);
    mat2 surf = mat2(dot(px, e1), dot(px, e2), dot(py, e1), dot(py, e2));  // columns: x, y
    mat2 tex = mat2(dFdx(uv), dFdy(uv));
    if (abs(determinant(surf)) < 1e-12)
        return 0.0;
    mat2 m = tex * inverse(surf);  // texture metres per surface metre
    // singular values of a 2x2 matrix: sqrt of the eigenvalues of m^T m
    mat2 g = transpose(m) * m;
    float tr = g[0][0] + g[1][1], det = determinant(g);
    float lo = 0.5 * tr - sqrt(max(0.25 * tr * tr - det, 0.0));
    return sqrt(max(lo, 0.0));
}

// the SPLAT_TAPS layers of largest weight sampled at uv: each layer's red in `red` (a layer
// left out, a fourth one or more, only in transition bands, keeps the middle of its colour
// range) and their tangent-space detail normal, weighted (a left-out layer's renormalised
// away)
vec3 splat_taps(vec2 uv, out float red[LAYER_COUNT]) {
    float lw[LAYER_COUNT];
    for (int i = 0; i < 4; ++i) lw[i] = v_layer0[i];
    for (int i = 4; i < LAYER_COUNT; ++i) lw[i] = v_layer1[i - 4];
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
    return tn / max(taken, 1e-4);
}

#if TRIPLANAR
// the projections' weights on ground of normal n: the top one alone up to about 40
// degrees of slope, the vertical planes (by |n.x| and |n.z|) taking over towards 60; a
// plane of a few per cent is left out (and the rest renormalised)
vec3 plane_weights(vec3 n) {
    float top = smoothstep(0.45, 0.8, n.y);
    vec2 side = pow(abs(n.xz) + 1e-4, vec2(4.0));
    side /= side.x + side.y;
    vec3 pw = vec3(side.x * (1.0 - top), top, side.y * (1.0 - top));
    pw *= step(0.02, pw);
    return pw / (pw.x + pw.y + pw.z);
}

// the layers sampled in a vertical plane (axis 0: facing along x, the z-y plane; 2: along
// z, x-y) at uv: each layer's red added to red_acc times `weight`, and the detail normal
// blended onto n by the whiteout blend returned (unit)
vec3 plane_sample(int axis, vec2 uv, vec3 n, inout float red_acc[LAYER_COUNT], float weight) {
    float rk[LAYER_COUNT];
    vec3 tn = splat_taps(uv, rk);
    for (int i = 0; i < LAYER_COUNT; ++i) red_acc[i] += weight * rk[i];
    if (axis == 0) {
        vec3 d = vec3(tn.xy + n.zy, max(tn.z, 0.05) * abs(n.x));
        return normalize(vec3(d.z * sign(n.x), d.y, d.x));
    }
    vec3 d = vec3(tn.xy + n.xy, max(tn.z, 0.05) * abs(n.z));
    return normalize(vec3(d.x, d.y, d.z * sign(n.z)));
}
#endif

void main() {
    // the weights sum to 1 at every vertex, so nothing here divides by their total
    float w[MATERIAL_COUNT];
    for (int i = 0; i < 4; ++i) { w[i] = v_mat0[i]; w[i + 4] = v_mat1[i]; }
    int dominant = 0;
    float top = w[0];
    for (int i = 1; i < MATERIAL_COUNT; ++i) if (w[i] > top) { top = w[i]; dominant = i; }
    float red[LAYER_COUNT];
    vec3 tn = splat_taps(v_world.xz / u_tile_m, red);  // the top projection (the report's)
    vec3 albedo = v_base;
    for (int i = 0; i < MATERIAL_COUNT; ++i) albedo += (w[i] * red[MATERIAL_LAYER[i]]) * u_material_range[i];
    // the surface's tangent along x, (1, dh/dx, 0) with dh/dx = -n.x / n.y (scaled by n.y),
    // orthonormal to the normal; the bitangent (along z) completes the frame
    vec3 n = normalize(v_normal);
    vec3 t = vec3(max(n.y, 1e-3), -n.x, 0.0);
    t = normalize(t - n * dot(n, t));
    vec3 b = cross(t, n);
    vec3 mapped = normalize(t * tn.x + b * tn.y + n * max(tn.z, 0.05));
    vec3 pw = vec3(0.0, 1.0, 0.0);
#if TRIPLANAR
    if (n.y < 0.8) {  // steep: the vertical planes take over
        pw = plane_weights(n);
        if (pw.y < 1.0) {
            float side_red[LAYER_COUNT];
            for (int i = 0; i < LAYER_COUNT; ++i) side_red[i] = 0.0;
            vec3 side_n = vec3(0.0);
            if (pw.x > 0.0)
                side_n += pw.x * plane_sample(0, v_world.zy / u_tile_m, n, side_red, pw.x);
            if (pw.z > 0.0)
                side_n += pw.z * plane_sample(2, v_world.xy / u_tile_m, n, side_red, pw.z);
            albedo = v_base;
            for (int i = 0; i < MATERIAL_COUNT; ++i) {
                float r = pw.y * red[MATERIAL_LAYER[i]] + side_red[MATERIAL_LAYER[i]];
                albedo += (w[i] * r) * u_material_range[i];
            }
            mapped = normalize(pw.y * mapped + side_n);
        }
    }
#endif
    if (u_debug == 1) {
        albedo = LEVEL_COLOURS[u_level % 6] * mix(1.0, 0.6, v_alpha);
    } else if (u_debug == 2) {
        albedo = vec3(texel_density(pw, n) * 0.25, n.y * 0.5 + 0.5, 0.0);
    }
    o_albedo = vec4(albedo, 1.0);
    o_normal = vec4(mapped, 1.0);
    o_material = pack_material(v_spec.x, v_spec.y, float(dominant));
}
