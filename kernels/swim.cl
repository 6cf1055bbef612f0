/* The swim of a whole batch of bodies: one work-item per body, the whole time
 * loop inside (MODEL.md section 6; paper Eqs. 1-2 and 10-16).  The numpy
 * reference of every device function is named beside it
 * (animat_cl/swim_reference.py); tests/test_kernel_vs_reference.py holds
 * the two together.
 *
 * Arguments: in the order of animat_cl/evaluator.py's KERNEL_ARGS (a test
 * compares that table with this kernel's argument names).
 *
 * Per-body layout (offsets from meta, animat_cl/batch.py; n cells, b ring
 * entries, k CPGs, Do spring slots, Di in-table depth of the body):
 *   state   [px | py | vx | vy], 4n reals at 4*cell_off
 *   cpg     [u | v], 2k reals at 2*cpg_off
 *   fscr    force scratch [fx | fy], m = Do*n + b + 1 reals each, at 2*fs_off:
 *           entry d*n + i is the force of cell i's d-th owned spring, entry
 *           Do*n + r the negated drag of ring entry r, entry m - 1 the zero
 *           the in-table pads with
 *   cscr    cell scratch, CELL_W*n reals at CELL_W*cell_off:
 *             Euler (CELL_W 2):  [Fx | Fy]
 *             RK    (CELL_W 14): [Fx | Fy] (2n), the running sum of W[s] k_s
 *             for [x | v] (4n), stage buffers A and B, [x | v] each (4n + 4n);
 *             stage s reads A or B (stage 0 reads the state) and writes the
 *             other: the stages ping-pong, so no loop reads what it writes
 *   gscr    CPG scratch, CPG_W*k reals at CPG_W*cpg_off:
 *             Euler (CPG_W 2): [du | dv]
 *             RK    (CPG_W 8): [du | dv], the running sum (2k), stage buffers
 *             A and B (2k + 2k)
 *   yscr    muscle inputs [y_u | y_v | -1], 2k + 1 reals at 2*cpg_off + body
 *   rec     recorded frames [px | py | u | v], 2(n + k) reals each, at rec_off
 *
 * Model constants arrive as -D options (animat_cl/evaluator.py), so the
 * compiler folds them.  Every loop over cells, springs or ring entries reads
 * through restrict pointers and writes only its own index, so it vectorises.
 */
#include "common.h"

/* One body's view of the batch arrays (slot-major tables: entry d*n + i). */
typedef struct {
    int n, b, k;        /* cells, ring entries, CPGs */
    int Do, Di;         /* spring slots (most springs a cell owns), in-table depth (most entries a cell gathers) */
    int m;              /* force-scratch length per component, Do*n + b + 1 */
    global const int *restrict partner;  /* [d*n + i]: the other cell of cell i's d-th owned spring */
    global const int *restrict src;      /* [d*n + i]: its muscle input in y (2k: passive, y = -1) */
    global const int *restrict out_len;  /* [d]: cells owning more than d springs (slot d is a prefix) */
    global const real *restrict L0;      /* [d*n + i]: its rest length */
    global const int *restrict in_idx;   /* [d*n + i]: d-th force-scratch entry cell i subtracts (m - 1: pad) */
    global const int *restrict rc, *restrict rp, *restrict rn;  /* ring entry r: its cell, the previous and next ring cell */
    global const int *restrict rh;       /* [r]: 1 when rp == rn, a cell hanging on one spring */
    global const uchar *restrict mcnt;   /* [j*k + i]: links (i, j), i.e. CPG j in N_i; used unless real_matrix */
    global const real *restrict mcos, *restrict msin;  /* [j*k + i]: sums of cos, sin phi_ij; when real_matrix */
    global const real *restrict deg;     /* [i]: |N_i| */
    int real_matrix;    /* the coupling reads mcos/msin: a phase delay is non-zero, or a pair has > 255 links */
    global real *restrict f;  /* force scratch [fx | fy] */
    global real *restrict y;  /* muscle inputs [y_u | y_v | -1] */
} body_t;

/* Muscle inputs y = u / (rho sqrt(sigma)) clipped to [-1, 1]; y[2k] = -1 is
 * the passive entry (rest length L0).  Reference: muscle_rest_lengths. */
