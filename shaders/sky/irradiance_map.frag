// The sky's diffuse light (the 9 SH coefficients of sky.irradiance, evaluated) for the
// normals of an octahedral map (octahedral_normal in sky/sh.glsl), so that the lighting pass
// reads one filtered texel per pixel instead of nine coefficients.
#define SAMPLES_IRRADIANCE
#include "sky/sh.glsl"
out vec4 o_colour;
void main() {
    vec2 uv = gl_FragCoord.xy / float(IRRADIANCE_MAP_SIZE);
    o_colour = vec4(sh_irradiance(octahedral_normal(uv)), 1.0);
}
