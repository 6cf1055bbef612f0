/* Lane templating.  kernels/forces.cl, kernels/cpg.cl and kernels/unit.h are
 * written once over the macros below and included by kernels/swim.cl once per
 * layout:
 *
 *   LW == 1   one body per work-item: element i of an array is p[i], every
 *             value a real (the layout of animat_cl/swim/pack.py);
 *   LW == VW  VW bodies in the SIMD lanes of one work-item
 *             (animat_cl/swim/lanes.py): element i of lane l of a per-body
 *             array is p[i*VW + l] and a value is a vector of VW reals;
 *             - clone groups: the bodies have the same spring and ring tables,
 *               read once for all lanes (an index is an int);
 *             - padded groups (LANE_TABLES): each lane has its own tables,
 *               interleaved like the reals and padded to the group's largest
 *               counts (an index is an int vector, a load through it a
 *               gather; a spring slot a lane does not own is masked).
 *             A lane does exactly the operations, in the same order, that the
 *             one-body code does for its body (padding adds exact zeros:
 *             docs/performance.md, "Lane groups"), so every lane's result is
 *             bit for bit that body's result in the LW == 1 code.
 *
 * Vector loads go through pointer casts to under-aligned vector types: PoCL
 * 3.0 lowers vloadN/vstoreN and the vector sqrt to out-of-line calls, which
 * made a lane kernel 2-4x slower than the one-body code (docs/performance.md).
 */
#undef V
#undef VB
#undef LANE
#undef EL
#undef LD
#undef ST
#undef LDU8
#undef VSQRT
#undef VABS
#undef VCLIP
#undef ALL_BAD
#undef VI
#undef IX
#undef TX
#undef LDX
#undef MAX_LANE
#undef ADD_LIVE
#undef PICK
#undef SET_VI

/* Indices into the integer tables: one for all lanes, or one per lane. */
#if LW == 1 || !defined(LANE_TABLES)
#define VI int
#define IX(t, i) ((t)[i])
#define TX(i) (i)                    /* element offset -> int-table offset */
#define LDX(p, o) LD(p, o)           /* element o: the same for every lane */
#define MAX_LANE(x) (x)
#define ADD_LIVE(p, i, e, j, lim) ST(p, i, LD(p, i) + (e))
#define PICK(h, a, b) ((h) ? (a) : (b))
#define SET_VI(v, l, x) ((v) = (x))    /* lane l of an index */
#else
#define VI intv
#define IX(t, i) (*(global const intv_u *)((t) + (i) * VW))
#define TX(i) ((i) * VW)
#define LDX(p, o) gather(p, o)       /* element o[l] of lane l */
#define MAX_LANE(x) max_lane(x)
#define ADD_LIVE(p, i, e, j, lim) ST(p, i, INT_MASK((intv)(j) < (lim)) ? LD(p, i) + (e) : LD(p, i))
#define PICK(h, a, b) (INT_MASK((h) != 0) ? (a) : (b))
#define SET_VI(v, l, x) ((v)[l] = (x))
#endif

#if LW == 1
#define V real                       /* one lane's value */
#define VB int                       /* a lane mask: non-zero = true */
#define LANE(f) f##_one
#define EL(i) (i)                    /* element offset -> real offset */
#define LD(p, i) ((p)[i])
#define ST(p, i, v) ((p)[i] = (v))
#define LDU8(p, i) ((real)(p)[i])    /* a uchar link count as a real */
#define VSQRT(x) SQRT(x)
#define VABS(x) FABS(x)
#define VCLIP(x) clip1(x)
#define ALL_BAD(b) (b)
#else
#define V realv
#define VB maskv
#ifdef LANE_TABLES
#define LANE(f) f##_padded
#else
#define LANE(f) f##_lanes
#endif
#define EL(i) ((i) * VW)
#define LD(p, i) (*(global const realv_u *)((p) + (i) * VW))
#define ST(p, i, v) (*(global realv_u *)((p) + (i) * VW) = (v))
#define LDU8(p, i) __builtin_convertvector(*(global const ucharv_u *)((p) + (i) * VW), realv)
#define VSQRT(x) vsqrt(x)
#define VABS(x) vabs(x)
#define VCLIP(x) vclip1(x)
#define ALL_BAD(b) all_set(b)
#endif
