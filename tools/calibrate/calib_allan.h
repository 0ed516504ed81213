/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_allan.h — overlapping Allan deviation of a uniformly sampled rate
 * signal, and the two figures a gyro datasheet states.
 *
 *   sigma^2(tau) = 1 / (2 tau^2 (N - 2m)) sum_k (th[k+2m] - 2 th[k+m] + th[k])^2
 *   with th the integrated rate (angle), tau = m tau0, m = 1, 2, 4, ...
 *   (octave spacing) up to (N - 1) / 2.
 *
 * Angle random walk N [rad/s/sqrt(Hz) = rad/sqrt(s)]: the value at tau = 1 s
 * of the slope -1/2 line through the curve where it has that slope: the
 * points with tau <= 10 s whose log-log slope to the next point is within
 * -0.5 +- 0.15, N = their geometric mean of sigma(tau) sqrt(tau) (if none,
 * sigma(tau) sqrt(tau) at the point nearest 1 s; arw_fallback = 1).
 * For white noise of per-sample sigma s at rate fs, N = s / sqrt(fs).
 *
 * Bias instability B [rad/s]: the minimum of the curve / 0.664 (the flicker
 * floor's factor, IEEE Std 952), over the points with at least 9 cluster
 * lengths in the record (tau <= T_rec / 9: better than ~25 % confidence).
 * bi_at_end = 1 when that minimum is the last such point: the curve is still
 * falling, B is only an upper bound.
 *
 * Memory: one double per sample (the angle), allocated and freed inside.
 */
#ifndef UPRIGHT_CALIB_ALLAN_H
#define UPRIGHT_CALIB_ALLAN_H

#include <stddef.h>

#define CALIB_ALLAN_MAX 48

typedef struct calib_allan {
    int n;                        /* points */
    double tau[CALIB_ALLAN_MAX];  /* s */
    double adev[CALIB_ALLAN_MAX]; /* rad/s */
    double arw;                   /* rad/s/sqrt(Hz) */
    int arw_points, arw_fallback;
    double bias_inst, bi_tau; /* rad/s, s */
    int bi_at_end;
} calib_allan_t;

/* x[0..n) sampled every tau0 seconds (stride: floats between samples, e.g.
 * 3 for one axis of an xyz array). 0, or -1 (n < 16, tau0 <= 0, no memory,
 * a non-finite sample). */
int calib_allan(const float *x, size_t n, size_t stride, double tau0, calib_allan_t *out);

#endif
