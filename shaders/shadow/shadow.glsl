// Cascaded shadows from one depth atlas: cascade i is tile i of SHADOW_CASCADES_MAX side by
// side; each pixel picks its cascade once, filters inside the tile (the report's 5x5 texels,
// or 2x2 bilinear compares), and blends into the next cascade only across a split's band.
// The atlas is sampled through a comparing sampler (systems/lighting.py): nearest for the
// report's filter, so each tap is one texel's test, linear for the bilinear one.
uniform sampler2DShadow t_shadow_map;
uniform int u_shadows;                       // 0: no shadows this frame
uniform int u_shadow_filter;                 // 0: the report's 5x5 taps, 1: 2x2 bilinear compares
uniform int u_cascade_count;
uniform mat4 u_cascade_matrix[SHADOW_CASCADES_MAX];
uniform float u_cascade_far[SHADOW_CASCADES_MAX];   // view distance where cascade i ends
uniform float u_cascade_texel[SHADOW_CASCADES_MAX]; // metres per texel
uniform float u_cascade_depth[SHADOW_CASCADES_MAX]; // metres of light depth over 0..1
uniform float u_shadow_bias;                 // normal offset, in texels

float cascade_lit(int i, vec3 p, vec3 n, vec3 l) {
    float ndl = max(dot(n, l), 0.05);
    float slope = 1.0 - ndl;
    float texel_m = u_cascade_texel[i];
    vec3 offset = n * texel_m * u_shadow_bias * (0.5 + 1.5 * slope);
    vec4 s = u_cascade_matrix[i] * vec4(p + offset, 1.0);
    vec3 c = s.xyz / s.w * 0.5 + 0.5;
    // slope-scaled depth bias: the filter reaches 2 texels, over which a tilted receiver's
    // depth changes by 2 texels times tan(angle to the light)
    float tan_l = min(sqrt(1.0 - ndl * ndl) / ndl, 8.0);
    float bias = texel_m * (0.5 + 2.5 * tan_l) / u_cascade_depth[i];
    if (c.z > 1.0)
        return 1.0;
    float tiles = float(u_cascade_count);
    float texel = 1.0 / float(textureSize(t_shadow_map, 0).y);
    vec2 lo = vec2(2.5 * texel), hi = vec2(1.0 - 2.5 * texel);
    vec2 uv = clamp(c.xy, lo, hi);
    float z = c.z - bias;
    float lit = 0.0;
    if (u_shadow_filter == 1) {
        // four bilinear compares a texel either side: a tent over 4x4 texels (the 5x5 box's
        // reach of 2 texels, which the depth bias above allows for)
        for (int a = -1; a <= 1; a += 2)
            for (int b = -1; b <= 1; b += 2) {
                vec2 q = uv + vec2(a, b) * texel;
                lit += texture(t_shadow_map, vec3((q.x + float(i)) / tiles, q.y, z));
            }
        return lit * 0.25;
    }
    for (int a = -2; a <= 2; ++a)
        for (int b = -2; b <= 2; ++b) {
            vec2 q = uv + vec2(a, b) * texel;
            lit += texture(t_shadow_map, vec3((q.x + float(i)) / tiles, q.y, z));
        }
    return lit / 25.0;
}

// fraction of the light reaching p (normal n, light direction l) at view distance `dist`
float sunlight(vec3 p, vec3 n, vec3 l, float dist) {
    if (u_shadows == 0 || l.y <= 0.0)
        return 1.0;
    // the cascade first, then one filter (two across a band). llvmpipe runs both sides of a
    // branch for a group of pixels, so the filter is one body in a loop whose test comes at
    // its end: a group runs it a second time only if one of its pixels is in a band
    int i = 0;
    while (i < u_cascade_count && dist > u_cascade_far[i])
        ++i;
    if (i >= u_cascade_count)
        return 1.0;
    float far = u_cascade_far[i];
    float near = i == 0 ? 0.0 : u_cascade_far[i - 1];
    float band = 0.12 * (far - near);
    float t = i + 1 < u_cascade_count ? clamp((dist - (far - band)) / band, 0.0, 1.0) : 0.0;
    int last = t > 0.0 ? i + 1 : i;
    float lit = 0.0;
    for (int j = i; ; ++j) {
        lit += (j == i ? 1.0 - t : t) * cascade_lit(j, p, n, l);
        if (j >= last)
            break;
    }
    return lit;
}
