/* The VW-wide lane types and their element-wise helpers (kernels/lanes.h).
 * VW is a -D option: 4, 8 or 16.  Each helper is written per lane with
 * the scalar builtins, which LLVM's SLP vectoriser turns into one vector
 * instruction (vsqrtps/pd); the OpenCL vector builtins are calls on PoCL 3.0.
 * A lane of a vector is read as v[l] (Clang's subscript of vector types). */
#ifndef ANIMAT_VECTOR_H
#define ANIMAT_VECTOR_H

#include "common.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#ifdef USE_FP64
typedef CAT(double, VW) realv;
typedef CAT(long, VW) maskv;         /* what a comparison of realv gives */
#define AS_MASK(x) CAT(as_long, VW)(x)
#define AS_REAL(x) CAT(as_double, VW)(x)
#define SIGN_OFF 0x7fffffffffffffffL
#else
typedef CAT(float, VW) realv;
typedef CAT(int, VW) maskv;
#define AS_MASK(x) CAT(as_int, VW)(x)
#define AS_REAL(x) CAT(as_float, VW)(x)
#define SIGN_OFF 0x7fffffff
#endif
typedef realv realv_u __attribute__((aligned(sizeof(real))));   /* loads at any element */
typedef CAT(uchar, VW) ucharv;
typedef ucharv ucharv_u __attribute__((aligned(1)));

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
    realv r;
#define SQRT_LANE(l) r[l] = SQRT(x[l]);
    LANES_DO(SQRT_LANE)
#undef SQRT_LANE
    return r;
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
    int r = 1;
#define ALL_LANE(l) r &= m[l] != 0;
    LANES_DO(ALL_LANE)
#undef ALL_LANE
    return r;
}

#endif
