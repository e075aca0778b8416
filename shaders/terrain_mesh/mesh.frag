#include "common/gbuffer.glsl"

in vec3 v_normal;
in vec3 v_albedo;
in float v_material;

layout(location = GBUFFER_ALBEDO) out vec4 o_albedo;
layout(location = GBUFFER_NORMAL) out vec4 o_normal;
layout(location = GBUFFER_MATERIAL) out vec4 o_material;

void main() {
    o_albedo = vec4(v_albedo, 1.0);
    o_normal = vec4(normalize(v_normal), 1.0);
    float rock = step(3.5, v_material) * step(v_material, 5.5);
    o_material = pack_material(mix(0.08, 0.25, rock), 24.0, v_material);
}
