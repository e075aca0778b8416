// Geometry clipmap vertex shader: heights, normals and materials come from the
// level's toroidal texture (layer u_level of the arrays), fetched by grid position.
// Near the level's outer border everything blends towards the next coarser level
// (the transition alpha of Asirvatham & Hoppe), so borders match and nothing pops.
// The shape constants are uniforms set from the ClipmapConfig (the one source).
const int MATERIAL_COUNT = CLIPMAP_MATERIAL_SLOTS;  // material weights travel as two vec4s
const int LAYER_COUNT = CLIPMAP_SPLAT_LAYERS;       // and summed per splat layer, vec4 + vec2
in vec2 in_grid;

uniform ivec2 u_patch;        // patch corner in absolute level cells
uniform int u_level;
uniform int u_coarsest;
uniform float u_scale;        // world cells per level cell (2^level)
uniform vec2 u_world_origin;  // world position of grid point (0, 0)
uniform float u_spacing;      // metres per world cell
uniform vec2 u_viewer;        // x, z where the levels were placed (the camera, unless locked)
uniform mat4 u_view_proj;
uniform int u_clip_n;         // vertices per level side
uniform int u_tex_mask;       // level texture size - 1 (a power of two minus one)
uniform float u_blend_w;      // transition band width in level cells
uniform int u_morph;          // 1: blend towards the coarser level
uniform sampler2DArray t_clipmap_height;
uniform sampler2DArray t_clipmap_normal;
uniform vec3 u_material_base[MATERIAL_COUNT];  // each material's albedo at texel red 0
uniform vec2 u_material_spec[MATERIAL_COUNT];
const int MATERIAL_LAYER[MATERIAL_COUNT] = CLIPMAP_MATERIAL_LAYERS;

out vec3 v_world;
out vec3 v_normal;
out vec4 v_mat0;   // material weights 0..3
out vec4 v_mat1;   // material weights 4..7
out vec4 v_layer0; // layer weights 0..3
out vec2 v_layer1; // layer weights 4..5
out vec3 v_base;   // albedo at texel red 0 and specular, weighted (both linear in the weights)
out vec2 v_spec;
out float v_alpha;

float fetch_height(ivec2 ij, int level) {
    return texelFetch(t_clipmap_height, ivec3(ij & ivec2(u_tex_mask), level), 0).r;
}

vec4 fetch_normal(ivec2 ij, int level) {
    return texelFetch(t_clipmap_normal, ivec3(ij & ivec2(u_tex_mask), level), 0);
}

void add_material(inout vec4 w0, inout vec4 w1, float code, float weight) {
    int id = clamp(int(code * 255.0 + 0.5), 0, MATERIAL_COUNT - 1);
    if (id < 4) w0[id] += weight; else w1[id - 4] += weight;
}

void main() {
    ivec2 ij = u_patch + ivec2(in_grid);
    float h = fetch_height(ij, u_level);
    vec4 nm = fetch_normal(ij, u_level);
    vec3 n = nm.xyz * 2.0 - 1.0;
    vec4 w0 = vec4(0.0), w1 = vec4(0.0);
    add_material(w0, w1, nm.a, 1.0);

    vec2 viewer = (u_viewer - u_world_origin) / (u_spacing * u_scale);
    vec2 d = abs(vec2(ij) - viewer);
    float half_extent = float(u_clip_n - 1) * 0.5;
    vec2 a2 = clamp((d - (half_extent - 1.0 - u_blend_w)) / u_blend_w, 0.0, 1.0);
    float alpha = (u_level < u_coarsest && u_morph == 1) ? max(a2.x, a2.y) : 0.0;
    if (alpha > 0.0) {
        // The coarser level's surface at this vertex: its texel, the middle of a coarse
        // edge, or (odd x and z) the middle of the cell's diagonal, which every patch
        // draws from (x + 1, z) to (x, z + 1); so alpha = 1 reproduces the coarse mesh.
        ivec2 lo = ivec2(floor(vec2(ij) * 0.5));
        ivec2 hi = ivec2(ceil(vec2(ij) * 0.5));
        int c = u_level + 1;
        ivec2 p10 = ivec2(hi.x, lo.y), p01 = ivec2(lo.x, hi.y);
        bool centre = ((ij.x & 1) == 1) && ((ij.y & 1) == 1);
        vec4 k = centre ? vec4(0.0, 0.5, 0.5, 0.0) : vec4(0.25);  // weights of lo, p10, p01, hi
        float hc = k.x * fetch_height(lo, c) + k.y * fetch_height(p10, c)
                 + k.z * fetch_height(p01, c) + k.w * fetch_height(hi, c);
        vec4 n00 = fetch_normal(lo, c), n10 = fetch_normal(p10, c);
        vec4 n01 = fetch_normal(p01, c), n11 = fetch_normal(hi, c);
        vec3 nc = (k.x * n00.xyz + k.y * n10.xyz + k.z * n01.xyz + k.w * n11.xyz) * 2.0 - 1.0;
        vec4 c0 = vec4(0.0), c1 = vec4(0.0);
        add_material(c0, c1, n00.a, k.x);
        add_material(c0, c1, n10.a, k.y);
        add_material(c0, c1, n01.a, k.z);
        add_material(c0, c1, n11.a, k.w);
        h = mix(h, hc, alpha);
        n = mix(n, nc, alpha);
        w0 = mix(w0, c0, alpha);
        w1 = mix(w1, c1, alpha);
    }
    v_normal = normalize(n);
    v_mat0 = w0;
    v_mat1 = w1;
    float lw[LAYER_COUNT];
    for (int i = 0; i < LAYER_COUNT; ++i) lw[i] = 0.0;
    v_base = vec3(0.0);
    v_spec = vec2(0.0);
    for (int i = 0; i < MATERIAL_COUNT; ++i) {
        float wi = i < 4 ? w0[i] : w1[i - 4];
        lw[MATERIAL_LAYER[i]] += wi;
        v_base += wi * u_material_base[i];
        v_spec += wi * u_material_spec[i];
    }
    v_layer0 = vec4(lw[0], lw[1], lw[2], lw[3]);
    v_layer1 = vec2(lw[4], lw[5]);
    v_alpha = alpha;
    vec2 xz = u_world_origin + vec2(ij) * (u_scale * u_spacing);
    v_world = vec3(xz.x, h, xz.y);
    gl_Position = u_view_proj * vec4(v_world, 1.0);
}
