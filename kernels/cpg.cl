/* The central pattern generators of one body: coupled Hopf oscillators
 * (paper Eqs. 1-2; docs/model.md, "CPGs").  Included by kernels/swim.cl once
 * per lane width (kernels/lanes.h), not built on its own; reference in
 * animat_cl/swim/reference.py (cpg_rhs). */

#include "body.h"

/* Right side of Eq. (1) for c = [u | v]; g = [du | dv].  All rho_i are equal,
 * so rho_i / rho_j = 1, and the coupling is
 *   -k (|N_i| x_i - sum_{j in N_i} R(phi_ij) x_j),
 * summed sender by sender (column j of a dense k x k matrix), eight senders per
 * pass (then four, then one), so each inner loop runs over receivers i
 * contiguously, vectorises and reads and writes the sums once per eight
 * columns.  Without phase delays the
 * matrix holds link counts as uchar (R = identity): an eighth of the memory
 * traffic of a double matrix.  Reference: cpg_rhs. */
static void LANE(cpg_rhs)(const body_t *B, global const real *restrict c, global real *restrict g)
{
    const int k = B->k;
    global real *restrict gu = g, *restrict gv = g + EL(k);
    for (int i = 0; i < k; ++i) {
        const V u = LD(c, i), v = LD(c, k + i);
        const V q = R(LAM_RHO2) * (u * u + v * v - R(RHO2_SIGMA));      /* Eq. (2) */
#ifdef BENCH_NO_COUPLING
        ST(gu, i, -q * u - R(OMEGA) * v);  /* uncoupled: the oscillators stay on their limit cycle */
        ST(gv, i, R(OMEGA) * u - q * v);
    }
    if (k >= 0)
        return;
#else
        ST(gu, i, -q * u - R(OMEGA) * v - R(CPG_K) * LD(B->deg, i) * u);
        ST(gv, i, R(OMEGA) * u - q * v - R(CPG_K) * LD(B->deg, i) * v);
    }