static void muscle_inputs(const body_t *B, global const real *restrict c)
{
    for (int i = 0; i < 2 * B->k; ++i)
        B->y[i] = clip1(c[i] * R(INV_AMP));
}

/* Cell forces F = springs + dashpots + drag, from positions x = [px | py] and
 * velocities v = [vx | vy]; F = [Fx | Fy].  Reference: forces, drag_forces,
 * muscle_rest_lengths. */
static void forces(const body_t *B, global const real *restrict x, global const real *restrict v,
                   global real *restrict F)
{
    const int n = B->n, b = B->b, m = B->m;
    global const real *restrict px = x, *restrict py = x + n;
    global const real *restrict vx = v, *restrict vy = v + n;
    global real *restrict fx = B->f, *restrict fy = B->f + m;
    global real *restrict Fx = F, *restrict Fy = F + n;
    global const real *restrict y = B->y;

    for (int i = 0; i < n; ++i) {
        Fx[i] = R(0);
        Fy[i] = R(0);
    }
    /* Springs and dashpots, slot by slot; cell i owns slot (d, i) for
     * i < out_len[d] and keeps the force, its partner gets the reaction.
     * (BENCH_NO_* switch a term off for bench/generation.py's cost split.) */
#ifndef BENCH_NO_SPRINGS
    for (int d = 0; d < B->Do; ++d) {
        const int nd = B->out_len[d];
        global const int *restrict P = B->partner + d * n;
        global const int *restrict S = B->src + d * n;
        global const real *restrict L0 = B->L0 + d * n;
        global real *restrict gx = fx + d * n, *restrict gy = fy + d * n;
        for (int i = 0; i < nd; ++i) {
            const int o = P[i];
            const real dx = px[o] - px[i], dy = py[o] - py[i];
            const real len = SQRT(dx * dx + dy * dy);
            const real inv = R(1) / len;
            /* muscle rest length (swim_reference.muscle_rest_lengths): L0 at y = -1 */
#ifdef STROKE_BOUNDED
            /* body.stroke = "bounded": L0 - (1 - l_s/l_n) min(L0, l_n) at y = +1 */
            const real L0i = L0[i];
            const real L = L0i + R(SHORTF) * R(0.5) * (L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) + y[S[i]]);
#else
            /* body.stroke = "relative": L0 * l_s / l_n at y = +1 */
            const real L = L0[i] * (R(1) + R(SHORTF) * R(0.5) * (R(1) + y[S[i]]));
#endif
            const real dvx = vx[o] - vx[i], dvy = vy[o] - vy[i];
            const real fm = R(STIFF) * (len - L) + R(DAMP) * (dvx * dx + dvy * dy) * inv;
            const real ex = fm * dx * inv, ey = fm * dy * inv;
            Fx[i] += ex;
            Fy[i] += ey;
            gx[i] = ex;
            gy[i] = ey;
        }
    }
#endif
    /* Quadratic drag on each ring entry, Eqs. (10)-(16), stored negated:
     * every entry of the in-table is subtracted. */
    global real *restrict qx = fx + (m - 1 - b), *restrict qy = fy + (m - 1 - b);
#ifndef BENCH_NO_DRAG
    for (int r = 0; r < b; ++r) {
        const int c = B->rc[r], p = B->rp[r], q = B->rn[r];
        real tx = px[p] - px[q], ty = py[p] - py[q];              /* Eq. (13) */
        const real hx = py[c] - py[p], hy = px[p] - px[c];        /* hanging cell: perpendicular to its spring */
        const int h = B->rh[r];
        tx = h ? hx : tx;
        ty = h ? hy : ty;
        const real inv = R(1) / SQRT(tx * tx + ty * ty);
        tx *= inv;
        ty *= inv;
        const real nx = -ty, ny = tx;                             /* Eq. (14) */
        const real vt = tx * vx[c] + ty * vy[c];                  /* Eq. (16) */
        const real vn = nx * vx[c] + ny * vy[c];                  /* Eq. (15) */
        const real ft = -R(DRAG_T) * vt * FABS(vt);               /* Eq. (11) */
        const real fn = -R(DRAG_N) * vn * FABS(vn);               /* Eq. (12) */
        qx[r] = -(ft * tx + fn * nx);
        qy[r] = -(ft * ty + fn * ny);
    }
