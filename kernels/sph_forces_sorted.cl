// Density, pressure and accelerations after Müller, Charypar & Gross (2003), sorted grid.
// Work-item = slot of the cell-sorted copy, stored as structure of arrays so that each
// contiguous candidate range is read VW particles at a time (one SIMD register on a CPU).
// Lanes past the end of a range are masked; the arrays are padded by VW elements.

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define floatV CAT(float, VW)
#define intV CAT(int, VW)
#define asintV CAT(as_int, VW)
#define asfloatV CAT(as_float, VW)
// No builtins in the candidate loops (see sph_common.cl: PoCL calls them, and each call
// spills every live vector register): an unaligned vector type for the loads, bit masks for
// the selects.
typedef float floatVu __attribute__((ext_vector_type(VW), aligned(4)));
#define VLOAD(off, p) (*(global const floatVu*)(p))
#define MASKF(m, v) asfloatV(asintV(v) & (m))  // v where the lane mask m is set, else 0
#define RSQRTV(x, y) rsqrt(x)
#if VW == 4
#define LANES ((float4)(0, 1, 2, 3))
#elif VW == 8
#define LANES ((float8)(0, 1, 2, 3, 4, 5, 6, 7))
#else
#define LANES ((float16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#endif

INLINE int hsum_int(intV v) {
#if VW == 4
    return (v.s0 + v.s1) + (v.s2 + v.s3);
#elif VW == 8
    int4 a = v.lo + v.hi;
    return (a.s0 + a.s1) + (a.s2 + a.s3);
#else
    int8 b = v.lo + v.hi;
    int4 a = b.lo + b.hi;
    return (a.s0 + a.s1) + (a.s2 + a.s3);
#endif
}

INLINE float hsum(floatV v) {
#if VW == 4
    return (v.s0 + v.s1) + (v.s2 + v.s3);
#elif VW == 8
    float4 a = v.lo + v.hi;
    return (a.s0 + a.s1) + (a.s2 + a.s3);
#else
    float8 b = v.lo + v.hi;
    float4 a = b.lo + b.hi;
    return (a.s0 + a.s1) + (a.s2 + a.s3);
#endif
}

// Chord counts of a row sorted by x: per lane, slots left of the chord [xl, xh] (low 16
// bits) and left of its end (high 16 bits); `chord_range` turns their sum into the row's
// sub-range inside the chord (the whole row r when it holds 0x8000 slots or more).
#define CHORD_COUNT(cnt, px, xl, xh, valid) \
    cnt += ((((px) < (xl)) & (valid)) & 1) + ((((px) < (xh)) & (valid)) & 0x10000)

INLINE int2 chord_range(intV cnt, int2 r) {
    int s = hsum_int(cnt);
    return r.y - r.x < 0x8000 ? (int2)(r.x + (s & 0xffff), r.x + (s >> 16)) : r;
}

// The density pass reads the 9 full rows of candidates and, as it goes, counts for each row
// the slots left of and inside the smoothing sphere's chord: rows are sorted by x, so the
// chord is one sub-range, which it stores in `ranges` (9 per particle) for the force pass.
kernel void density(global const float* sx, global const float* sy, global const float* sz,
                    GRID_ARGS, global const float* hf, global float* srho, global float* sp,
                    global float* sinv, global float* spr, global int2* ranges) {
    int i = get_global_id(0);
    if (i >= N) return;
    if (i >= cell_start[NCELLS]) {
        srho[i] = RHO0;
        sp[i] = 0.0f;
        sinv[i] = 1.0f / RHO0;
        spr[i] = 0.0f;
        return;
    }
    float3 xi = (float3)(sx[i], sy[i], sz[i]);
    int3 c = cell_coord(xi);
    floatV acc = (floatV)(0.0f);
    global int2* out = ranges + 9 * (size_t)i;
    FOR_ROW_SLOTS(c, y, z, k) {
        int2 r = row_range(cell_start, c, y, z);
        int lo = r.x, hi = r.y;
        float w = row_chord(xi, y, z);
        if (w < 0.0f) {  // the sphere misses the row's slab: no neighbour, no density there
            out[k] = (int2)(0, 0);
            continue;
        }
        float xl = xi.x - w, xh = xi.x + w;
        intV cnt = (intV)(0);  // low 16 bits: slots left of the chord; high: left of its end
        for (int j = lo; j < hi; j += VW) {
            floatV px = VLOAD(0, sx + j);
            floatV dx = xi.x - px, dy = xi.y - VLOAD(0, sy + j), dz = xi.z - VLOAD(0, sz + j);
            floatV q = H2 - (dx * dx + dy * dy + dz * dz);
            intV valid = LANES < (float)(hi - j);
            q = MASKF((q > 0.0f) & valid, q);
            acc += q * q * q;
            CHORD_COUNT(cnt, px, xl, xh, valid);
        }
        out[k] = chord_range(cnt, r);
    } else {
        out[k] = (int2)(0, 0);  // a row off the grid
    }
    float rho = MASS * POLY6_C * hsum(acc);
#define ADD_WALL_RHO(NRM, DIST) rho += wall_density(DIST)
    FOR_WALLS(xi, ADD_WALL_RHO)
    // Tension is scaled by NEG_P: at a free surface the kernel's missing neighbours read as
    // a low density, and with a stiff k the full negative pressure would dwarf gravity.
    float pr = K_STIFF * (rho - RHO0);
    pr = pr < 0.0f ? NEG_P * pr : pr;
    srho[i] = rho;
    sp[i] = pr;
    sinv[i] = 1.0f / rho;  // the force pass reads 1/rho and p/rho: no divisions per pair
    spr[i] = pr / rho;
}

