/* The cell forces of one body: muscle inputs, springs and dashpots, quadratic
 * water drag (paper Eqs. 10-16; docs/model.md, "From cells to a body" and "The swim").  Included by
 * kernels/swim.cl once per lane width (kernels/lanes.h: V, LD, ST, EL), not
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
        const int nd = B->out_len[d];
        global const int *restrict P = B->partner + d * n;
        global const int *restrict S = B->src + d * n;
        global const real *restrict L0 = B->L0 + EL(d * n);
        global real *restrict gx = fx + EL(d * n), *restrict gy = fy + EL(d * n);
        for (int i = 0; i < nd; ++i) {
            const int o = P[i];
            const V dx = LD(px, o) - LD(px, i), dy = LD(py, o) - LD(py, i);
            const V len = VSQRT(dx * dx + dy * dy);
            const V inv = R(1) / len;
            /* muscle rest length (swim_reference.muscle_rest_lengths): L0 at y = -1 */
#ifdef STROKE_BOUNDED
            /* body.stroke = "bounded": L0 - (1 - l_s/l_n) min(L0, l_n) at y = +1 */
            const V L0i = LD(L0, i);
            const V L = L0i + R(SHORTF) * R(0.5) * (L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) + LD(y, S[i]));
#else
            /* body.stroke = "relative": L0 * l_s / l_n at y = +1 */
            const V L = LD(L0, i) * (R(1) + R(SHORTF) * R(0.5) * (R(1) + LD(y, S[i])));
#endif
            const V dvx = LD(vx, o) - LD(vx, i), dvy = LD(vy, o) - LD(vy, i);
            const V fm = R(STIFF) * (len - L) + R(DAMP) * (dvx * dx + dvy * dy) * inv;
            const V ex = fm * dx * inv, ey = fm * dy * inv;
            ST(Fx, i, LD(Fx, i) + ex);
            ST(Fy, i, LD(Fy, i) + ey);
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
        const int c = B->rc[r], p = B->rp[r], q = B->rn[r];
        V tx = LD(px, p) - LD(px, q), ty = LD(py, p) - LD(py, q);            /* Eq. (13) */
        const V hx = LD(py, c) - LD(py, p), hy = LD(px, p) - LD(px, c);      /* hanging cell: perpendicular to its spring */
        const int h = B->rh[r];
        tx = h ? hx : tx;
        ty = h ? hy : ty;
        const V inv = R(1) / VSQRT(tx * tx + ty * ty);
        tx *= inv;
        ty *= inv;
        const V nx = -ty, ny = tx;                                           /* Eq. (14) */
        const V vt = tx * LD(vx, c) + ty * LD(vy, c);                        /* Eq. (16) */
        const V vn = nx * LD(vx, c) + ny * LD(vy, c);                        /* Eq. (15) */
        const V ft = -R(DRAG_T) * vt * VABS(vt);                             /* Eq. (11) */
        const V fn = -R(DRAG_N) * vn * VABS(vn);                             /* Eq. (12) */
        ST(qx, r, -(ft * tx + fn * nx));
        ST(qy, r, -(ft * ty + fn * ny));
    }
#endif
    /* Reactions and drag, gathered slot by slot. */
    for (int d = 0; d < B->Di; ++d) {
        global const int *restrict idx = B->in_idx + d * n;
        for (int i = 0; i < n; ++i) {
            ST(Fx, i, LD(Fx, i) - LD(fx, idx[i]));
            ST(Fy, i, LD(Fy, i) - LD(fy, idx[i]));
        }
    }
}