#endif
    /* Reactions and drag, gathered slot by slot. */
    for (int d = 0; d < B->Di; ++d) {
        global const int *restrict idx = B->in_idx + d * n;
        for (int i = 0; i < n; ++i) {
            Fx[i] -= fx[idx[i]];
            Fy[i] -= fy[idx[i]];
        }
    }
}

/* Right side of Eq. (1) for c = [u | v]; g = [du | dv].  All rho_i are equal,
 * so rho_i / rho_j = 1, and the coupling is
 *   -k (|N_i| x_i - sum_{j in N_i} R(phi_ij) x_j),
 * summed sender by sender (column j of a dense k x k matrix), eight senders per
 * pass (then four, then one), so each inner loop runs over receivers i
 * contiguously, vectorises and reads and writes the sums once per eight
 * columns.  Without phase delays the
 * matrix holds link counts as uchar (R = identity): an eighth of the memory
 * traffic of a double matrix.  Reference: cpg_rhs. */
static void cpg_rhs(const body_t *B, global const real *restrict c, global real *restrict g)
{
    const int k = B->k;
    global real *restrict gu = g, *restrict gv = g + k;
    for (int i = 0; i < k; ++i) {
        const real u = c[i], v = c[k + i];
        const real q = R(LAM_RHO2) * (u * u + v * v - R(RHO2_SIGMA));   /* Eq. (2) */
#ifdef BENCH_NO_COUPLING
        gu[i] = -q * u - R(OMEGA) * v;  /* uncoupled: the oscillators stay on their limit cycle */
        gv[i] = R(OMEGA) * u - q * v;
    }
    if (k >= 0)
        return;
#else
        gu[i] = -q * u - R(OMEGA) * v - R(CPG_K) * B->deg[i] * u;
        gv[i] = R(OMEGA) * u - q * v - R(CPG_K) * B->deg[i] * v;
    }
