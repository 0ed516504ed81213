/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_math.h — single-precision elementary functions with the same bits on
 * every target.
 *
 * glibc's and newlib's atan2f/asinf/sinf differ by ulps, which would make the
 * host replay and the MCU image disagree. These versions use only + - * /
 * and sqrtf (IEEE-754 correctly rounded everywhere, a single instruction with
 * -fno-math-errno), so with -ffp-contract=off they are bit-identical on x86-64
 * and Cortex-M4F. Polynomials after Cephes (S. Moshier); accuracy is a few
 * ulp (max error measured against double libm in host_tests/fusion).
 *
 * Ranges: fusion_sinf/fusion_cosf accurate for |x| <= 8192 rad; fusion_asinf
 * clamps its argument to [-1, 1]; fusion_atan2f(0, 0) = 0. NaN in gives NaN
 * out (except atan2f(0,0)).
 */
#ifndef UPRIGHT_FUSION_MATH_H
#define UPRIGHT_FUSION_MATH_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FUSION_PI   3.14159265358979323846f
#define FUSION_PI_2 1.57079632679489661923f
#define FUSION_PI_4 0.785398163397448309616f
#define FUSION_DEG  (FUSION_PI / 180.0f)

/* Fully unrolls the small fixed-size loops of the hot path (GCC and clang)
 * unless the build optimises for size (-Os) or defines FUSION_NO_UNROLL; a
 * size build with GCC keeps them rolled (its -Os would unroll some). */
#if defined(__GNUC__) && !defined(__OPTIMIZE_SIZE__) && !defined(FUSION_NO_UNROLL)
#define FUSION_UNROLL _Pragma("GCC unroll 36")
#elif defined(__GNUC__) && !defined(__clang__)
#define FUSION_UNROLL _Pragma("GCC unroll 1")
#else
#define FUSION_UNROLL
#endif

/* Correctly rounded everywhere: one vsqrt.f32 / sqrtss with -fno-math-errno. */
static inline float fusion_sqrtf(float x)
{
    return __builtin_sqrtf(x);
}
float fusion_atanf(float x);
float fusion_atan2f(float y, float x);
float fusion_asinf(float x);
float fusion_sinf(float x);
float fusion_cosf(float x);
/* A duration t_s [s] counted in samples of rate_hz [Hz]: the whole number
 * nearest to t_s * rate_hz (halves up), for 0 <= t_s * rate_hz < 2^32 - 1. */
uint32_t fusion_count(float t_s, float rate_hz);
/* 1 when x is neither NaN nor infinite (x - x is 0 only for finite x). */
static inline int fusion_isfinitef(float x)
{
    return (x - x) == 0.0f;
}

#ifdef __cplusplus
}
#endif
#endif
