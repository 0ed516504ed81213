/* SPDX-License-Identifier: Apache-2.0 */
/*
 * ctl_float.h — float helpers of the control and firmware layers: finite
 * tests and |x| as bit tests or single instructions (no libm, no errno).
 *
 * Used by control/ (balance law, supervisor) and firmware/ (the step, the
 * parameter table). A maths header: it includes nothing of the project.
 * Pure functions, any float in; results as documented per function.
 */
#ifndef UPRIGHT_CTL_FLOAT_H
#define UPRIGHT_CTL_FLOAT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when x is neither NaN nor inf (bit test, no libm). */
static inline int ctl_finite(float x)
{
    union {
        float f;
        uint32_t u;
    } v;
    v.f = x;
    return (v.u & 0x7F800000u) != 0x7F800000u;
}

/* |x| (one vabs/andps instruction, never a libm call; NaN stays NaN). */
static inline float ctl_absf(float x)
{
    return __builtin_fabsf(x);
}

/* 1 when all five are finite: x * -0 is +-0 for a finite x and NaN for
 * NaN/inf, so the sum is +-0 exactly when every one is finite (one multiply-
 * add each, one branch, no libm; the build never contracts or
 * reassociates: -ffp-contract=off, no -ffast-math). Pad with 0 for fewer:
 * a padding term is 0 * -0 = -0, the additive identity, which the compiler
 * drops. */
static inline int ctl_all_finite5(float a, float b, float c, float d, float e)
{
    const float z = -0.0f;
    return a * z + b * z + c * z + d * z + e * z == 0.0f;
}

#ifdef __cplusplus
}
#endif
#endif
