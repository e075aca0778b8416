#include "common/gbuffer.glsl"
#include "vegetation/alpha.glsl"

uniform vec3 u_kd;
uniform float u_specular;
uniform float u_shininess;
// the material channel holds VEGETATION_MATERIAL_ID (a shared define)

in vec2 v_uv;
in vec3 v_normal;

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

void main() {
    vec4 texel = material_texel(v_uv);
    if (dissolved(texel.a)) {
        discard;
    }
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) {
        n = -n;  // cards are two-sided
    }
    o_albedo = vec4(texel.rgb * u_kd, 1.0);
    o_normal = vec4(n, 1.0);
    o_material = pack_material(u_specular, u_shininess, VEGETATION_MATERIAL_ID);
}
