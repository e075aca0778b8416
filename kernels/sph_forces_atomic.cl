// Density, pressure and accelerations after Müller, Charypar & Gross (2003), atomic grid:
// one work-item per particle id, scalar loop over the 3x3x3 cells (the report's layout).

#define SKIP(i, p) (!is_active(p))

// rho_p[i] = (density [kg/m^3], pressure [Pa]); poly6 kernel, self included.
kernel void density(global const float4* pos, GRID_ARGS, global const float* hf,
                      global float2* rho_p) {
    int i = get_global_id(0);
    if (i >= N) return;
    float4 pi = pos[i];
    if (SKIP(i, pi)) {
        rho_p[i] = (float2)(RHO0, 0.0f);
        return;
    }
    int3 c = cell_coord(pi.xyz);
    float sum = 0.0f;
    FOR_NEIGHBOURS(pi.xyz, c, j) {
        float3 d = pi.xyz - pos[j].xyz;
        float q = H2 - DOT3(d, d);
        if (q > 0.0f) sum += q * q * q;
    }
    float rho = MASS * POLY6_C * sum;
#define ADD_WALL_RHO(NRM, DIST) rho += wall_density(DIST)
    FOR_WALLS(pi.xyz, ADD_WALL_RHO)
    // Tension is scaled by NEG_P: at a free surface the kernel's missing neighbours read as
    // a low density, and with a stiff k the full negative pressure would dwarf gravity.
    float pr = K_STIFF * (rho - RHO0);
    rho_p[i] = (float2)(rho, pr < 0.0f ? NEG_P * pr : pr);
}

// acc[i] = (pressure + viscosity + surface tension) / rho_i + gravity  [m/s^2]; w = |colour grad|.
kernel void forces(global const float4* pos, global const float4* vel,
                   global const float2* rho_p, GRID_ARGS, global const float* hf,
                   global float4* acc) {
    int i = get_global_id(0);
    if (i >= N) return;
    float4 pi = pos[i];
    if (SKIP(i, pi)) {
        acc[i] = (float4)(0.0f);
        return;
    }
    float3 vi = vel[i].xyz;
    float2 rpi = rho_p[i];
    int3 c = cell_coord(pi.xyz);
    float3 f_press = (float3)(0.0f), f_visc = (float3)(0.0f), grad_c = (float3)(0.0f);
    float lap_c = 0.0f;
    FOR_NEIGHBOURS(pi.xyz, c, j) {
        float3 d = pi.xyz - pos[j].xyz;
        float r2 = DOT3(d, d);
        if (r2 >= H2) continue;
        float2 rpj = rho_p[j];
        float inv_rho_j = 1.0f / rpj.x;
        float q = H2 - r2;
        lap_c += inv_rho_j * q * (3.0f * H2 - 7.0f * r2);
        if (j == i) continue;
        float r = __builtin_sqrtf(r2);
        float3 dir = r > TIE_EPS ? d / r : tie_direction(i, j);
        float hr = H - r;
        // -grad W_spiky(d) = SPIKY_C (h - r)^2 d/r, so the symmetric pressure force pushes apart.
        f_press += (0.5f * (rpi.y + rpj.y) * inv_rho_j * hr * hr) * dir;
        f_visc += (inv_rho_j * hr) * (vel[j].xyz - vi);
        grad_c += (inv_rho_j * q * q) * d;
    }
    f_press *= MASS * SPIKY_C;
    f_visc *= MU * MASS * VISC_C;
    grad_c *= -MASS * POLY6_GRAD_C;
    lap_c *= -MASS * POLY6_GRAD_C;
    // Mirror continuum beyond each wall: pushes with the particle's own pressure and fills
    // the colour field, so walls are neither sticky nor read as a free surface.
#define ADD_WALL_FORCE(NRM, DIST)                   \
    {                                               \
        f_press += (rpi.y * wall_spiky(DIST)) * (NRM); \
        grad_c -= wall_poly6(DIST) * (NRM);           \
        lap_c -= wall_poly6_dy(DIST);                 \
    }
    FOR_WALLS(pi.xyz, ADD_WALL_FORCE)
    float n = __builtin_sqrtf(DOT3(grad_c, grad_c));
    float3 f_surf = n > SURF_THRESH ? (-SIGMA * lap_c / n) * grad_c : (float3)(0.0f);
    float3 a = (f_press + f_visc + f_surf) / rpi.x + (float3)(GRAV_X, GRAV_Y, GRAV_Z);
    acc[i] = (float4)(a, n);
}
