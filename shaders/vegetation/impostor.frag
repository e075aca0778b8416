// G-buffer of an impostor card: the captured albedo and model-space normal, alpha-tested.
#include "common/gbuffer.glsl"

uniform sampler2DArray t_vegetation_impostor_albedo;
uniform sampler2DArray t_vegetation_impostor_normal;
uniform vec2 u_material;  // the model's material texel as captured: specular, packed shininess

in vec3 v_uvl;

// coverage of the card at this pixel: averaged mip levels thin a silhouette out, so alpha
// is sharpened with the level (as vegetation/alpha.glsl does for the meshes' leaves)
float coverage(vec4 texel) {
    vec2 texels = v_uvl.xy * vec2(textureSize(t_vegetation_impostor_albedo, 0).xy);
    float lod = 0.5 * log2(max(dot(dFdx(texels), dFdx(texels)), dot(dFdy(texels), dFdy(texels))));
    return texel.a * (1.0 + max(lod, 0.0) * 0.25);
}
flat in mat3 v_rotation;

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

void main() {
    vec4 albedo = texture(t_vegetation_impostor_albedo, v_uvl);
    if (coverage(albedo) < 0.5)
        discard;
    vec3 n = texture(t_vegetation_impostor_normal, v_uvl).xyz * 2.0 - 1.0;
    o_albedo = vec4(albedo.rgb, 1.0);
    // a card's leaves face its capture camera; the crown's leaves face up and out on
    // average, so the normal leans up as a whole plant's light does
    o_normal = vec4(normalize(v_rotation * n + vec3(0.0, 0.7, 0.0)), 1.0);
    o_material = pack_material(u_material.x, u_material.y * GBUFFER_SHININESS_SCALE,
                               VEGETATION_MATERIAL_ID);
}
