/* SPDX-License-Identifier: Apache-2.0 */
/* fusion_math.c — portable single-precision elementary functions (see header). */
#include "fusion_math.h"

/* atan2 in one pass: the octant by |y| <= |x| (or the swapped ratio), atan
 * of the ratio t in [0, 1] by the Cephes reduction at tan(pi/8) and its odd
 * polynomial, then the octant's symmetries. NaN in gives NaN out (no
 * comparison holds for NaN); atan2(+-0, +-0) = 0. */
float fusion_atan2f(float y, float x)
{
    float ax = __builtin_fabsf(x), ay = __builtin_fabsf(y);
    int swap = ay > ax;
    float n = swap ? ax : ay, d = swap ? ay : ax;
    if (d == 0.0f) return n == n ? 0.0f : n; /* both zero, or y NaN with x zero */
    float t = n / d, base = 0.0f;            /* t in [0, 1], or NaN */
    if (t > 0.4142135623730950f) {           /* tan(pi/8) */
        base = FUSION_PI_4;
        t = (t - 1.0f) / (t + 1.0f);
    }
    float z = t * t;
    float r =
        base +
        ((((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f) * z * t + t);
    if (swap) r = FUSION_PI_2 - r;
    if (x < 0.0f) r = FUSION_PI - r;
    return y < 0.0f ? -r : r;
}

float fusion_atanf(float x)
{
    return fusion_atan2f(x, 1.0f);
}

float fusion_asinf(float x)
{
    if (!(x == x)) return x;
    float s = 1.0f;
    if (x < 0.0f) {
        s = -1.0f;
        x = -x;
    }
    if (x > 1.0f) x = 1.0f;
    float z, r, flag = 0.0f;
    if (x > 0.5f) {
        z = 0.5f * (1.0f - x);
        x = fusion_sqrtf(z);
        flag = 1.0f;
    } else {
        z = x * x;
    }
    r = ((((4.2163199048e-2f * z + 2.4181311049e-2f) * z + 4.5470025998e-2f) * z + 7.4953002686e-2f) * z +
         1.6666752422e-1f) *
            z * x +
        x;
    if (flag != 0.0f) {
        r = FUSION_PI_2 - (r + r);
    }
    return s * r;
}

/* Cephes sinf/cosf: reduce by pi/4 in three parts, then the polynomials. */
static float sincos_reduce(float x, int *octant)
{
    int j = (int)(x * 1.27323954473516f); /* 4/pi */
    if (j & 1) j++;
    float y = (float)j;
    *octant = j & 7;
    return ((x - y * 0.78515625f) - y * 2.4187564849853515625e-4f) - y * 3.77489497744594108e-8f;
}

static float sin_poly(float x)
{
    float z = x * x;
    return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * x + x;
}

static float cos_poly(float x)
{
    float z = x * x;
    return ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z - 0.5f * z + 1.0f;
}

float fusion_sinf(float x)
{
    float sign = 1.0f;
    if (x < 0.0f) {
        x = -x;
        sign = -1.0f;
    }
    int j;
    float r = sincos_reduce(x, &j);
    if (j > 3) {
        sign = -sign;
        j -= 4;
    }
    float v = (j == 2) ? cos_poly(r) : sin_poly(r);
    return sign * v;
}

float fusion_cosf(float x)
{
    if (x < 0.0f) x = -x;
    int j;
    float r = sincos_reduce(x, &j);
    float sign = 1.0f;
    if (j > 3) {
        j -= 4;
        sign = -sign;
    }
    if (j > 1) sign = -sign;
    float v = (j == 2) ? sin_poly(r) : cos_poly(r);
    return sign * v;
}

uint32_t fusion_count(float t_s, float rate_hz)
{
    return (uint32_t)(t_s * rate_hz + 0.5f);
}
