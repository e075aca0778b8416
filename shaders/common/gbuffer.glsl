// G-buffer layout shared by every geometry pass and by the lighting pass.
//   albedo   rgba8   : rgb base colour
//   normal   rgba16f : xyz world-space unit normal, w = 1 where geometry was drawn
//   material rgba8   : r specular strength, g shininess / 256, b material id / 255
//   depth    depth24 : window-space depth
struct GBufferOut {
    vec3 albedo;
    vec3 normal;
    float specular;
    float shininess;
    float material_id;
};
