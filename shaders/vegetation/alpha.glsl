// Material texture lookup and the report's alpha test: when the dissolve factor d
// is not 1 and the texel's alpha is at most d, the fragment is not drawn.
uniform sampler2DArray t_vegetation_textures;
uniform int u_layer;      // -1: no texture
uniform float u_dissolve; // MTL `d`

vec4 material_texel(vec2 uv) {
    if (u_layer < 0) {
        return vec4(1.0);
    }
    vec4 texel = texture(t_vegetation_textures, vec3(uv, float(u_layer)));
    // Averaged mip levels thin sparse leaves out until the test removes them all;
    // sharpen alpha with the mip level so foliage keeps its coverage at a distance.
    vec2 texels = uv * vec2(textureSize(t_vegetation_textures, 0).xy);
    float lod = 0.5 * log2(max(dot(dFdx(texels), dFdx(texels)), dot(dFdy(texels), dFdy(texels))));
    texel.a *= 1.0 + max(lod, 0.0) * 0.35;
    return texel;
}

bool dissolved(float alpha) {
    return u_dissolve != 1.0 && alpha <= u_dissolve;
}
