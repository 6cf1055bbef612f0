/* The swim of a whole batch of bodies in one launch, the whole time loop
 * inside each work-item (docs/model.md, "The swim"; paper Eqs. 1-2 and
 * 10-16).  A work-item swims one unit (units[2u], units[2u + 1]: its first
 * body and its lanes): one body, or, built with -DVW, a lane group of VW
 * consecutive bodies with the same spring and ring tables in the SIMD lanes
 * of one work-item (kernels/lanes.h, animat_cl/swim/lanes.py).  The numpy
 * reference of every device function is named beside it
 * (animat_cl/swim/reference.py); tests/swim/test_kernel_vs_reference.py holds
 * the two together.
 *
 * Arguments: in the order of animat_cl/swim/evaluator.py's KERNEL_ARGS (a test
 * compares that table with this kernel's argument names).
 *
 * Per-body layout (offsets from meta, animat_cl/swim/pack.py; n cells, b ring
 * entries, k CPGs, Do spring slots, Di in-table depth of the body).  In a lane
 * group each per-body real array below (and mcnt) is its bodies' blocks
 * interleaved, element i of lane l at block[i*VW + l]; the integer tables are
 * the first body's, and rec, centre, pscr and the outputs stay per body:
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
 *   pscr    fold-check scratch, 2(b + 1) fold_t at 2*(ring_off + body)
 *   fold    per body: the first frame (every fold_every steps, as rec) in
 *           which the outer ring crosses itself, -1 if none; fold_every 0:
 *           not checked (fold.cl)
 *
 * Model constants arrive as -D options (animat_cl/swim/evaluator.py), so the
 * compiler folds them.  Every loop over cells, springs or ring entries reads
 * through restrict pointers and writes only its own index, so it vectorises.
 */
#include "common.h"
#include "body.h"
#include "fold.cl"     /* ring_crosses (with -DFOLD_CHECK) */

/* The arguments a unit's swim shares with the kernel (after n_steps and
 * record_every), as declared; UNIT_ARGS passes them on. */
#define SWIM_PARAMS                                                                                 \
    global const int *restrict meta, global real *restrict state, global real *restrict cpg,        \
    global const int *restrict partner, global const int *restrict src,                             \
    global const real *restrict L0, global const int *restrict out_len,                             \
    global const int *restrict in_idx, global const int *restrict rc, global const int *restrict rp, \
    global const int *restrict rn, global const int *restrict rh, global const real *restrict deg,   \
    global const uchar *restrict mcnt, global const real *restrict mcos,                            \
    global const real *restrict msin, const int real_matrix, global real *restrict fscr,             \
    global real *restrict cscr, global real *restrict gscr, global real *restrict yscr,              \
    global real *restrict com, global int *restrict status, global real *restrict rec,               \
    const int fold_every, global const fold_t *restrict centre, global fold_t *restrict pscr,        \
    global int *restrict fold

/* One body per work-item. */
#define LW 1
#include "lanes.h"
#include "forces.cl"   /* muscle_inputs, forces */
#include "cpg.cl"      /* cpg_rhs */
#include "unit.h"      /* swim_unit */
#undef LW

#ifdef VW
/* VW bodies per work-item, in the lanes of vector types. */
#include "vector.h"
#define LW VW
#include "lanes.h"
#include "forces.cl"
#include "cpg.cl"
#include "unit.h"
#undef LW
#endif

#define UNIT_ARGS n_steps, record_every, meta, state, cpg, partner, src, L0, out_len, in_idx, rc, rp, rn, rh, \
                  deg, mcnt, mcos, msin, real_matrix, fscr, cscr, gscr, yscr, com, status, rec, fold_every,   \
                  centre, pscr, fold

__kernel void swim(const int n_units, const int n_steps, const int record_every,
                   global const int *restrict units, SWIM_PARAMS)
{
    const int u = get_global_id(0);
    if (u >= n_units)
        return;
    const int id = units[2 * u];
#ifdef VW
    if (units[2 * u + 1] > 1) {
        swim_unit_lanes(id, UNIT_ARGS);
        return;
    }
#endif
    swim_unit_one(id, UNIT_ARGS);
}
