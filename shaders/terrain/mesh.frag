#include "common/gbuffer.glsl"

in vec3 v_normal;
in vec3 v_albedo;
in float v_material;

layout(location = 0) out vec4 o_albedo;
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_material;

void main() {
    o_albedo = vec4(v_albedo, 1.0);
    o_normal = vec4(normalize(v_normal), 1.0);
    float rock = step(3.5, v_material) * step(v_material, 5.5);
    o_material = vec4(mix(0.08, 0.25, rock), 24.0 / 256.0, v_material / 255.0, 1.0);
}
