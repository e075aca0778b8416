// Depth-aware (bilateral) 4x4 blur of the half-resolution AO, upsampling to full size:
// taps whose view depth differs from this pixel's are weighted down, so occlusion does
// not bleed across a silhouette (no halo around a tree or a ridge against the far ground).
in vec2 v_uv;
uniform sampler2D t_ao_raw;
uniform sampler2D t_depth;
uniform mat4 u_inv_proj;
out vec4 o_ao;

float view_z(vec2 uv) {
    float d = texture(t_depth, uv).r;
    vec4 c = u_inv_proj * vec4(uv * 2.0 - 1.0, d * 2.0 - 1.0, 1.0);
    return c.z / c.w;
}

void main() {
    ivec2 half_size = textureSize(t_ao_raw, 0);
    float z = view_z(v_uv);
    vec2 base = v_uv * vec2(half_size) - 0.5;
    ivec2 origin = ivec2(floor(base)) - 1;
    float sum = 0.0, weights = 0.0;
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            ivec2 texel = clamp(origin + ivec2(i, j), ivec2(0), half_size - 1);
            vec2 tuv = (vec2(texel) + 0.5) / vec2(half_size);
            vec2 dist = vec2(texel) - base;
            float spatial = exp(-dot(dist, dist) / 2.0);
            float dz = abs(view_z(tuv) - z) / max(abs(z), 1e-3);
            float w = spatial * exp(-dz * dz / (0.02 * 0.02)) + 1e-6 * spatial;
            sum += w * texelFetch(t_ao_raw, texel, 0).r;
            weights += w;
        }
    }
    o_ao = vec4(sum / weights, 0.0, 0.0, 1.0);
}
