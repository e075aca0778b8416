// Uniform grids. Atomic grid (the report's): counter grid + particle grid with a per-cell cap.
// Sorted grid: counting sort by cell, ties broken by particle index, so it is deterministic.

kernel void grid_reset(global int* counter, int n) {
    int i = get_global_id(0);
    if (i < n) counter[i] = 0;
}

kernel void grid_insert(global const float4* pos, global int* counter, global int* cells,
                        global int* stats) {
    int i = get_global_id(0);
    if (i >= N) return;
    float4 p = pos[i];
    if (!is_active(p)) return;
    int cid = cell_index(cell_coord(p.xyz));
    int slot = atomic_inc(counter + cid);
    if (slot < CAP)
        cells[cid * CAP + slot] = i;
    else
        atomic_inc(stats + STAT_OVERFLOW);
}

// Cell of each particle (NCELLS = sentinel for inactive ones) and its arrival rank.
kernel void sort_count(global const float4* pos, global int* pcell, global int* rank,
                       global int* counts) {
    int i = get_global_id(0);
    if (i >= N) return;
    float4 p = pos[i];
    int cid = is_active(p) ? cell_index(cell_coord(p.xyz)) : NCELLS;
    pcell[i] = cid;
    rank[i] = atomic_inc(counts + cid);
}

// Exclusive prefix sum of counts[0..NCELLS] in blocks of SCAN_B (three deterministic passes).
kernel void scan_block_sums(global const int* counts, global int* sums) {
    int b = get_global_id(0);
    if (b >= NBLOCKS) return;
    int lo = b * SCAN_B, hi = min(lo + SCAN_B, NCELLS + 1);
    int s = 0;
    for (int k = lo; k < hi; ++k) s += counts[k];
    sums[b] = s;
}

kernel void scan_sums(global int* sums, int nblocks) {
    if (get_global_id(0) != 0) return;
    int run = 0;
    for (int b = 0; b < nblocks; ++b) {
        int s = sums[b];
        sums[b] = run;
        run += s;
    }
}

kernel void scan_write(global const int* counts, global const int* sums, global int* start) {
    int b = get_global_id(0);
    if (b >= NBLOCKS) return;
    int lo = b * SCAN_B, hi = min(lo + SCAN_B, NCELLS + 1);
    int run = sums[b];
    for (int k = lo; k < hi; ++k) {
        start[k] = run;
        run += counts[k];
    }
    if (hi == NCELLS + 1) start[NCELLS + 1] = run;
}

kernel void sort_scatter(global const int* pcell, global const int* rank,
                         global const int* start, global int* order) {
    int i = get_global_id(0);
    if (i >= N) return;
    order[start[pcell[i]] + rank[i]] = i;
}

// Atomic arrival order is not deterministic: restore a fixed order inside each cell, by x
// and then by particle index. Cells are x-fastest, so every (y, z) row of cells is then
// sorted by x and the force kernels cut it to the smoothing sphere's chord by bisection.
// The inactive sentinel cell is left alone; its order never reaches the particle state.
#define BEFORE(xa, a, xb, b) ((xa) < (xb) || ((xa) == (xb) && (a) < (b)))

kernel void sort_cells(global const int* start, global int* order, global const float4* pos) {
    int c = get_global_id(0);
    if (c >= NCELLS) return;
    int lo = start[c], hi = start[c + 1];
    for (int a = lo + 1; a < hi; ++a) {
        int key = order[a];
        float kx = pos[key].x;
        int b = a - 1;
        while (b >= lo && BEFORE(kx, key, pos[order[b]].x, order[b])) {
            order[b + 1] = order[b];
            --b;
        }
        order[b + 1] = key;
    }
}

// Structure-of-arrays copy in cell order for the SIMD force kernels.
kernel void sort_gather(global const int* order, global const float4* pos,
                        global const float4* vel, global float* sx, global float* sy,
                        global float* sz, global float* svx, global float* svy,
                        global float* svz) {
    int s = get_global_id(0);
    if (s >= N) return;
    int i = order[s];
    float4 p = pos[i], v = vel[i];
    // The SIMD loops read whole vectors past a range's end and rely on 0 * value = 0, so the
    // copies must be finite: inactive particles go far away, corrupt velocities read as 0
    // (the state itself is reported and repaired by the integrate kernel).
    if (!is_active(p)) p.xyz = (float3)(1.0e15f);
    if (!FINITE3(v.xyz)) v.xyz = (float3)(0.0f);
    sx[s] = p.x;
    sy[s] = p.y;
    sz[s] = p.z;
    svx[s] = v.x;
    svy[s] = v.y;
    svz[s] = v.z;
}