#endif
    int j = 0;
    if (!B->real_matrix) {
        /* Eight senders per pass: two four-sender sums added to g in
         * turn, bit for bit two four-sender passes with half their loads
         * and stores of gu and gv (3 % of the swim on CPG-rich bodies). */
        for (; j + 8 <= k; j += 8) {
            global const uchar *restrict a0 = B->mcnt + EL(j * k), *restrict a1 = a0 + EL(k);
            global const uchar *restrict a2 = a1 + EL(k), *restrict a3 = a2 + EL(k);
            global const uchar *restrict a4 = a3 + EL(k), *restrict a5 = a4 + EL(k);
            global const uchar *restrict a6 = a5 + EL(k), *restrict a7 = a6 + EL(k);
            const V u0 = R(CPG_K) * LD(c, j), u1 = R(CPG_K) * LD(c, j + 1);
            const V u2 = R(CPG_K) * LD(c, j + 2), u3 = R(CPG_K) * LD(c, j + 3);
            const V u4 = R(CPG_K) * LD(c, j + 4), u5 = R(CPG_K) * LD(c, j + 5);
            const V u6 = R(CPG_K) * LD(c, j + 6), u7 = R(CPG_K) * LD(c, j + 7);
            const V v0 = R(CPG_K) * LD(c, k + j), v1 = R(CPG_K) * LD(c, k + j + 1);
            const V v2 = R(CPG_K) * LD(c, k + j + 2), v3 = R(CPG_K) * LD(c, k + j + 3);
            const V v4 = R(CPG_K) * LD(c, k + j + 4), v5 = R(CPG_K) * LD(c, k + j + 5);
            const V v6 = R(CPG_K) * LD(c, k + j + 6), v7 = R(CPG_K) * LD(c, k + j + 7);
            for (int i = 0; i < k; ++i) {
                const V w0 = LDU8(a0, i), w1 = LDU8(a1, i), w2 = LDU8(a2, i), w3 = LDU8(a3, i);
                const V w4 = LDU8(a4, i), w5 = LDU8(a5, i), w6 = LDU8(a6, i), w7 = LDU8(a7, i);
                const V pu = (w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3);
                const V qu = (w4 * u4 + w5 * u5) + (w6 * u6 + w7 * u7);
                const V pv = (w0 * v0 + w1 * v1) + (w2 * v2 + w3 * v3);
                const V qv = (w4 * v4 + w5 * v5) + (w6 * v6 + w7 * v7);
                ST(gu, i, (LD(gu, i) + pu) + qu);
                ST(gv, i, (LD(gv, i) + pv) + qv);
            }
        }
        for (; j + 4 <= k; j += 4) {
            global const uchar *restrict a0 = B->mcnt + EL(j * k), *restrict a1 = a0 + EL(k);
            global const uchar *restrict a2 = a1 + EL(k), *restrict a3 = a2 + EL(k);
            const V u0 = R(CPG_K) * LD(c, j), u1 = R(CPG_K) * LD(c, j + 1);
            const V u2 = R(CPG_K) * LD(c, j + 2), u3 = R(CPG_K) * LD(c, j + 3);
            const V v0 = R(CPG_K) * LD(c, k + j), v1 = R(CPG_K) * LD(c, k + j + 1);
            const V v2 = R(CPG_K) * LD(c, k + j + 2), v3 = R(CPG_K) * LD(c, k + j + 3);
            for (int i = 0; i < k; ++i) {
                const V w0 = LDU8(a0, i), w1 = LDU8(a1, i), w2 = LDU8(a2, i), w3 = LDU8(a3, i);
                ST(gu, i, LD(gu, i) + ((w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3)));
                ST(gv, i, LD(gv, i) + ((w0 * v0 + w1 * v1) + (w2 * v2 + w3 * v3)));
            }
        }
        for (; j < k; ++j) {
            global const uchar *restrict a0 = B->mcnt + EL(j * k);
            const V u0 = R(CPG_K) * LD(c, j), v0 = R(CPG_K) * LD(c, k + j);
            for (int i = 0; i < k; ++i) {
                const V w0 = LDU8(a0, i);
                ST(gu, i, LD(gu, i) + w0 * u0);
                ST(gv, i, LD(gv, i) + w0 * v0);
            }
        }
        return;
    }
    for (; j + 4 <= k; j += 4) {
        global const real *restrict m0 = B->mcos + EL(j * k), *restrict m1 = m0 + EL(k);
        global const real *restrict m2 = m1 + EL(k), *restrict m3 = m2 + EL(k);
        global const real *restrict s0 = B->msin + EL(j * k), *restrict s1 = s0 + EL(k);
        global const real *restrict s2 = s1 + EL(k), *restrict s3 = s2 + EL(k);
        const V u0 = R(CPG_K) * LD(c, j), u1 = R(CPG_K) * LD(c, j + 1);
        const V u2 = R(CPG_K) * LD(c, j + 2), u3 = R(CPG_K) * LD(c, j + 3);
        const V v0 = R(CPG_K) * LD(c, k + j), v1 = R(CPG_K) * LD(c, k + j + 1);
        const V v2 = R(CPG_K) * LD(c, k + j + 2), v3 = R(CPG_K) * LD(c, k + j + 3);
        for (int i = 0; i < k; ++i) {
            ST(gu, i, LD(gu, i) + ((LD(m0, i) * u0 - LD(s0, i) * v0) + (LD(m1, i) * u1 - LD(s1, i) * v1)
                                 + (LD(m2, i) * u2 - LD(s2, i) * v2) + (LD(m3, i) * u3 - LD(s3, i) * v3)));
            ST(gv, i, LD(gv, i) + ((LD(s0, i) * u0 + LD(m0, i) * v0) + (LD(s1, i) * u1 + LD(m1, i) * v1)
                                 + (LD(s2, i) * u2 + LD(m2, i) * v2) + (LD(s3, i) * u3 + LD(m3, i) * v3)));
        }
    }
    for (; j < k; ++j) {
        global const real *restrict mc = B->mcos + EL(j * k), *restrict ms = B->msin + EL(j * k);
        const V ku = R(CPG_K) * LD(c, j), kv = R(CPG_K) * LD(c, k + j);
        for (int i = 0; i < k; ++i) {
            ST(gu, i, LD(gu, i) + (LD(mc, i) * ku - LD(ms, i) * kv));
            ST(gv, i, LD(gv, i) + (LD(ms, i) * ku + LD(mc, i) * kv));
        }
    }
}