#endif
    int j = 0;
    if (!B->real_matrix) {
        /* Eight senders per pass: two four-sender sums added to g in
         * turn, bit for bit two four-sender passes with half their loads
         * and stores of gu and gv (3 % of the swim on CPG-rich bodies). */
        for (; j + 8 <= k; j += 8) {
            global const uchar *restrict a0 = B->mcnt + j * k, *restrict a1 = a0 + k;
            global const uchar *restrict a2 = a1 + k, *restrict a3 = a2 + k;
            global const uchar *restrict a4 = a3 + k, *restrict a5 = a4 + k;
            global const uchar *restrict a6 = a5 + k, *restrict a7 = a6 + k;
            const real u0 = R(CPG_K) * c[j], u1 = R(CPG_K) * c[j + 1];
            const real u2 = R(CPG_K) * c[j + 2], u3 = R(CPG_K) * c[j + 3];
            const real u4 = R(CPG_K) * c[j + 4], u5 = R(CPG_K) * c[j + 5];
            const real u6 = R(CPG_K) * c[j + 6], u7 = R(CPG_K) * c[j + 7];
            const real v0 = R(CPG_K) * c[k + j], v1 = R(CPG_K) * c[k + j + 1];
            const real v2 = R(CPG_K) * c[k + j + 2], v3 = R(CPG_K) * c[k + j + 3];
            const real v4 = R(CPG_K) * c[k + j + 4], v5 = R(CPG_K) * c[k + j + 5];
            const real v6 = R(CPG_K) * c[k + j + 6], v7 = R(CPG_K) * c[k + j + 7];
            for (int i = 0; i < k; ++i) {
                const real w0 = a0[i], w1 = a1[i], w2 = a2[i], w3 = a3[i];
                const real w4 = a4[i], w5 = a5[i], w6 = a6[i], w7 = a7[i];
                const real pu = (w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3);
                const real qu = (w4 * u4 + w5 * u5) + (w6 * u6 + w7 * u7);
                const real pv = (w0 * v0 + w1 * v1) + (w2 * v2 + w3 * v3);
                const real qv = (w4 * v4 + w5 * v5) + (w6 * v6 + w7 * v7);
                gu[i] = (gu[i] + pu) + qu;
                gv[i] = (gv[i] + pv) + qv;
            }
        }
        for (; j + 4 <= k; j += 4) {
            global const uchar *restrict a0 = B->mcnt + j * k, *restrict a1 = a0 + k;
            global const uchar *restrict a2 = a1 + k, *restrict a3 = a2 + k;
            const real u0 = R(CPG_K) * c[j], u1 = R(CPG_K) * c[j + 1];
            const real u2 = R(CPG_K) * c[j + 2], u3 = R(CPG_K) * c[j + 3];
            const real v0 = R(CPG_K) * c[k + j], v1 = R(CPG_K) * c[k + j + 1];
            const real v2 = R(CPG_K) * c[k + j + 2], v3 = R(CPG_K) * c[k + j + 3];
            for (int i = 0; i < k; ++i) {
                const real w0 = a0[i], w1 = a1[i], w2 = a2[i], w3 = a3[i];
                gu[i] += (w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3);
                gv[i] += (w0 * v0 + w1 * v1) + (w2 * v2 + w3 * v3);
            }
        }
        for (; j < k; ++j) {
            global const uchar *restrict a0 = B->mcnt + j * k;
            const real u0 = R(CPG_K) * c[j], v0 = R(CPG_K) * c[k + j];
            for (int i = 0; i < k; ++i) {
                const real w0 = a0[i];
                gu[i] += w0 * u0;
                gv[i] += w0 * v0;
            }
        }
        return;
    }
    for (; j + 4 <= k; j += 4) {
        global const real *restrict m0 = B->mcos + j * k, *restrict m1 = m0 + k;
        global const real *restrict m2 = m1 + k, *restrict m3 = m2 + k;
        global const real *restrict s0 = B->msin + j * k, *restrict s1 = s0 + k;
        global const real *restrict s2 = s1 + k, *restrict s3 = s2 + k;
        const real u0 = R(CPG_K) * c[j], u1 = R(CPG_K) * c[j + 1];
        const real u2 = R(CPG_K) * c[j + 2], u3 = R(CPG_K) * c[j + 3];
        const real v0 = R(CPG_K) * c[k + j], v1 = R(CPG_K) * c[k + j + 1];
        const real v2 = R(CPG_K) * c[k + j + 2], v3 = R(CPG_K) * c[k + j + 3];
        for (int i = 0; i < k; ++i) {
            gu[i] += (m0[i] * u0 - s0[i] * v0) + (m1[i] * u1 - s1[i] * v1)
                   + (m2[i] * u2 - s2[i] * v2) + (m3[i] * u3 - s3[i] * v3);
            gv[i] += (s0[i] * u0 + m0[i] * v0) + (s1[i] * u1 + m1[i] * v1)
                   + (s2[i] * u2 + m2[i] * v2) + (s3[i] * u3 + m3[i] * v3);
        }
    }
    for (; j < k; ++j) {
        global const real *restrict mc = B->mcos + j * k, *restrict ms = B->msin + j * k;
        const real ku = R(CPG_K) * c[j], kv = R(CPG_K) * c[k + j];
        for (int i = 0; i < k; ++i) {
            gu[i] += mc[i] * ku - ms[i] * kv;
            gv[i] += ms[i] * ku + mc[i] * kv;
        }
    }
}

/* Mean of n coordinates: the centre of mass (Eq. 17 read as such).  Reference: swim (its com0). */
static real centre_x(global const real *restrict px, int n)
{
    real acc = R(0);
    for (int i = 0; i < n; ++i)
        acc += px[i];
    return acc / (real)n;
}

/* One recorded frame [px | py | u | v].  Reference: swim (its records). */
static void record(global real *restrict rec, global const real *restrict x, global const real *restrict c,
                   int n, int k)
{
    for (int i = 0; i < 2 * n; ++i)
        rec[i] = x[i];
    for (int i = 0; i < 2 * k; ++i)
        rec[2 * n + i] = c[i];
}

