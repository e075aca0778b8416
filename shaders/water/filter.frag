// One separable pass of the fluid depth filter along u_dir (texels), eye depth in r
// (0: no fluid; such texels are never mixed in, so the background does not bleed in).
//   mode 0  Gaussian (the report's blur)
//   mode 1  narrow-range filter (Truong & Yuksel 2018): samples more than u_range behind
//           the centre are skipped, samples more than u_range in front are clamped to it
//   mode 2  bilateral: Gaussian in space times Gaussian in depth difference (sigma: half
//           of u_range)
uniform sampler2D t_source;
uniform ivec2 u_dir;
uniform int u_mode;
uniform float u_world_radius;  // filter radius in metres at the fluid
uniform float u_focal;         // texels per metre at unit eye depth
uniform float u_max_px;
uniform float u_range;         // depth range in metres
out vec4 o_depth;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(t_source, 0);
    float zc = texelFetch(t_source, p, 0).r;
    if (zc <= 0.0 || u_world_radius <= 0.0) {
        o_depth = vec4(max(zc, 0.0), 0.0, 0.0, 1.0);  // no fluid, or no smoothing
        return;
    }
    float radius = clamp(u_world_radius * u_focal / zc, 1.0, u_max_px);
    float sigma = max(radius / 2.0, 0.5);
    int taps = int(ceil(radius));
    float sum = 0.0;
    float wsum = 0.0;
    for (int i = -taps; i <= taps; ++i) {
        ivec2 q = clamp(p + u_dir * i, ivec2(0), size - 1);
        float z = texelFetch(t_source, q, 0).r;
        if (z <= 0.0)
            continue;
        float w = exp(-float(i * i) / (2.0 * sigma * sigma));
        if (u_mode == 1) {
            if (z > zc + u_range)
                continue;
            z = max(z, zc - u_range);
        } else if (u_mode == 2) {
            float dz = (z - zc) / (0.5 * u_range);  // sigma: half the range
            w *= exp(-0.5 * dz * dz);
        }
        sum += w * z;
        wsum += w;
    }
    o_depth = vec4(sum / wsum, 0.0, 0.0, 1.0);
}
