// Real spherical harmonics up to l = 2 and the irradiance they encode (Ramamoorthi and
// Hanrahan 2001); the octahedral map of that irradiance (sky/irradiance_map.frag).
float sh_basis(vec3 d, int k) {
    if (k == 0) return 0.282095;
    if (k == 1) return 0.488603 * d.y;
    if (k == 2) return 0.488603 * d.z;
    if (k == 3) return 0.488603 * d.x;
    if (k == 4) return 1.092548 * d.x * d.y;
    if (k == 5) return 1.092548 * d.y * d.z;
    if (k == 6) return 0.315392 * (3.0 * d.z * d.z - 1.0);
    if (k == 7) return 1.092548 * d.x * d.z;
    return 0.546274 * (d.x * d.x - d.y * d.y);
}
#ifdef SAMPLES_IRRADIANCE
uniform sampler2D t_sky_irradiance;
// irradiance arriving at a surface with normal n (the cosine-weighted sky)
vec3 sh_irradiance(vec3 n) {
    const float A[9] = float[9](3.141593, 2.094395, 2.094395, 2.094395, 0.785398, 0.785398,
                                0.785398, 0.785398, 0.785398);
    vec3 e = vec3(0.0);
    for (int k = 0; k < 9; ++k)
        e += A[k] * texelFetch(t_sky_irradiance, ivec2(k, 0), 0).rgb * sh_basis(n, k);
    return max(e, vec3(0.0));
}
#endif

// octahedral map (Engelhardt and Dachsbacher 2008) about +y: the upper hemisphere is the
// inner diamond, where terrain normals interpolate without a fold
vec2 octahedral_uv(vec3 n) {
    vec3 a = abs(n);
    vec2 p = n.xz / (a.x + a.y + a.z);
    if (n.y < 0.0)
        p = (1.0 - abs(p.yx)) * vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);
    return p * 0.5 + 0.5;
}
vec3 octahedral_normal(vec2 uv) {
    vec2 p = uv * 2.0 - 1.0;
    float y = 1.0 - abs(p.x) - abs(p.y);
    if (y < 0.0)
        p = (1.0 - abs(p.yx)) * vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);
    return normalize(vec3(p.x, y, p.y));
}
#ifdef SAMPLES_IRRADIANCE_MAP
uniform sampler2D t_sky_irradiance_map;
// irradiance at a surface with normal n, from the octahedral map
vec3 sky_irradiance(vec3 n) {
    return texture(t_sky_irradiance_map, octahedral_uv(n)).rgb;
}
#endif
