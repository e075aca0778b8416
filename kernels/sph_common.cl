// SPH shared definitions. Every constant arrives as a -D define from engine/sph/solver.py,
// among them the slots of the int32 counter buffer `stats` (STAT_NONFINITE, STAT_FIRST_BAD,
// STAT_KILLED, STAT_OVERFLOW, STAT_ACLAMP, STAT_VCLAMP, STAT_FIRST_FORCE: engine.sph.solver.Stat).
// Particle state: pos.xyz [m], pos.w = age [s] (< 0: waiting to spawn / inactive),
//                 vel.xyz [m/s], vel.w = emitter index (-1: none).

#define GRID_EXTENT ((float3)(GNX * CELL_X, GNY * CELL, GNZ * CELL))
#define INV_CELL ((float3)(1.0f / CELL_X, 1.0f / CELL, 1.0f / CELL))
#define ORIGIN ((float3)(ORIGIN_X, ORIGIN_Y, ORIGIN_Z))

// PoCL (3.0, LLVM 14) calls its builtins (min, max, clamp, dot, isfinite, all, vloadn,
// select, rsqrt, ...) instead of inlining them, and each call spills the live vector
// registers; the per-particle and per-candidate code therefore uses these plain forms.
#define INLINE __attribute__((always_inline)) inline
#define FINITE1(f) ((as_uint(f) & 0x7f800000u) != 0x7f800000u)
#define FINITE3(v) (FINITE1((v).x) && FINITE1((v).y) && FINITE1((v).z))
#define DOT3(a, b) ((a).x * (b).x + (a).y * (b).y + (a).z * (b).z)
#define MAX0(f) ((f) > 0.0f ? (f) : 0.0f)
#define CLAMP_H(f) ((f) > 0.0f ? ((f) < H ? (f) : H) : 0.0f)

INLINE bool in_domain(float3 x) {
    float3 r = x - ORIGIN;
    return r.x >= 0.0f && r.y >= 0.0f && r.z >= 0.0f && r.x < GNX * CELL_X && r.y < GNY * CELL
           && r.z < GNZ * CELL && FINITE3(x);
}

INLINE bool is_active(float4 p) { return p.w >= 0.0f && in_domain(p.xyz); }

// Integer cell coordinates of a point known to be inside the domain.
INLINE int3 cell_coord(float3 x) {
    float3 r = (x - ORIGIN) * INV_CELL;  // >= 0 inside the domain: truncation is floor
    int3 c = (int3)((int)r.x, (int)r.y, (int)r.z);
    return (int3)(c.x < GNX - 1 ? c.x : GNX - 1, c.y < GNY - 1 ? c.y : GNY - 1,
                  c.z < GNZ - 1 ? c.z : GNZ - 1);
}

// Cell order: x fastest, then y inside a band of BAND rows, then z, then the band. Rows stay
// contiguous along x, and a sweep over the cells touches only 3 z-planes of one band at a
// time, which keeps the neighbour data of big grids in cache. NCELLS counts the padded grid.
INLINE int cell_index(int3 c) {
    int band = c.y / BAND, yb = c.y - band * BAND;
    return c.x + GNX * (yb + BAND * (c.z + GNZ * band));
}

// Neighbour loops: FOR_NEIGHBOURS(x, c, j) visits every candidate j near point x in cell c.
#if SORTED
// Cells are H wide and the cell index is x-fastest, so the x-neighbour cells of a (y, z) row
// are one contiguous range of sorted particles, and sorted by x inside (sort_cells).
#define GRID_ARGS global const int* cell_start
// Slots of the three cells around c.x in row (y, z) (any particle within H of x is there).
INLINE int2 row_range(global const int* cell_start, int3 c, int y, int z) {
    int row = cell_index((int3)(0, y, z));
    return (int2)(cell_start[row + (c.x > 0 ? c.x - 1 : 0)],
                  cell_start[row + (c.x < GNX - 1 ? c.x + 1 : GNX - 1) + 1]);
}
// Half-width of the smoothing sphere's chord through the slab of row (y, z) at x, widened
// by a rounding margin; negative when the sphere misses the slab.
INLINE float row_chord(float3 x, int y, int z) {
    float ylo = ORIGIN_Y + y * CELL, zlo = ORIGIN_Z + z * CELL;
    float ay = ylo - x.y, by = x.y - (ylo + CELL), az = zlo - x.z, bz = x.z - (zlo + CELL);
    float ddy = ay > 0.0f ? ay : by > 0.0f ? by : 0.0f;
    float ddz = az > 0.0f ? az : bz > 0.0f ? bz : 0.0f;
    float w2 = H2 - ddy * ddy - ddz * ddz;
    return w2 > 0.0f ? __builtin_sqrtf(w2) + 1.0e-4f * H : -1.0f;  // builtin: no library call
}
// The 9 rows of candidates around cell c, as slot indices _k = 0..8; rows off the grid are
// skipped. Bounds with ?: rather than min/max: PoCL calls those builtins, never inlines them.
#define FOR_ROW_SLOTS(c, y, z, k)                                                       \
    for (int z = (c).z - 1, k = 0; z <= (c).z + 1; ++z)                                \
        for (int y = (c).y - 1; y <= (c).y + 1; ++y, ++k)                               \
            if (y >= 0 && y < GNY && z >= 0 && z < GNZ)
