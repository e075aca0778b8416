// Volumetric light scattering as a post effect (Mitchell, GPU Gems 3 ch. 13): march from
// the pixel towards the sun on screen, sum the occlusion mask with weight * decay^i.
in vec2 v_uv;
uniform sampler2D t_source;
uniform sampler2D t_rays_mask;
uniform vec2 u_sun_uv;
uniform float u_fade;
uniform int u_samples;
uniform float u_density;
uniform float u_weight;
uniform float u_decay;
uniform float u_exposure;
uniform vec3 u_sun_color;
out vec4 o_colour;

void main() {
    vec4 base = texelFetch(t_source, ivec2(gl_FragCoord.xy), 0);  // same size: exact copy
    if (u_fade <= 0.0) {
        o_colour = base;
        return;
    }
    vec2 delta = (v_uv - u_sun_uv) * (u_density / float(u_samples));
    vec2 uv = v_uv;
    float decay = 1.0, sum = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        uv -= delta;
        sum += texture(t_rays_mask, uv).r * decay * u_weight;
        decay *= u_decay;
    }
    vec3 rays = sum / float(u_samples) * u_exposure * u_fade * u_sun_color;
    o_colour = vec4(base.rgb + rays, base.a);
}
