/* The fold check inside the swim: does a body's outer ring cross itself?
 * (docs/model.md, "Flat and folding bodies"; fitness.fold.)  Included by
 * kernels/swim.cl, not built on its own; reference: animat_cl/gait.py,
 * ring_crossings, of the frames Evaluator.simulate records.
 *
 * Built only with -DFOLD_CHECK (a device with fp64): the test is made in
 * double, on the positions as the host sees them (the float32 ones widened,
 * plus the body's centre that batch.pack subtracted), with every product and
 * difference rounded as numpy rounds it (FP_CONTRACT OFF), so it decides
 * exactly as ring_crossings does.  Segment r of the ring runs from ring cell
 * rc[r] to rn[r] = rc[r + 1 (mod b)]; two segments cross when each one's
 * ends lie strictly on opposite sides of the other's line, and segments that
 * share a cell are not compared.
 */
#ifndef ANIMAT_FOLD_CL
#define ANIMAT_FOLD_CL

#include "body.h"

#ifdef FOLD_CHECK
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double fold_t;   /* the type of the kernel's centre and fold-scratch arguments */

/* > 0: r left of p->q.  Reference: ring_crossings (its side). */
static double side(const double px, const double py, const double qx, const double qy,
                   const double rx, const double ry)
{
#pragma OPENCL FP_CONTRACT OFF
    return (qx - px) * (ry - py) - (qy - py) * (rx - px);
}

/* 1 when the ring of b entries (cells rc, next cells rn) crosses itself at
 * positions x = [px | py] of n cells (kernel numbering) about the centre
 * (centre[0], centre[1]); element i of x is x[i * stride + lane] (stride 1,
 * lane 0: one body per work-item; stride VW: lane `lane` of a lane group).  P = [X | Y], 2(b + 1) doubles of scratch: ring
 * point r and, at r = b, the first again, so that segment j is P[j] ->
 * P[j + 1] and the inner loop reads contiguously and vectorises (no early
 * exit: it ORs every pair in).  Not inlined, and given plain values rather
 * than the body_t: a call that takes the swim's body_t by address made the
 * whole swim 1.4x slower (the struct escapes, so its fields are reloaded in
 * every inner loop).  Reference: ring_crossings. */
__attribute__((noinline)) static int ring_crosses(const int b, const int n, global const int *restrict rc,
                                                  global const int *restrict rn, global const real *restrict x,
                                                  const int stride, const int lane,
                                                  global const fold_t *restrict centre, global fold_t *restrict P)
{
#pragma OPENCL FP_CONTRACT OFF
    if (b < 4)
        return 0;
    const double cx = centre[0], cy = centre[1];
    global double *restrict X = P, *restrict Y = P + b + 1;
    for (int r = 0; r < b; ++r) {
        X[r] = (double)x[rc[r] * stride + lane] + cx;
        Y[r] = (double)x[(n + rc[r]) * stride + lane] + cy;
    }
    X[b] = X[0];
    Y[b] = Y[0];
    int hit = 0;
    for (int i = 0; i + 2 < b && !hit; ++i) {
        const int a0 = rc[i], a1 = rn[i];
        const double ax = X[i], ay = Y[i], bx = X[i + 1], by = Y[i + 1];
        for (int j = i + 2; j < b; ++j) {
            const int c0 = rc[j], c1 = rn[j];
            const int share = (c0 == a0) | (c0 == a1) | (c1 == a0) | (c1 == a1);
            const double qx = X[j], qy = Y[j], sx = X[j + 1], sy = Y[j + 1];
            const int cross = (side(qx, qy, sx, sy, ax, ay) * side(qx, qy, sx, sy, bx, by) < 0.0)
                            & (side(ax, ay, bx, by, qx, qy) * side(ax, ay, bx, by, sx, sy) < 0.0);
            hit |= cross & !share;
        }
    }
    return hit;
}
#else
typedef real fold_t;     /* unused: the host passes fold_every = 0 */
#endif

#endif