#else
// The report's grid: 3x3x3 cells of size H, each a list of at most CAP particle ids.
#define GRID_ARGS global const int* counter, global const int* cells
#define FOR_NEIGHBOURS(XP, c, j)                                                     \
    for (int _z = (c).z > 0 ? (c).z - 1 : 0; _z <= ((c).z < GNZ - 1 ? (c).z + 1 : GNZ - 1); ++_z) \
        for (int _y = (c).y > 0 ? (c).y - 1 : 0; _y <= ((c).y < GNY - 1 ? (c).y + 1 : GNY - 1); ++_y) \
            for (int _x = (c).x > 0 ? (c).x - 1 : 0; _x <= ((c).x < GNX - 1 ? (c).x + 1 : GNX - 1); ++_x) \
                for (int _cid = cell_index((int3)(_x, _y, _z)), _m = 0,             \
                         _n = counter[_cid] < CAP ? counter[_cid] : CAP, j = 0;     \
                     _m < _n && ((j = cells[_cid * CAP + _m]), 1); ++_m)
#endif

// Separation direction for (nearly) coincident particles: antisymmetric, deterministic.
inline float3 tie_direction(int i, int j) {
    int lo = min(i, j), hi = max(i, j);
    float s = i < j ? 1.0f : -1.0f;
    int axis = (lo + hi) % 3;
    return s * (float3)(axis == 0, axis == 1, axis == 2);
}

#if HAS_TERRAIN
// Bilinear height and the normal of that bilinear patch at (x, z).
inline float terrain_sample(global const float* hf, float x, float z, float3* normal) {
    float2 t = ((float2)(x, z) - (float2)(T_OX, T_OZ)) * (1.0f / T_SP);
    t = clamp(t, (float2)(0.0f), (float2)(TNX - 1, TNZ - 1));
    int ix = min((int)t.x, TNX - 2), iz = min((int)t.y, TNZ - 2);
    float fx = t.x - ix, fz = t.y - iz;
    float h00 = hf[iz * TNX + ix], h10 = hf[iz * TNX + ix + 1];
    float h01 = hf[(iz + 1) * TNX + ix], h11 = hf[(iz + 1) * TNX + ix + 1];
    float dhdx = ((h10 - h00) * (1.0f - fz) + (h11 - h01) * fz) * (1.0f / T_SP);
    float dhdz = ((h01 - h00) * (1.0f - fx) + (h11 - h10) * fx) * (1.0f / T_SP);
    *normal = normalize((float3)(-dhdx, 1.0f, -dhdz));
    return mix(mix(h00, h10, fx), mix(h01, h11, fx), fz);
}
#endif

// Solid walls as a continuum of mirror particles (rest density, the particle's own pressure),
// integrated in closed form over the half-space beyond a plane at distance y < H.
// poly6 mass beyond the plane: rho0 * integral of W over the half-space.
INLINE float wall_density(float y) {
    // rho0 * pi/4 * POLY6_C * integral_y^h (h^2 - z^2)^4 dz, antiderivative in Horner form
    float z = CLAMP_H(y), z2 = z * z;
    float h2 = H2, h4 = h2 * h2;
    float f_z = z * (h4 * h4 + z2 * (-4.0f / 3.0f * h4 * h2 + z2 * (1.2f * h4
                + z2 * (-4.0f / 7.0f * h2 + z2 * (1.0f / 9.0f)))));
    const float f_h = H * h4 * h4 * (1.0f - 4.0f / 3.0f + 1.2f - 4.0f / 7.0f + 1.0f / 9.0f);
    return RHO0 * (0.25f * M_PI_F * POLY6_C) * (f_h - f_z);
}

// Plane integrals at distance y: spiky kernel (pressure), poly6 kernel and its y-derivative.
INLINE float wall_spiky(float y) {
    float u = H - CLAMP_H(y), u2 = u * u;
    return 30.0f / (H2 * H2 * H2) * (u2 * u2 * (0.25f * H - 0.2f * u));
}
INLINE float wall_poly6(float y) {
    float q = H2 - y * y, q2 = q * q;
    return 0.25f * M_PI_F * POLY6_C * q2 * q2;
}
INLINE float wall_poly6_dy(float y) {
    float q = H2 - y * y;
    return -2.0f * M_PI_F * POLY6_C * y * q * q * q;
}

// Call BODY(n, y) for every solid plane within H of x: the box faces and the terrain's
// tangent plane under x.
#if HAS_TERRAIN
#define TERRAIN_PLANE(P_, BODY)                                          \
    {                                                                   \
        float3 _n;                                                      \
        float _y = ((P_).y - terrain_sample(hf, (P_).x, (P_).z, &_n)) * _n.y; \
        if (_y < H) BODY(_n, MAX0(_y));                            \
    }
#else
#define TERRAIN_PLANE(P_, BODY)
#endif
#define FOR_WALLS(P_, BODY)                                                            \
    {                                                                                 \
        if ((P_).x - WALL_MIN_X < H) BODY(((float3)(1, 0, 0)), MAX0((P_).x - WALL_MIN_X));  \
        if (WALL_MAX_X - (P_).x < H) BODY(((float3)(-1, 0, 0)), MAX0(WALL_MAX_X - (P_).x)); \
        if ((P_).y - WALL_MIN_Y < H) BODY(((float3)(0, 1, 0)), MAX0((P_).y - WALL_MIN_Y));  \
        if (WALL_MAX_Y - (P_).y < H) BODY(((float3)(0, -1, 0)), MAX0(WALL_MAX_Y - (P_).y)); \
        if ((P_).z - WALL_MIN_Z < H) BODY(((float3)(0, 0, 1)), MAX0((P_).z - WALL_MIN_Z));  \
        if (WALL_MAX_Z - (P_).z < H) BODY(((float3)(0, 0, -1)), MAX0(WALL_MAX_Z - (P_).z)); \
        TERRAIN_PLANE(P_, BODY)                                                        \
    }
