/* Lane templating.  kernels/forces.cl, kernels/cpg.cl and kernels/unit.h are
 * written once over the macros below and included twice by kernels/swim.cl:
 *
 *   LW == 1   one body per work-item: element i of an array is p[i], every
 *             value a real (the layout of animat_cl/swim/pack.py);
 *   LW == VW  VW bodies with the same spring and ring tables in the SIMD lanes
 *             of one work-item (animat_cl/swim/lanes.py): element i of lane l
 *             of a per-body array is p[i*VW + l], a value is a vector of VW
 *             reals, and the shared integer tables are read once for all
 *             lanes.  A lane does exactly the operations, in the same order,
 *             that the one-body code does for its body, so every lane's result
 *             is bit for bit that body's result in the LW == 1 code.
 *
 * Vector loads and the lane helpers: kernels/vector.h (PoCL 3.0 lowers
 * vloadN/vstoreN and the vector sqrt to out-of-line calls, which made a lane
 * kernel 2-4x slower than the one-body code; docs/performance.md).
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
#undef LANE_OF
#undef MASK_OF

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
#define LANE_OF(v, l) (v)            /* lane l of a value */
#define MASK_OF(v, l) (v)            /* lane l of a mask */
#else
#define V realv
#define VB maskv
#define LANE(f) f##_lanes
#define EL(i) ((i) * VW)
#define LD(p, i) VLOAD(p, i)
#define ST(p, i, v) VSTORE(p, i, v)
#define LDU8(p, i) VLOAD_U8(p, i)
#define VSQRT(x) vsqrt(x)
#define VABS(x) vabs(x)
#define VCLIP(x) vclip1(x)
#define ALL_BAD(b) all_set(b)
#define LANE_OF(v, l) LANE_R(v, l)
#define MASK_OF(v, l) LANE_M(v, l)
#endif
