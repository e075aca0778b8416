// Normals from the smoothed fluid depth: view-space positions of the texel and its
// neighbours, the smaller one-sided difference on each axis (no creases across edges).
// Output: world-space normal in xyz, eye depth in w (0: no fluid).
uniform sampler2D t_fluid_smooth;
uniform sampler2D t_fluid_low;
uniform mat4 u_proj;
uniform mat4 u_view;
uniform int u_interpolate;  // 1: blend the low-resolution depth in near the camera
uniform vec2 u_blend;       // eye depths: all low-resolution below x, all full above y
out vec4 o_normal;

// Bilinear over the low-resolution texels that hold fluid (empty ones do not pull it in).
float low_depth(ivec2 p, ivec2 size) {
    ivec2 lsize = textureSize(t_fluid_low, 0);
    vec2 f = (vec2(p) + 0.5) / vec2(size) * vec2(lsize) - 0.5;
    ivec2 b = ivec2(floor(f));
    vec2 t = f - vec2(b);
    float sum = 0.0;
    float wsum = 0.0;
    for (int j = 0; j <= 1; ++j)
        for (int i = 0; i <= 1; ++i) {
            float z = texelFetch(t_fluid_low, clamp(b + ivec2(i, j), ivec2(0), lsize - 1), 0).r;
            float w = (i == 1 ? t.x : 1.0 - t.x) * (j == 1 ? t.y : 1.0 - t.y);
            if (z > 0.0) {
                sum += w * z;
                wsum += w;
            }
        }
    return wsum > 1e-4 ? sum / wsum : 0.0;
}

float depth_at(ivec2 p, ivec2 size) {
    p = clamp(p, ivec2(0), size - 1);
    float z = texelFetch(t_fluid_smooth, p, 0).r;
    if (u_interpolate == 1 && z > 0.0) {
        float low = low_depth(p, size);
        if (low > 0.0)
            z = mix(low, z, smoothstep(u_blend.x, u_blend.y, z));
    }
    return z;
}

vec3 view_pos(ivec2 p, float z, ivec2 size) {
    vec2 ndc = (vec2(p) + 0.5) / vec2(size) * 2.0 - 1.0;
    return vec3(ndc.x * z / u_proj[0][0], ndc.y * z / u_proj[1][1], -z);
}

vec3 side(ivec2 p, ivec2 step, float z, vec3 c, ivec2 size) {
    float zf = depth_at(p + step, size);
    float zb = depth_at(p - step, size);
    vec3 f = zf > 0.0 ? view_pos(p + step, zf, size) - c : vec3(0.0);
    vec3 b = zb > 0.0 ? c - view_pos(p - step, zb, size) : vec3(0.0);
    if (zf <= 0.0 && zb <= 0.0) {
        vec3 q = view_pos(p + step, z, size);
        return q - c;  // an isolated texel: facing the camera
    }
    if (zf <= 0.0)
        return b;
    if (zb <= 0.0)
        return f;
    return abs(f.z) < abs(b.z) ? f : b;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(t_fluid_smooth, 0);
    float z = depth_at(p, size);
    if (z <= 0.0) {
        o_normal = vec4(0.0);
        return;
    }
    vec3 c = view_pos(p, z, size);
    vec3 dx = side(p, ivec2(1, 0), z, c, size);
    vec3 dy = side(p, ivec2(0, 1), z, c, size);
    vec3 n = normalize(cross(dx, dy));
    if (n.z < 0.0)
        n = -n;
    o_normal = vec4(normalize(transpose(mat3(u_view)) * n), z);
}
