// Ambient occlusion at half resolution. METHOD 0: the report's hemisphere kernel (random
// vectors around the normal, rotated by a 4x4 noise texture, depth compare with a range
// check and a 1/x^2 falloff). METHOD 1: ground-truth AO (Jimenez et al. 2016): horizon
// angles in screen-space slices, visible arc integrated with the cosine weight.
#ifndef METHOD
#define METHOD 1
#endif
in vec2 v_uv;
uniform sampler2D t_depth;
uniform sampler2D t_normal;
uniform sampler2D u_noise;      // 4x4: xy rotation, w jitter (bound by the pass)
uniform mat4 u_proj;
uniform mat4 u_inv_proj;
uniform mat4 u_view;
uniform float u_radius;
uniform float u_strength;
uniform vec2 u_size;            // this target's size in texels
#if METHOD == 0
uniform vec4 u_kernel[SSAO_MAX_SAMPLES];
uniform int u_samples;
uniform float u_falloff;
#else
uniform int u_directions;
uniform int u_steps;
#endif
out vec4 o_ao;

const float PI = 3.14159265;
const float HALF_PI = 1.5707963;

vec3 view_pos(vec2 uv, float d) {
    vec4 c = u_inv_proj * vec4(uv * 2.0 - 1.0, d * 2.0 - 1.0, 1.0);
    return c.xyz / c.w;
}

// The depth at uv interpolated between the four nearest texels (depth targets are
// sampled nearest: at grazing angles the half-texel error would exceed any bias and band
// open planes with false occlusion). 1 where any of them is sky.
float depth_at(vec2 uv) {
    ivec2 size = textureSize(t_depth, 0);
    vec2 f = uv * vec2(size) - 0.5;
    ivec2 i = ivec2(floor(f));
    vec2 t = f - vec2(i);
    ivec2 hi = size - 1;
    float a = texelFetch(t_depth, clamp(i, ivec2(0), hi), 0).r;
    float b = texelFetch(t_depth, clamp(i + ivec2(1, 0), ivec2(0), hi), 0).r;
    float c = texelFetch(t_depth, clamp(i + ivec2(0, 1), ivec2(0), hi), 0).r;
    float e = texelFetch(t_depth, clamp(i + ivec2(1, 1), ivec2(0), hi), 0).r;
    if (max(max(a, b), max(c, e)) >= 1.0)
        return 1.0;
    return mix(mix(a, b, t.x), mix(c, e, t.x), t.y);
}

void main() {
    // this pixel: the full-size texel under it, at that texel's own centre
    ivec2 full = textureSize(t_depth, 0);
    ivec2 texel = min(ivec2(v_uv * vec2(full)), full - 1);
    vec2 uv = (vec2(texel) + 0.5) / vec2(full);
    float d = texelFetch(t_depth, texel, 0).r;
    vec4 n4 = texelFetch(t_normal, texel, 0);
    if (d >= 1.0 || n4.w < 0.5) {
        o_ao = vec4(1.0);
        return;
    }
    vec3 P = view_pos(uv, d);
    vec3 N = normalize(mat3(u_view) * n4.xyz);
    vec4 rnd = texelFetch(u_noise, ivec2(gl_FragCoord.xy) & 3, 0);
#if METHOD == 0
    vec3 r = vec3(rnd.xy, 0.0);
    vec3 T = normalize(r - N * dot(r, N) + vec3(1e-4, 0.0, 0.0));
    mat3 tbn = mat3(T, cross(N, T), N);
    float occlusion = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        float scale = 0.1 + 0.9 * pow(float(i) / float(u_samples), 2.0);
        vec3 S = P + tbn * u_kernel[i].xyz * (scale * u_radius);
        vec4 o = u_proj * vec4(S, 1.0);
        vec2 suv = o.xy / o.w * 0.5 + 0.5;
        if (any(lessThan(suv, vec2(0.0))) || any(greaterThan(suv, vec2(1.0))))
            continue;
        float sd = depth_at(suv);
        if (sd >= 1.0)
            continue;  // the sky occludes nothing
        float scene_z = view_pos(suv, sd).z;
        if (scene_z < S.z + 0.02 * u_radius)
            continue;  // the scene is behind the sample: free
        float x = abs(P.z - scene_z);
        float range = smoothstep(0.0, 1.0, u_radius / max(x, 1e-4));
        float start = u_falloff * u_radius;
        float falloff = x < start ? 1.0 : (start * start) / (x * x);
        occlusion += range * falloff;
    }
    float visibility = 1.0 - occlusion / float(u_samples);
#else
    vec3 V = normalize(-P);
    // the radius in texels of this target at P's distance
    float radius_px = u_radius * u_proj[1][1] * 0.5 * u_size.y / max(-P.z, 1e-3);
    radius_px = min(radius_px, 0.25 * u_size.y);
    float visibility = 0.0;
    for (int s = 0; s < u_directions; ++s) {
        float phi = (float(s) + rnd.w) * PI / float(u_directions);
        vec2 omega = vec2(cos(phi), sin(phi));
        vec3 dir = vec3(omega, 0.0);
        vec3 ortho = dir - dot(dir, V) * V;
        vec3 axis = normalize(cross(dir, V));
        vec3 proj_n = N - axis * dot(N, axis);
        float proj_len = max(length(proj_n), 1e-4);
        float cos_n = clamp(dot(proj_n, V) / proj_len, 0.0, 1.0);
        float n = sign(dot(ortho, proj_n)) * acos(cos_n);
        float low0 = cos(n + HALF_PI), low1 = cos(n - HALF_PI);
        float hc0 = low0, hc1 = low1;
        for (int j = 0; j < u_steps; ++j) {
            float t = (float(j) + 0.5 + 0.5 * rnd.z) / float(u_steps);
            vec2 off = omega * max(t * radius_px, 1.0 + float(j)) / u_size;
            for (int side = 0; side < 2; ++side) {
                vec2 suv = side == 0 ? uv + off : uv - off;
                if (any(lessThan(suv, vec2(0.0))) || any(greaterThan(suv, vec2(1.0))))
                    continue;
                float sd = depth_at(suv);
                if (sd >= 1.0)
                    continue;
                vec3 delta = view_pos(suv, sd) - P;
                float len = length(delta);
                float weight = clamp(2.0 - 2.0 * len / u_radius, 0.0, 1.0);  // fades out at r
                float c = dot(delta / max(len, 1e-4), V);
                if (side == 0)
                    hc0 = max(hc0, mix(low0, c, weight));
                else
                    hc1 = max(hc1, mix(low1, c, weight));
            }
        }
        float h0 = -acos(clamp(hc1, -1.0, 1.0));
        float h1 = acos(clamp(hc0, -1.0, 1.0));
        h0 = n + max(h0 - n, -HALF_PI);
        h1 = n + min(h1 - n, HALF_PI);
        float arc0 = (cos_n + 2.0 * h0 * sin(n) - cos(2.0 * h0 - n)) * 0.25;
        float arc1 = (cos_n + 2.0 * h1 * sin(n) - cos(2.0 * h1 - n)) * 0.25;
        visibility += proj_len * (arc0 + arc1);
    }
    visibility /= float(u_directions);
#endif
    o_ao = vec4(clamp(mix(1.0, visibility, u_strength), 0.0, 1.0), 0.0, 0.0, 1.0);
}