kernel void forces(global const float* sx, global const float* sy, global const float* sz,
                   global const float* svx, global const float* svy, global const float* svz,
                   global const float* srho, global const float* sp,
                   global const float* sinv, global const float* spr, GRID_ARGS,
                   global const float* hf, global const int2* ranges, global float4* acc) {
    int i = get_global_id(0);
    if (i >= N || i >= cell_start[NCELLS]) return;
    float3 xi = (float3)(sx[i], sy[i], sz[i]);
    float3 vi = (float3)(svx[i], svy[i], svz[i]);
    float rho_i = srho[i], p_i = sp[i];
    int3 c = cell_coord(xi);
    floatV fpx = 0.0f, fpy = 0.0f, fpz = 0.0f, fvx = 0.0f, fvy = 0.0f, fvz = 0.0f;
    floatV gx = 0.0f, gy = 0.0f, gz = 0.0f, lap = 0.0f;
    intV ties = (intV)(0);
    global const int2* rows = ranges + 9 * (size_t)i;
    for (int k = 0; k < 9; ++k) {
        int lo = rows[k].x, hi = rows[k].y;
        for (int j = lo; j < hi; j += VW) {
            floatV dx = xi.x - VLOAD(0, sx + j), dy = xi.y - VLOAD(0, sy + j),
                   dz = xi.z - VLOAD(0, sz + j);
            floatV r2 = dx * dx + dy * dy + dz * dz;
            floatV jl = (float)j + LANES;
            intV inr = (r2 < H2) & (LANES < (float)(hi - j));
            intV other = inr & (jl != (float)i);
            floatV inv_rho = MASKF(inr, VLOAD(0, sinv + j));
            floatV q = H2 - r2;
            lap += inv_rho * q * (3.0f * H2 - 7.0f * r2);
            intV tie = other & (r2 <= TIE_EPS * TIE_EPS);
            floatV y0;
            floatV inv_r = MASKF(other & ~tie, RSQRTV(r2, y0));
            floatV r = r2 * inv_r;
            ties |= tie;
            // Lanes that are not neighbours have hr = 0 or inv_rho = 0, which zeroes every
            // term below (the values they read are finite: other particles or padding).
            floatV hr = MASKF(other, H - r);
            floatV wp = 0.5f * (p_i * inv_rho + VLOAD(0, spr + j)) * hr * hr * inv_r;
            fpx += wp * dx;
            fpy += wp * dy;
            fpz += wp * dz;
            floatV wv = inv_rho * hr;
            fvx += wv * (VLOAD(0, svx + j) - vi.x);
            fvy += wv * (VLOAD(0, svy + j) - vi.y);
            fvz += wv * (VLOAD(0, svz + j) - vi.z);
            floatV wg = inv_rho * q * q;  // the particle itself has d = 0
            gx += wg * dx;
            gy += wg * dy;
            gz += wg * dz;
        }
    }
    float3 f_press = (float3)(hsum(fpx), hsum(fpy), hsum(fpz));
    if (any(ties)) {
        // Coincident particles (spawned on one spot): push apart along an antisymmetric,
        // index-chosen axis. Rare, so handled outside the SIMD loop.
        for (int k = 0; k < 9; ++k) {
            for (int j = rows[k].x; j < rows[k].y; ++j) {
                float3 d = xi - (float3)(sx[j], sy[j], sz[j]);
                if (j == i || dot(d, d) > TIE_EPS * TIE_EPS) continue;
                float wp = 0.5f * (p_i * sinv[j] + spr[j]) * H * H;
                f_press += wp * tie_direction(i, j);
            }
        }
    }
    f_press *= MASS * SPIKY_C;
    float3 f_visc = (float3)(hsum(fvx), hsum(fvy), hsum(fvz)) * (MU * MASS * VISC_C);
    float3 grad_c = (float3)(hsum(gx), hsum(gy), hsum(gz)) * (-MASS * POLY6_GRAD_C);
    float lap_c = hsum(lap) * (-MASS * POLY6_GRAD_C);
    // Mirror continuum beyond each wall: pushes with the particle's own pressure and fills
    // the colour field, so walls are neither sticky nor read as a free surface.
#define ADD_WALL_FORCE(NRM, DIST)                       \
    {                                                   \
        f_press += (p_i * wall_spiky(DIST)) * (NRM);    \
        grad_c -= wall_poly6(DIST) * (NRM);             \
        lap_c -= wall_poly6_dy(DIST);                   \
    }
    FOR_WALLS(xi, ADD_WALL_FORCE)
    float n = __builtin_sqrtf(DOT3(grad_c, grad_c));
    float3 f_surf = n > SURF_THRESH ? (-SIGMA * lap_c / n) * grad_c : (float3)(0.0f);
    float3 a = (f_press + f_visc + f_surf) / rho_i + (float3)(GRAV_X, GRAV_Y, GRAV_Z);
    acc[i] = (float4)(a, n);
}