/* The whole swim of body get_global_id(0): t_sim / dt steps of the
 * integrator, stopped at the first non-finite state.  Reference: swim, step. */
__kernel void swim(const int n_bodies, const int n_steps, const int record_every,
                   global const int *restrict meta,
                   global real *restrict state, global real *restrict cpg,
                   global const int *restrict partner, global const int *restrict src,
                   global const real *restrict L0, global const int *restrict out_len,
                   global const int *restrict in_idx,
                   global const int *restrict rc, global const int *restrict rp,
                   global const int *restrict rn, global const int *restrict rh,
                   global const real *restrict deg, global const uchar *restrict mcnt,
                   global const real *restrict mcos, global const real *restrict msin,
                   const int real_matrix,
                   global real *restrict fscr, global real *restrict cscr,
                   global real *restrict gscr, global real *restrict yscr,
                   global real *restrict com, global int *restrict status,
                   global real *restrict rec)
{
    const int id = get_global_id(0);
    if (id >= n_bodies)
        return;
    global const int *m = meta + id * META_LEN;
    const int co = m[M_CELL_OFF], ro = m[M_RING_OFF], ko = m[M_CPG_OFF], mo = m[M_MAT_OFF];
    const int oo = m[M_OUT_OFF];
    body_t B;
    B.n = m[M_N_CELLS];
    B.b = m[M_N_RING];
    B.k = m[M_N_CPG];
    B.Do = m[M_N_OUT];
    B.Di = m[M_N_IN];
    B.m = B.Do * B.n + B.b + 1;
    B.partner = partner + oo;
    B.src = src + oo;
    B.L0 = L0 + oo;
    B.out_len = out_len + m[M_OUTLEN_OFF];
    B.in_idx = in_idx + m[M_IN_OFF];
    B.rc = rc + ro;
    B.rp = rp + ro;
    B.rn = rn + ro;
    B.rh = rh + ro;
    B.deg = deg + ko;
    B.mcnt = mcnt + mo;
    B.mcos = mcos + mo;
    B.msin = msin + mo;
    B.real_matrix = real_matrix;
    B.f = fscr + 2 * m[M_FS_OFF];
    B.y = yscr + 2 * ko + id;
    B.f[B.m - 1] = R(0);       /* the in-table's padding entry */
    B.f[2 * B.m - 1] = R(0);
#if defined(BENCH_NO_SPRINGS) || defined(BENCH_NO_DRAG)
    for (int i = 0; i < 2 * B.m; ++i)  /* the switched-off term's entries stay zero */
        B.f[i] = R(0);
#endif
    const int n = B.n, k = B.k;

    global real *restrict x = state + 4 * co;  /* [px | py] */
    global real *restrict v = x + 2 * n;       /* [vx | vy] */
    global real *restrict c = cpg + 2 * ko;    /* [u | v] */
    global real *restrict F = cscr + CELL_W * co;
    global real *restrict g = gscr + CPG_W * ko;
    global real *restrict rbuf = rec + m[M_REC_OFF];
    B.y[2 * k] = R(-1);

    com[4 * id + 0] = centre_x(x, n);
    com[4 * id + 1] = centre_x(x + n, n);
    int bad = 0, step = 0;
    for (; step < n_steps && !bad; ++step) {
        if (record_every > 0 && step % record_every == 0)
            record(rbuf + (step / record_every) * 2 * (n + k), x, c, n, k);
#ifdef INTEGRATOR_EULER
        /* Semi-implicit Euler, in the order fixed by MODEL.md section 6. */
        muscle_inputs(&B, c);
        forces(&B, x, v, F);
        cpg_rhs(&B, c, g);
        for (int i = 0; i < 2 * n; ++i) {
            const real vi = v[i] + R(DT) * F[i] * R(INV_MASS);
            const real xi = x[i] + R(DT) * vi;
            v[i] = vi;
            x[i] = xi;
            bad |= !(FABS(xi) <= REAL_MAX) | !(FABS(vi) <= REAL_MAX);
        }
        for (int i = 0; i < 2 * k; ++i) {
            c[i] += R(DT) * g[i];
            bad |= !(FABS(c[i]) <= REAL_MAX);
        }
#else
        /* Explicit Runge-Kutta whose stage s+1 is evaluated at y + A[s+1] dt k_s
         * (midpoint, classic RK4); y += dt * sum_s W[s] k_s.  Stage states
         * ping-pong between two buffers so no loop reads what it writes.
         * One call site of forces() for all stages: a version with the two
         * midpoint stages written out was 1.6x slower on PoCL 3.0. */
        const real A[4] = {R(0), R(RK_A1), R(RK_A2), R(RK_A3)};
        const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B2), R(RK_B3)};
        global real *restrict acx = F + 2 * n;   /* running sum of W k: [x | v] */
        global real *restrict acc_c = g + 2 * k;
        for (int st = 0; st < N_STAGES; ++st) {
            global const real *restrict xin = st == 0 ? x : acx + 4 * n * (2 - (st & 1));
            global const real *restrict vin = xin + 2 * n;
            global const real *restrict cin = st == 0 ? c : acc_c + 2 * k * (2 - (st & 1));
            global real *restrict xout = acx + 4 * n * (1 + (st & 1));
            global real *restrict vout = xout + 2 * n;
            global real *restrict cout = acc_c + 2 * k * (1 + (st & 1));
            muscle_inputs(&B, cin);
            forces(&B, xin, vin, F);
            cpg_rhs(&B, cin, g);
            const real w = W[st];
            /* One output array per loop: a loop writing several arrays
             * that LLVM cannot prove apart needs more run-time alias checks
             * than it allows, and stayed scalar (perf on PoCL 3.0).  Each
             * element's arithmetic is unchanged, so results are bit for bit
             * those of the joint loop. */
            global const real *restrict vin_ = vin;
            if (st + 1 < N_STAGES) {
                const real h = R(DT) * A[st + 1];
                if (st == 0) {
                    for (int i = 0; i < 2 * n; ++i)
                        acx[i] = R(0) + w * vin_[i];
                    for (int i = 0; i < 2 * n; ++i)
                        acx[2 * n + i] = R(0) + w * (F[i] * R(INV_MASS));
                    for (int i = 0; i < 2 * k; ++i)
                        acc_c[i] = R(0) + w * g[i];
                } else {
                    for (int i = 0; i < 2 * n; ++i)
                        acx[i] = acx[i] + w * vin_[i];
                    for (int i = 0; i < 2 * n; ++i)
                        acx[2 * n + i] = acx[2 * n + i] + w * (F[i] * R(INV_MASS));
                    for (int i = 0; i < 2 * k; ++i)
                        acc_c[i] = acc_c[i] + w * g[i];
                }
                for (int i = 0; i < 2 * n; ++i)
                    xout[i] = x[i] + h * vin_[i];
                for (int i = 0; i < 2 * n; ++i)
                    vout[i] = v[i] + h * (F[i] * R(INV_MASS));
                for (int i = 0; i < 2 * k; ++i)
                    cout[i] = c[i] + h * g[i];
            } else {  /* the last stage: y += dt * sum_s W[s] k_s */
                for (int i = 0; i < 2 * n; ++i)
                    x[i] = x[i] + R(DT) * (acx[i] + w * vin_[i]);
                for (int i = 0; i < 2 * n; ++i)
                    v[i] = v[i] + R(DT) * (acx[2 * n + i] + w * F[i] * R(INV_MASS));
                for (int i = 0; i < 2 * k; ++i)
                    c[i] += R(DT) * (acc_c[i] + w * g[i]);
                for (int i = 0; i < 4 * n; ++i)  /* [x | v] */
                    bad |= !(FABS(x[i]) <= REAL_MAX);
                for (int i = 0; i < 2 * k; ++i)
                    bad |= !(FABS(c[i]) <= REAL_MAX);
            }
        }
#endif
    }
    if (!bad && record_every > 0 && step % record_every == 0)
        record(rbuf + (step / record_every) * 2 * (n + k), x, c, n, k);
    com[4 * id + 2] = centre_x(x, n);
    com[4 * id + 3] = centre_x(x + n, n);
    status[2 * id + 0] = step;
    status[2 * id + 1] = bad;
}
