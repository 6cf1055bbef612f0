/* The cell forces of one body: muscle inputs, springs and dashpots, quadratic
 * water drag (paper Eqs. 10-16; docs/model.md, "From cells to a body" and "The swim").  Included by
 * kernels/swim.cl once per layout (kernels/lanes.h: V, LD, ST, EL, IX, LDX), not
 * built on its own; references in animat_cl/swim/reference.py. */

#include "body.h"

/* Muscle inputs y = u / (rho sqrt(sigma)) clipped to [-1, 1]; y[2k] = -1 is
 * the passive entry (rest length L0).  Reference: muscle_rest_lengths. */
static void LANE(muscle_inputs)(const body_t *B, global const real *restrict c)
{
    for (int i = 0; i < 2 * B->k; ++i)
        ST(B->y, i, VCLIP(LD(c, i) * R(INV_AMP)));
}

/* Cell forces F = springs + dashpots + drag, from positions x = [px | py] and
 * velocities v = [vx | vy]; F = [Fx | Fy].  Reference: forces, drag_forces,
 * muscle_rest_lengths. */
static void LANE(forces)(const body_t *B, global const real *restrict x, global const real *restrict v,
                         global real *restrict F)
{
    const int n = B->n, b = B->b, m = B->m;
    global const real *restrict px = x, *restrict py = x + EL(n);
    global const real *restrict vx = v, *restrict vy = v + EL(n);
    global real *restrict fx = B->f, *restrict fy = B->f + EL(m);
    global real *restrict Fx = F, *restrict Fy = F + EL(n);
    global const real *restrict y = B->y;

    for (int i = 0; i < n; ++i) {
        ST(Fx, i, R(0));
        ST(Fy, i, R(0));
    }
    /* Springs and dashpots, slot by slot; cell i owns slot (d, i) for
     * i < out_len[d] and keeps the force, its partner gets the reaction.
     * (BENCH_NO_* switch a term off for bench/generation.py's cost split.) */
#ifndef BENCH_NO_SPRINGS
    for (int d = 0; d < B->Do; ++d) {
        const VI nd_lane = IX(B->out_len, d);  /* cells with more than d springs, per lane */
        const int nd = MAX_LANE(nd_lane);
        global const int *restrict P = B->partner + TX(d * n);
        global const int *restrict S = B->src + TX(d * n);
        global const real *restrict L0 = B->L0 + EL(d * n);
        global real *restrict gx = fx + EL(d * n), *restrict gy = fy + EL(d * n);
        for (int i = 0; i < nd; ++i) {
            const VI o = IX(P, i);
            const V dx = LDX(px, o) - LD(px, i), dy = LDX(py, o) - LD(py, i);
            const V len = VSQRT(dx * dx + dy * dy);
            const V inv = R(1) / len;
            /* muscle rest length (swim_reference.muscle_rest_lengths): L0 at y = -1 */
#ifdef STROKE_BOUNDED
            /* body.stroke = "bounded": L0 - (1 - l_s/l_n) min(L0, l_n) at y = +1 */
            const V L0i = LD(L0, i);
            const V L = L0i + R(SHORTF) * R(0.5) * (L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) + LDX(y, IX(S, i)));
#else
            /* body.stroke = "relative": L0 * l_s / l_n at y = +1 */
            const V L = LD(L0, i) * (R(1) + R(SHORTF) * R(0.5) * (R(1) + LDX(y, IX(S, i))));
#endif
            const V dvx = LDX(vx, o) - LD(vx, i), dvy = LDX(vy, o) - LD(vy, i);
            const V fm = R(STIFF) * (len - L) + R(DAMP) * (dvx * dx + dvy * dy) * inv;
            const V ex = fm * dx * inv, ey = fm * dy * inv;
            ADD_LIVE(Fx, i, ex, i, nd_lane);  /* Fx[i] += ex where the lane owns slot (d, i) */
            ADD_LIVE(Fy, i, ey, i, nd_lane);
            ST(gx, i, ex);
            ST(gy, i, ey);
        }
    }
#endif
    /* Quadratic drag on each ring entry, Eqs. (10)-(16), stored negated:
     * every entry of the in-table is subtracted. */
    global real *restrict qx = fx + EL(m - 1 - b), *restrict qy = fy + EL(m - 1 - b);
#ifndef BENCH_NO_DRAG
    for (int r = 0; r < b; ++r) {
        const VI c = IX(B->rc, r), p = IX(B->rp, r), q = IX(B->rn, r);
        V tx = LDX(px, p) - LDX(px, q), ty = LDX(py, p) - LDX(py, q);        /* Eq. (13) */
        const V hx = LDX(py, c) - LDX(py, p), hy = LDX(px, p) - LDX(px, c);  /* hanging cell: perpendicular to its spring */
        const VI h = IX(B->rh, r);
        tx = PICK(h, hx, tx);
        ty = PICK(h, hy, ty);
        const V inv = R(1) / VSQRT(tx * tx + ty * ty);
        tx *= inv;
        ty *= inv;
        const V nx = -ty, ny = tx;                                           /* Eq. (14) */
        const V vt = tx * LDX(vx, c) + ty * LDX(vy, c);                      /* Eq. (16) */
        const V vn = nx * LDX(vx, c) + ny * LDX(vy, c);                      /* Eq. (15) */
        const V ft = -R(DRAG_T) * vt * VABS(vt);                             /* Eq. (11) */
        const V fn = -R(DRAG_N) * vn * VABS(vn);                             /* Eq. (12) */
        ST(qx, r, -(ft * tx + fn * nx));
        ST(qy, r, -(ft * ty + fn * ny));
    }
#endif
    /* Reactions and drag, gathered slot by slot. */
    for (int d = 0; d < B->Di; ++d) {
        global const int *restrict idx = B->in_idx + TX(d * n);
        for (int i = 0; i < n; ++i) {
            ST(Fx, i, LD(Fx, i) - LDX(fx, IX(idx, i)));
            ST(Fy, i, LD(Fy, i) - LDX(fy, IX(idx, i)));
        }
    }
}
