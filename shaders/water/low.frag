// The low-resolution fluid depth of the report's two-resolution interpolation: the mean
// of the fluid texels under each low texel, then the normals pass blends it in near the
// camera, where single spheres would show.
uniform sampler2D t_fluid_smooth;
uniform int u_factor;
out vec4 o_depth;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    ivec2 size = textureSize(t_fluid_smooth, 0);
    float sum = 0.0;
    float n = 0.0;
    for (int j = -1; j <= u_factor; ++j)
        for (int i = -1; i <= u_factor; ++i) {
            float z = texelFetch(t_fluid_smooth, clamp(base + ivec2(i, j), ivec2(0), size - 1), 0).r;
            if (z > 0.0) {
                sum += z;
                n += 1.0;
            }
        }
    o_depth = vec4(n > 0.0 ? sum / n : 0.0, 0.0, 0.0, 1.0);
}
