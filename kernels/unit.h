/* The whole swim of one unit: one body (LW == 1) or a lane group of VW bodies
 * (LW == VW), t_sim / dt steps of the integrator, stopped at the first
 * non-finite state (a lane group stops when all its lanes have; a lane that
 * went non-finite before is neither recorded nor fold-checked again, as the
 * one-body code, which stops there).  Included by kernels/swim.cl once per
 * lane width (kernels/lanes.h); the layouts are swim.cl's header.
 * Reference: swim, step (animat_cl/swim/reference.py). */

/* Mean of n coordinates: the centre of mass (Eq. 17 read as such).  Reference: swim (its com0). */
static V LANE(centre_x)(global const real *restrict px, int n)
{
    V acc = R(0);
    for (int i = 0; i < n; ++i)
        acc += LD(px, i);
    return acc / (real)n;
}

/* One recorded frame [px | py | u | v] of lane `lane`.  Reference: swim (its records). */
static void LANE(record)(global real *restrict rec, global const real *restrict x, global const real *restrict c,
                         int n, int k, int lane)
{
    for (int i = 0; i < 2 * n; ++i)
        rec[i] = x[EL(i) + lane];
    for (int i = 0; i < 2 * k; ++i)
        rec[2 * n + i] = c[EL(i) + lane];
}

