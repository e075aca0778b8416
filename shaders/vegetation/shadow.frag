#include "vegetation/alpha.glsl"

in vec2 v_uv;

void main() {
    if (dissolved(material_texel(v_uv).a)) {
        discard;
    }
}
