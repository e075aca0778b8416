// G-buffer layout shared by every geometry pass and by the lighting pass.
//   albedo   rgba8   : rgb base colour
//   normal   rgba16f : xyz world-space unit normal, w = 1 where geometry was drawn
//   material rgba8   : r specular strength, g shininess / GBUFFER_SHININESS_SCALE,
//                      b material id / GBUFFER_MATERIAL_ID_SCALE (engine/layouts.py)
//   depth    depth24 : window-space depth
struct GBufferOut {
    vec3 albedo;
    vec3 normal;
    float specular;
    float shininess;
    float material_id;
};

// the material target's texel for a specular strength, shininess exponent and material id
vec4 pack_material(float specular, float shininess, float material_id) {
    return vec4(specular, shininess / GBUFFER_SHININESS_SCALE,
                material_id / GBUFFER_MATERIAL_ID_SCALE, 1.0);
}
