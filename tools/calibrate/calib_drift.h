/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_drift.h — fits the paper's gyro drift model, eq. 17,
 *     eps(t) = C1 (1 - exp(-t / T)) + C2,
 * to the block means of one gyro axis of a still recording (calib_lm.h).
 *
 * Input: blocks (e.g. 1 s) of the recording, each with the time interval
 * [a, b] it covers and the mean gyro y over it. The model of a block is the
 * mean of eq. 17 over [a, b] (closed form, exact for any block length):
 *     C1 (1 - T (e^(-a/T) - e^(-b/T)) / (b - a)) + C2.
 * t is the trace's time (0 = the trace's t_s = 0: power-on when the
 * recording starts there). Blocks are weighted by sqrt(samples / mean).
 *
 * Fit:
 *   1. Grid start: for 80 values of T, log-spaced over [tau_lo, tau_hi],
 *      C1 and C2 by linear least squares (the model is linear in them);
 *      the best T starts the LM. This avoids the T -> inf asymptote where
 *      a local optimiser from a poor start ends (test_lm's BoxBOD start 1).
 *   2. LM on (C1, C2, ln T): T > 0 by construction and the problem well
 *      scaled; bounds |C1|, |C2| <= c_max (the fusion's range),
 *      T in [tau_lo, tau_hi].
 *   3. 1-sigma from s^2 (J'J)^-1 (sigma_T = T sigma_lnT), multiplied by
 *      sqrt((1 + r1) / (1 - r1)) when the residuals' lag-1 autocorrelation
 *      r1 is positive (an AR(1) correction for noise that is not white at
 *      the block scale, e.g. bias instability: 1.00 +- 0.02 on white noise).
 *   4. The settling counts as identified when the LM converged, no
 *      parameter is at a bound (C1 or C2 at +-c_max means the two are not
 *      separable: the settling lies before the recording), sigma_T < T / 2
 *      and |C1| > 3 sigma_C1. Otherwise the model
 *      written ("use_*") is a constant: C1 = 0, C2 = the weighted mean,
 *      T = tau_default (the fusion's default 30000 s), with the reason.
 *
 * Units: rad/s, s. Memory: O(1) beyond the blocks (the LM accumulates).
 */
#ifndef UPRIGHT_CALIB_DRIFT_H
#define UPRIGHT_CALIB_DRIFT_H

#include <stddef.h>

typedef struct calib_block {
    double a, b; /* interval covered [s], b > a */
    double y;    /* mean of the axis over it [rad/s] */
    double n;    /* samples in the block (weight) */
} calib_block_t;

typedef struct calib_drift_opts {
    double tau_lo, tau_hi; /* bounds of T [s] */
    double tau_default;    /* T written for a constant model [s] */
    double c_max;          /* bound of |C1|, |C2| [rad/s] */
} calib_drift_opts_t;

typedef struct calib_drift_fit {
    /* eq. 17 as fitted */
    double c1, c2, tau;       /* rad/s, rad/s, s */
    double s_c1, s_c2, s_tau; /* 1-sigma (after the AR(1) factor) */
    double rms;               /* weighted residual rms of the block means [rad/s] */
    double ar1, inflate;      /* lag-1 autocorrelation of the residuals, sigma factor */
    int lm_status, iterations;
    int identified; /* 1: the settling is resolved; the model below is the fit */
    /* the model to use (the fit, or the constant model) */
    double use_c1, use_c2, use_tau;
    double use_s_c1, use_s_c2, use_s_tau; /* 0 for a parameter fixed by the constant model */
    double mean, s_mean;                  /* weighted mean of the blocks and its 1-sigma (AR(1)-corrected) */
    char why[200];                        /* "" or why the settling is not identified */
} calib_drift_fit_t;

void calib_drift_opts_default(calib_drift_opts_t *o, double duration_s);

/* Fits blk[0..n) (n >= 8, time order). 0, or -1 with a message in err
 * (too few blocks, a non-finite mean, the LM's own error). */
int calib_drift_fit(const calib_block_t *blk, size_t n, const calib_drift_opts_t *o, calib_drift_fit_t *out, char *err,
                    size_t err_len);

/* The block model: the mean of eq. 17 over [a, b]. */
double calib_drift_block_model(double c1, double c2, double tau, double a, double b);

#endif
