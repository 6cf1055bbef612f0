/* The VW-wide lane types and their element-wise helpers (kernels/lanes.h).
 * VW is a -D option: 4, 8 or 16.
 *
 * Two ways to the same values.  On PoCL (ANIMAT_BUILTIN_MATH) the OpenCL
 * vector builtins (vloadN, vstoreN, convert_*, sqrt, all) are out-of-line
 * calls, so loads go through pointer casts to under-aligned vector types,
 * link counts convert with __builtin_convertvector, and the square root is
 * taken lane by lane with the scalar builtin, which LLVM's SLP vectoriser
 * turns into one vsqrtps/pd; a lane is read as v[l] (Clang's subscript of
 * vector types).  Elsewhere the standard builtins, which any OpenCL C
 * compiler has.  Both round every lane as the scalar code does (sqrt and
 * the conversions are exact or correctly rounded either way). */
#ifndef ANIMAT_VECTOR_H
#define ANIMAT_VECTOR_H

#include "common.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#ifdef USE_FP64
typedef CAT(double, VW) realv;
typedef CAT(long, VW) maskv;         /* what a comparison of realv gives */
#define MASK_SCALAR long          /* a lane of maskv */
#define AS_MASK(x) CAT(as_long, VW)(x)
#define AS_REAL(x) CAT(as_double, VW)(x)
#define SIGN_OFF 0x7fffffffffffffffL
#else
typedef CAT(float, VW) realv;
typedef CAT(int, VW) maskv;
#define MASK_SCALAR int
#define AS_MASK(x) CAT(as_int, VW)(x)
#define AS_REAL(x) CAT(as_float, VW)(x)
#define SIGN_OFF 0x7fffffff
#endif
typedef CAT(uchar, VW) ucharv;
#ifdef ANIMAT_BUILTIN_MATH
typedef realv realv_u __attribute__((aligned(sizeof(real))));   /* loads at any element */
typedef ucharv ucharv_u __attribute__((aligned(1)));
#define VLOAD(p, i) (*(global const realv_u *)((p) + (i) * VW))
#define VSTORE(p, i, v) (*(global realv_u *)((p) + (i) * VW) = (v))
#define VLOAD_U8(p, i) __builtin_convertvector(*(global const ucharv_u *)((p) + (i) * VW), realv)
#define LANE_R(v, l) ((v)[l])
#define LANE_M(v, l) ((v)[l])
#else
#define VLOAD(p, i) CAT(vload, VW)(i, p)
#define VSTORE(p, i, v) CAT(vstore, VW)(v, i, p)
#ifdef USE_FP64
#define VLOAD_U8(p, i) CAT(convert_double, VW)(CAT(vload, VW)(i, p))
#else
#define VLOAD_U8(p, i) CAT(convert_float, VW)(CAT(vload, VW)(i, p))
#endif
/* A lane by a variable index, through a union (no vector subscripts in OpenCL C). */
typedef union { realv v; real s[VW]; } realv_lanes;
typedef union { maskv v; MASK_SCALAR s[VW]; } maskv_lanes;
inline real lane_r(const realv v, const int l) { realv_lanes u; u.v = v; return u.s[l]; }
inline int lane_m(const maskv v, const int l) { maskv_lanes u; u.v = v; return u.s[l] != 0; }
#define LANE_R(v, l) lane_r(v, l)
#define LANE_M(v, l) lane_m(v, l)
#endif

#if VW == 4
#define LANES_DO(F) F(0) F(1) F(2) F(3)
#elif VW == 8
#define LANES_DO(F) F(0) F(1) F(2) F(3) F(4) F(5) F(6) F(7)
#elif VW == 16
#define LANES_DO(F) F(0) F(1) F(2) F(3) F(4) F(5) F(6) F(7) F(8) F(9) F(10) F(11) F(12) F(13) F(14) F(15)
#else
#error "VW must be 4, 8 or 16"
#endif

inline realv vsqrt(const realv x)
{
#ifdef ANIMAT_BUILTIN_MATH
    realv r;
#define SQRT_LANE(l) r[l] = SQRT(x[l]);
    LANES_DO(SQRT_LANE)
#undef SQRT_LANE
    return r;
#else
    return sqrt(x);
#endif
}

/* |x| by clearing the sign bit: fabs's result for every input, -0 and NaN included. */
inline realv vabs(const realv x) { return AS_REAL(AS_MASK(x) & SIGN_OFF); }

/* clip1 (common.h) lane by lane: the same two comparisons and choices. */
inline realv vclip1(const realv x)
{
    const realv lo = (realv)(R(-1)), hi = (realv)(R(1));
    return x < lo ? lo : (x > hi ? hi : x);
}

/* 1 when every lane of the mask is set. */
inline int all_set(const maskv m)
{
#ifdef ANIMAT_BUILTIN_MATH
    int r = 1;
#define ALL_LANE(l) r &= m[l] != 0;
    LANES_DO(ALL_LANE)
#undef ALL_LANE
    return r;
#else
    return all(m);  /* a comparison's true lanes are all bits set */
#endif
}

#endif