static void LANE(swim_unit)(const int id, const int n_steps, const int record_every, SWIM_PARAMS)
{
    /* The shared tables and the blocks of the per-body arrays start at the
     * unit's first body: a lane group's bodies are consecutive in the batch. */
    global const int *m = meta + id * META_LEN;
    const int co = m[M_CELL_OFF], ko = m[M_CPG_OFF], mo = m[M_MAT_OFF];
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
    B.rc = rc + m[M_RING_OFF];
    B.rp = rp + m[M_RING_OFF];
    B.rn = rn + m[M_RING_OFF];
    B.rh = rh + m[M_RING_OFF];
    B.deg = deg + ko;
    B.mcnt = mcnt + mo;
    B.mcos = mcos + mo;
    B.msin = msin + mo;
    B.real_matrix = real_matrix;
    B.f = fscr + 2 * m[M_FS_OFF];
    B.y = yscr + 2 * ko + id;
    ST(B.f, B.m - 1, R(0));       /* the in-table's padding entry */
    ST(B.f, 2 * B.m - 1, R(0));
#if defined(BENCH_NO_SPRINGS) || defined(BENCH_NO_DRAG)
    for (int i = 0; i < 2 * B.m; ++i)  /* the switched-off term's entries stay zero */
        ST(B.f, i, R(0));
#endif
    const int n = B.n, k = B.k;

    global real *restrict x = state + 4 * co;  /* [px | py] */
    global real *restrict v = x + EL(2 * n);   /* [vx | vy] */
    global real *restrict c = cpg + 2 * ko;    /* [u | v] */
    global real *restrict F = cscr + CELL_W * co;
    global real *restrict g = gscr + CPG_W * ko;
    ST(B.y, 2 * k, R(-1));

    {
        const V cx = LANE(centre_x)(x, n), cy = LANE(centre_x)(x + EL(n), n);
        for (int l = 0; l < LW; ++l) {
            com[4 * (id + l) + 0] = LANE_OF(cx, l);
            com[4 * (id + l) + 1] = LANE_OF(cy, l);
        }
    }
    VB bad = 0;
    int step = 0;
    /* Per lane: the step count it stopped at (-1: still going), the frame of
     * its first fold (-1: none) and the next step whose frame the fold check
     * tests (-1: none, after the first crossing or without the check). */
    int stop[LW], fold_at[LW], fold_next[LW];
    for (int l = 0; l < LW; ++l) {
        stop[l] = -1;
        fold_at[l] = -1;
        fold_next[l] = fold_every > 0 ? 0 : -1;
    }
    /* A macro, not a function taking &B: B must not escape (fold.cl, ring_crosses). */
#ifdef FOLD_CHECK
#define CHECK_FOLD(l)                                                                               \
    if (step == fold_next[l]) {                                                                     \
        const int crossed = ring_crosses(B.b, n, B.rc, B.rn, x, LW, l, centre + 2 * (id + l),       \
                                         pscr + 2 * (meta[(id + l) * META_LEN + M_RING_OFF] + id + l)); \
        fold_next[l] = crossed ? -1 : step + fold_every;                                            \
        fold_at[l] = crossed ? step / fold_every : -1;                                              \
    }
#else
#define CHECK_FOLD(l)
#endif
#define REC(l) (rec + meta[(id + l) * META_LEN + M_REC_OFF] + (step / record_every) * 2 * (n + k))
    for (; step < n_steps && !ALL_BAD(bad); ++step) {
        for (int l = 0; l < LW; ++l) {
            if (MASK_OF(bad, l))
                continue;
            if (record_every > 0 && step % record_every == 0)
                LANE(record)(REC(l), x, c, n, k, l);
            CHECK_FOLD(l)
        }
#ifdef INTEGRATOR_EULER
        /* Semi-implicit Euler, in the order fixed by docs/model.md, "Integrators". */
        LANE(muscle_inputs)(&B, c);
        LANE(forces)(&B, x, v, F);
        LANE(cpg_rhs)(&B, c, g);
        for (int i = 0; i < 2 * n; ++i) {
            const V vi = LD(v, i) + R(DT) * LD(F, i) * R(INV_MASS);
            const V xi = LD(x, i) + R(DT) * vi;
            ST(v, i, vi);
            ST(x, i, xi);
            bad |= !(VABS(xi) <= REAL_MAX) | !(VABS(vi) <= REAL_MAX);
        }
        for (int i = 0; i < 2 * k; ++i) {
            ST(c, i, LD(c, i) + R(DT) * LD(g, i));
            bad |= !(VABS(LD(c, i)) <= REAL_MAX);
        }
#else
        /* Explicit Runge-Kutta whose stage s+1 is evaluated at y + A[s+1] dt k_s
         * (midpoint, classic RK4); y += dt * sum_s W[s] k_s.  Stage states
         * ping-pong between two buffers so no loop reads what it writes.
         * One call site of forces() for all stages: a version with the two
         * midpoint stages written out was 1.6x slower on PoCL 3.0. */
        const real A[4] = {R(0), R(RK_A1), R(RK_A2), R(RK_A3)};
        const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B2), R(RK_B3)};
        global real *restrict acx = F + EL(2 * n);   /* running sum of W k: [x | v] */
        global real *restrict acc_c = g + EL(2 * k);
        for (int st = 0; st < N_STAGES; ++st) {
            global const real *restrict xin = st == 0 ? x : acx + EL(4 * n * (2 - (st & 1)));
            global const real *restrict vin = xin + EL(2 * n);
            global const real *restrict cin = st == 0 ? c : acc_c + EL(2 * k * (2 - (st & 1)));
            global real *restrict xout = acx + EL(4 * n * (1 + (st & 1)));
            global real *restrict vout = xout + EL(2 * n);
            global real *restrict cout = acc_c + EL(2 * k * (1 + (st & 1)));
            LANE(muscle_inputs)(&B, cin);
            LANE(forces)(&B, xin, vin, F);
            LANE(cpg_rhs)(&B, cin, g);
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
                        ST(acx, i, R(0) + w * LD(vin_, i));
                    for (int i = 0; i < 2 * n; ++i)
                        ST(acx, 2 * n + i, R(0) + w * (LD(F, i) * R(INV_MASS)));
                    for (int i = 0; i < 2 * k; ++i)
                        ST(acc_c, i, R(0) + w * LD(g, i));
                } else {
                    for (int i = 0; i < 2 * n; ++i)
                        ST(acx, i, LD(acx, i) + w * LD(vin_, i));
                    for (int i = 0; i < 2 * n; ++i)
                        ST(acx, 2 * n + i, LD(acx, 2 * n + i) + w * (LD(F, i) * R(INV_MASS)));
                    for (int i = 0; i < 2 * k; ++i)
                        ST(acc_c, i, LD(acc_c, i) + w * LD(g, i));
                }
                for (int i = 0; i < 2 * n; ++i)
                    ST(xout, i, LD(x, i) + h * LD(vin_, i));
                for (int i = 0; i < 2 * n; ++i)
                    ST(vout, i, LD(v, i) + h * (LD(F, i) * R(INV_MASS)));
                for (int i = 0; i < 2 * k; ++i)
                    ST(cout, i, LD(c, i) + h * LD(g, i));
            } else {  /* the last stage: y += dt * sum_s W[s] k_s */
                for (int i = 0; i < 2 * n; ++i)
                    ST(x, i, LD(x, i) + R(DT) * (LD(acx, i) + w * LD(vin_, i)));
                for (int i = 0; i < 2 * n; ++i)
                    ST(v, i, LD(v, i) + R(DT) * (LD(acx, 2 * n + i) + w * LD(F, i) * R(INV_MASS)));
                for (int i = 0; i < 2 * k; ++i)
                    ST(c, i, LD(c, i) + R(DT) * (LD(acc_c, i) + w * LD(g, i)));
                for (int i = 0; i < 4 * n; ++i)  /* [x | v] */
                    bad |= !(VABS(LD(x, i)) <= REAL_MAX);
                for (int i = 0; i < 2 * k; ++i)
                    bad |= !(VABS(LD(c, i)) <= REAL_MAX);
            }
        }
#endif
        for (int l = 0; l < LW; ++l)
            if (MASK_OF(bad, l) && stop[l] < 0)
                stop[l] = step + 1;
    }
    const V cx = LANE(centre_x)(x, n), cy = LANE(centre_x)(x + EL(n), n);
    for (int l = 0; l < LW; ++l) {
        if (!MASK_OF(bad, l)) {
            if (record_every > 0 && step % record_every == 0)
                LANE(record)(REC(l), x, c, n, k, l);
            CHECK_FOLD(l)
        }
        com[4 * (id + l) + 2] = LANE_OF(cx, l);
        com[4 * (id + l) + 3] = LANE_OF(cy, l);
        status[2 * (id + l) + 0] = stop[l] < 0 ? step : stop[l];
        status[2 * (id + l) + 1] = MASK_OF(bad, l) != 0;
        fold[id + l] = fold_at[l];
    }
#undef CHECK_FOLD
#undef REC
}
