// Shadow-cascade depth of an impostor card: only its alpha test.
uniform sampler2DArray t_vegetation_impostor_albedo;

in vec3 v_uvl;

// coverage of the card at this pixel: averaged mip levels thin a silhouette out, so alpha
// is sharpened with the level (as vegetation/alpha.glsl does for the meshes' leaves)
float coverage(vec4 texel) {
    vec2 texels = v_uvl.xy * vec2(textureSize(t_vegetation_impostor_albedo, 0).xy);
    float lod = 0.5 * log2(max(dot(dFdx(texels), dFdx(texels)), dot(dFdy(texels), dFdy(texels))));
    return texel.a * (1.0 + max(lod, 0.0) * 0.25);
}

void main() {
    if (coverage(texture(t_vegetation_impostor_albedo, v_uvl)) < 0.5)
        discard;
}
