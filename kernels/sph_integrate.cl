// Symplectic Euler step, collisions (box walls, terrain height field), domain kill,
// emitters (staggered spawn, death, respawn) and the non-finite guard. The step and the
// caps are arguments: dfsph chooses its step every substep.
// Emitter e occupies four float4 in `emitters`:
//   [0] position.xyz, nozzle spacing   [1] direction.xyz (unit), speed
//   [2] first slot, slot count, period [s], lifetime [s]   [3] nozzle side (points per row)

inline void contact(float3* x, float3* v, float3 n, float depth) {
    *x += n * depth;
    float vn = dot(*v, n);
    if (vn >= 0.0f) return;
    float3 vt = *v - vn * n;
    float vtl = length(vt);
    // Coulomb friction: the tangential speed drops by FRICTION times the normal impulse.
    float keep = vtl > 0.0f ? max(0.0f, 1.0f - FRICTION * (1.0f + RESTITUTION) * (-vn) / vtl) : 0.0f;
    *v = vt * keep - (RESTITUTION * vn) * n;
}


inline void collide(float3* x, float3* v, global const float* hf) {
    const float3 lo = (float3)(WALL_MIN_X, WALL_MIN_Y, WALL_MIN_Z) + RADIUS;
    const float3 hi = (float3)(WALL_MAX_X, WALL_MAX_Y, WALL_MAX_Z) - RADIUS;
    if (x->x < lo.x) contact(x, v, (float3)(1, 0, 0), lo.x - x->x);
    if (x->x > hi.x) contact(x, v, (float3)(-1, 0, 0), x->x - hi.x);
    if (x->y < lo.y) contact(x, v, (float3)(0, 1, 0), lo.y - x->y);
    if (x->y > hi.y) contact(x, v, (float3)(0, -1, 0), x->y - hi.y);
    if (x->z < lo.z) contact(x, v, (float3)(0, 0, 1), lo.z - x->z);
    if (x->z > hi.z) contact(x, v, (float3)(0, 0, -1), x->z - hi.z);
#if HAS_TERRAIN
    float3 n;
    float ground = terrain_sample(hf, x->x, x->z, &n) + RADIUS;
    if (x->y < ground) {
        // Lift vertically onto the surface (always leaves the solid), respond along the normal.
        x->y = ground;
        contact(x, v, n, 0.0f);
    }
#endif
}

INLINE float3 limit(float3 a, float cap, global int* stats, int which) {
    float m2 = DOT3(a, a);
    if (m2 > cap * cap) {
        atomic_inc(stats + which);
        return a * (cap / __builtin_sqrtf(m2));
    }
    return a;
}

kernel void integrate(global float4* pos, global float4* vel, global const float4* acc,
                      global const int* order, GRID_ARGS, global const float* hf,
                      global const float4* emitters, global int* stats, int substep,
                      float dt, float vcap, float acap) {
    int s = get_global_id(0);
    if (s >= N) return;
#if SORTED
    int i = order[s];
    float3 a = s < cell_start[NCELLS] ? acc[s].xyz : (float3)(0.0f);
#else
    int i = s;
    float3 a = acc[i].xyz;
#endif
    float4 p = pos[i], v = vel[i];
    float age = p.w;
    int e = (FINITE1(v.w) && v.w >= 0.0f && v.w < NEMIT) ? (int)v.w : -1;
    v.w = (float)e;
    bool was_active = age >= 0.0f;
    if (is_active(p)) {
        if (!FINITE3(v.xyz)) {
            // Corrupt velocity: the source of the trouble, reported as such.
            atomic_inc(stats + STAT_NONFINITE);
            atomic_min(stats + STAT_FIRST_BAD, substep * N + i);
            v.xyz = (float3)(0.0f);
            a = (float3)(0.0f);
        } else if (!FINITE3(a)) {
            // A neighbour's corrupt state (or an overflow) reached this force sum.
            atomic_inc(stats + STAT_NONFINITE);
            atomic_min(stats + STAT_FIRST_FORCE, substep * N + i);
            a = (float3)(0.0f);
        }
        a = limit(a, acap, stats, STAT_ACLAMP);
        float3 vn = limit(v.xyz + a * dt, vcap, stats, STAT_VCLAMP);
        float3 xn = p.xyz + vn * dt;
        collide(&xn, &vn, hf);
        if (!FINITE3(xn) || !FINITE3(vn)) {
            atomic_inc(stats + STAT_NONFINITE);
            atomic_min(stats + STAT_FIRST_FORCE, substep * N + i);
            xn = p.xyz;
            vn = (float3)(0.0f);
        }
        p.xyz = xn;
        v.xyz = vn;
        if (!in_domain(xn)) {
            atomic_inc(stats + STAT_KILLED);
            if (e >= 0) age -= emitters[4 * e + 2].z;  // wait for the slot's next turn
            else age = -1.0f;
            was_active = false;
            v.xyz = (float3)(0.0f);
        }
    } else {
        if (!FINITE3(p.xyz) || !FINITE3(v.xyz) || !FINITE1(age)) {
            // Corrupt input (written from outside): count it, park the particle, never spread.
            atomic_inc(stats + STAT_NONFINITE);
            atomic_min(stats + STAT_FIRST_BAD, substep * N + i);
            p.xyz = ORIGIN;
            v.xyz = (float3)(0.0f);
            if (!FINITE1(age)) age = -1.0f;
        }
        if (was_active) {
            // Active by age but outside the domain (placed there): kill without integrating.
            atomic_inc(stats + STAT_KILLED);
            age = e >= 0 ? age - emitters[4 * e + 2].z : -1.0f;
            was_active = false;
        }
    }
    if (e >= 0) {
        float4 e0 = emitters[4 * e], e1 = emitters[4 * e + 1], e2 = emitters[4 * e + 2];
        age += dt;
        bool died = false;
        if (was_active && age >= e2.w) {
            age -= e2.z;
            died = true;
        }
        if (age >= 0.0f && (!was_active || died)) {
            int side = (int)emitters[4 * e + 3].x;
            int k = (i - (int)e2.x) % (side * side);
            float3 dir = e1.xyz;
            float3 up = fabs(dir.y) < 0.9f ? (float3)(0, 1, 0) : (float3)(1, 0, 0);
            float3 u = normalize(cross(dir, up)), w = cross(dir, u);
            float ou = (k % side - 0.5f * (side - 1)) * e0.w;
            float ow = (k / side - 0.5f * (side - 1)) * e0.w;
            p.xyz = e0.xyz + u * ou + w * ow + dir * (e1.w * age);
            v.xyz = dir * e1.w;
        }
    }
    p.w = age;
    pos[i] = p;
    vel[i] = v;
}
