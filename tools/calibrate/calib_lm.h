/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_lm.h — a small Levenberg–Marquardt least-squares solver for the
 * calibration fits (drift model eq. 17, accelerometer, magnetometer).
 *
 * Why our own: the problems have 3 to 9 parameters and up to a few
 * thousand residuals; this is ~350 lines with no dependency, its memory is
 * bounded by the parameter count (the normal equations are accumulated
 * residual by residual: no N x P Jacobian is stored), and every choice
 * (scaling, bounds, stopping, the uncertainty) is visible here. A Debian
 * library (GSL's multifit_nlinear, MINPACK, Ceres) would do the same at the
 * cost of a dependency for every user of the tool and a foreign API for
 * the bounds.
 *
 * Problem: minimise F(p) = sum_i r_i(p)^2 over p (np <= CALIB_LM_MAX_P)
 * with box bounds lo <= p <= hi (per parameter, +-INFINITY for none). The
 * callback returns r_i and its gradient dr_i/dp.
 *
 * Method (Marquardt 1963, damping update of Nielsen 1999, as in Madsen,
 * Nielsen, Tingleff, "Methods for non-linear least squares problems"):
 *   - step h from (J'J + mu D^2) h = -J'r, D^2 = the largest diag(J'J)
 *     seen so far (scale invariance: a badly scaled problem behaves as a
 *     well scaled one), solved by Cholesky;
 *   - gain ratio rho = actual / predicted reduction: rho > 0 accepts the
 *     step and mu *= max(1/3, 1 - (2 rho - 1)^3); otherwise mu *= nu,
 *     nu *= 2;
 *   - bounds by projection with an active set: a parameter at a bound whose
 *     gradient points outward is held for that step, the others solve the
 *     reduced system, and the trial point is clamped to the box;
 *   - stops when (CALIB_LM_OK_*) the scaled gradient
 *     max |J_k'r| / (|J_k| |r|) <= gtol, the scaled step |D h| <= xtol
 *     (|D p| + xtol), the relative reduction of F and its prediction are
 *     <= ftol, or F = 0; else after max_iter iterations (CALIB_LM_MAXITER,
 *     the last point returned).
 *   - A non-finite residual or gradient at the start point is an error
 *     (CALIB_LM_E_NONFINITE, naming the residual); at a trial point it
 *     rejects the step (the model left its domain), 30 in a row are the
 *     same error.
 * Uncertainty: cov = s^2 (J'J)^-1 at the solution with s^2 = F / (n - np)
 * (the free parameters only: one held at a bound gets sigma 0 and
 * at_bound = 1); sigma = sqrt(diag(cov)). This is the usual 1-sigma of
 * least squares for independent residuals of equal variance; NIST's
 * certified standard deviations are computed the same way.
 */
#ifndef UPRIGHT_CALIB_LM_H
#define UPRIGHT_CALIB_LM_H

#include <stddef.h>

#define CALIB_LM_MAX_P 12

/* Residual i at parameters p: *r and grad[0..np) = dr/dp. 0, or non-zero to abort. */
typedef int (*calib_lm_residual_fn)(void *ctx, const double *p, size_t i, double *r, double *grad);

typedef struct calib_lm_problem {
    int np;   /* 1..CALIB_LM_MAX_P */
    size_t n; /* residuals, >= np */
    calib_lm_residual_fn f;
    void *ctx;
    const double *lo, *hi; /* bounds, or NULL for none */
} calib_lm_problem_t;

typedef struct calib_lm_options {
    int max_iter; /* default 200 */
    double ftol;  /* default 1e-15 */
    double xtol;  /* default 1e-10 */
    double gtol;  /* default 1e-10 */
    double mu0;   /* initial damping relative to max diag(J'J), default 1e-3 */
} calib_lm_options_t;

#define CALIB_LM_OK_G        1 /* scaled gradient below gtol */
#define CALIB_LM_OK_X        2 /* step below xtol */
#define CALIB_LM_OK_F        3 /* relative reduction below ftol */
#define CALIB_LM_OK_ZERO     4 /* zero residual */
#define CALIB_LM_MAXITER     0 /* not converged within max_iter */
#define CALIB_LM_E_ARGS      (-1)
#define CALIB_LM_E_NONFINITE (-2)
#define CALIB_LM_E_CALLBACK  (-3)
#define CALIB_LM_E_SINGULAR  (-4) /* no step could be solved even with large damping */

typedef struct calib_lm_result {
    int status; /* CALIB_LM_* */
    int iterations, evaluations;
    double p[CALIB_LM_MAX_P];
    double cost;                                 /* F at p: sum of squared residuals */
    double rms;                                  /* sqrt(F / n) */
    double s2;                                   /* F / (n - np) */
    double cov[CALIB_LM_MAX_P * CALIB_LM_MAX_P]; /* s2 (J'J)^-1, row-major np x np */
    double sigma[CALIB_LM_MAX_P];
    int at_bound[CALIB_LM_MAX_P];
    int singular;  /* J'J singular at p: sigma INFINITY for the unidentified */
    char msg[200]; /* what happened, for the user */
} calib_lm_result_t;

void calib_lm_options_default(calib_lm_options_t *o);

/* Solves from p0 (clamped into the box). opt NULL = defaults. Returns
 * res->status; res->p holds the best point found whenever status >= 0. */
int calib_lm_solve(const calib_lm_problem_t *pb, const double *p0, const calib_lm_options_t *opt,
                   calib_lm_result_t *res);

/* 1 when status is one of the CALIB_LM_OK_* */
int calib_lm_converged(int status);

#endif
