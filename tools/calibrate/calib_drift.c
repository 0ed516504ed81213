/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_drift.c — eq. 17 fit of one gyro axis (calib_drift.h).
 */
#include "calib_drift.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "calib_lm.h"

#define GRID 80

void calib_drift_opts_default(calib_drift_opts_t *o, double duration_s)
{
    o->tau_lo = 2.0;
    o->tau_hi = fmin(1e6, fmax(100.0 * duration_s, 1e3));
    o->tau_default = 30000.0;
    o->c_max = 2.0;
}

/* f = mean of (1 - e^(-t/T)) over [a, b], and df/dT. */
static void shape(double a, double b, double T, double *f, double *dfdT)
{
    double w = b - a;
    double ea = exp(-a / T), eb = exp(-b / T);
    double d = ea * -expm1(-w / T) / w; /* (e^(-a/T) - e^(-b/T)) / w, stable for w << T */
    *f = 1.0 - T * d;
    if (dfdT != NULL) {
        *dfdT = -(d * (1.0 + a / T) - eb / T);
    }
}

double calib_drift_block_model(double c1, double c2, double tau, double a, double b)
{
    double f;
    shape(a, b, tau, &f, NULL);
    return c1 * f + c2;
}

typedef struct ctx {
    const calib_block_t *blk;
    double nmean;
} ctx_t;

static int resid(void *vc, const double *p, size_t i, double *r, double *g)
{
    const ctx_t *c = vc;
    const calib_block_t *b = &c->blk[i];
    double T = exp(p[2]), f, dfdT;
    shape(b->a, b->b, T, &f, &dfdT);
    double w = sqrt(b->n / c->nmean);
    *r = w * (p[0] * f + p[1] - b->y);
    g[0] = w * f;
    g[1] = w;
    g[2] = w * p[0] * dfdT * T;
    return 0;
}

/* Lag-1 autocorrelation of the weighted residuals of consecutive blocks. */
static double ar1_of(const calib_block_t *blk, size_t n, double nmean, double c1, double c2, double T)
{
    double s0 = 0.0, s1 = 0.0, prev = 0.0;
    int have_prev = 0;
    for (size_t i = 0; i < n; i++) {
        double f;
        shape(blk[i].a, blk[i].b, T, &f, NULL);
        double r = sqrt(blk[i].n / nmean) * (c1 * f + c2 - blk[i].y);
        s0 += r * r;
        int adjacent = i > 0 && fabs(blk[i].a - blk[i - 1].b) <= 1e-3 * (blk[i].b - blk[i].a);
        if (have_prev && adjacent) {
            s1 += r * prev;
        }
        prev = r;
        have_prev = 1;
    }
    return s0 > 0.0 ? s1 / s0 : 0.0;
}

int calib_drift_fit(const calib_block_t *blk, size_t n, const calib_drift_opts_t *o, calib_drift_fit_t *out, char *err,
                    size_t err_len)
{
    memset(out, 0, sizeof *out);
    if (n < 8) {
        snprintf(err, err_len, "%zu blocks: the drift fit needs at least 8", n);
        return -1;
    }
    double nsum = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(blk[i].y) || !isfinite(blk[i].a) || !(blk[i].b > blk[i].a) || !(blk[i].n > 0.0)) {
            snprintf(err, err_len, "block %zu (t = %.3f s): mean or interval not finite", i, blk[i].a);
            return -1;
        }
        nsum += blk[i].n;
    }
    ctx_t c = {blk, nsum / (double)n};

    /* the constant model: weighted mean */
    double sy = 0.0, sw = 0.0;
    for (size_t i = 0; i < n; i++) {
        double w = blk[i].n / c.nmean;
        sy += w * blk[i].y;
        sw += w;
    }
    double mean = sy / sw, ssr0 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double e = blk[i].y - mean;
        ssr0 += blk[i].n / c.nmean * e * e;
    }
    double r0 = ar1_of(blk, n, c.nmean, 0.0, mean, 1.0);
    double inf0 = r0 > 0.0 ? sqrt((1.0 + r0) / (1.0 - r0)) : 1.0;
    out->mean = mean;
    out->s_mean = sqrt(ssr0 / (double)(n - 1) / sw) * inf0;

    /* 1. grid over T, C1 and C2 by linear least squares */
    double best = HUGE_VAL, bt = o->tau_hi, bc1 = 0.0, bc2 = mean;
    for (int k = 0; k < GRID; k++) {
        double T = o->tau_lo * pow(o->tau_hi / o->tau_lo, (double)k / (GRID - 1));
        double s_ff = 0, s_f = 0, s_1 = 0, s_fy = 0, s_y = 0;
        for (size_t i = 0; i < n; i++) {
            double f, w = blk[i].n / c.nmean;
            shape(blk[i].a, blk[i].b, T, &f, NULL);
            s_ff += w * f * f;
            s_f += w * f;
            s_1 += w;
            s_fy += w * f * blk[i].y;
            s_y += w * blk[i].y;
        }
        double det = s_ff * s_1 - s_f * s_f;
        if (!(fabs(det) > 1e-12 * s_ff * s_1)) {
            continue;
        }
        double c1 = (s_fy * s_1 - s_f * s_y) / det, c2 = (s_ff * s_y - s_f * s_fy) / det;
        double ssr = 0.0;
        for (size_t i = 0; i < n; i++) {
            double f;
            shape(blk[i].a, blk[i].b, T, &f, NULL);
            double e = c1 * f + c2 - blk[i].y;
            ssr += blk[i].n / c.nmean * e * e;
        }
        if (ssr < best) {
            best = ssr;
            bt = T;
            bc1 = fmax(-o->c_max, fmin(o->c_max, c1));
            bc2 = fmax(-o->c_max, fmin(o->c_max, c2));
        }
    }

    /* 2. LM on (C1, C2, ln T) */
    double lo[3] = {-o->c_max, -o->c_max, log(o->tau_lo)}, hi[3] = {o->c_max, o->c_max, log(o->tau_hi)};
    double p0[3] = {bc1, bc2, log(bt)};
    calib_lm_problem_t pb = {3, n, resid, &c, lo, hi};
    calib_lm_result_t r;
    int st = calib_lm_solve(&pb, p0, NULL, &r);
    if (st < 0) {
        snprintf(err, err_len, "drift fit: %s", r.msg);
        return -1;
    }
    out->lm_status = st;
    out->iterations = r.iterations;
    out->c1 = r.p[0];
    out->c2 = r.p[1];
    out->tau = exp(r.p[2]);
    out->rms = r.rms;
    out->ar1 = ar1_of(blk, n, c.nmean, out->c1, out->c2, out->tau);
    out->inflate = out->ar1 > 0.0 ? sqrt((1.0 + out->ar1) / (1.0 - out->ar1)) : 1.0;
    out->s_c1 = r.sigma[0] * out->inflate;
    out->s_c2 = r.sigma[1] * out->inflate;
    out->s_tau = r.sigma[2] * out->tau * out->inflate;

    /* 4. identified? */
    const char *why = NULL;
    char buf[200];
    if (!calib_lm_converged(st)) {
        why = "the fit did not converge";
    } else if (out->tau >= 0.99 * o->tau_hi) {
        snprintf(buf, sizeof buf, "T runs to its upper bound %.3g s: the drift does not settle within the recording",
                 o->tau_hi);
        why = buf;
    } else if (out->tau <= 1.01 * o->tau_lo) {
        snprintf(buf, sizeof buf, "T runs to its lower bound %.3g s: no settling slower than the blocks", o->tau_lo);
        why = buf;
    } else if (r.at_bound[0] || r.at_bound[1] || fabs(out->c1) >= 0.999 * o->c_max ||
               fabs(out->c2) >= 0.999 * o->c_max) {
        snprintf(buf, sizeof buf,
                 "C1 or C2 runs to its bound %g rad/s: the two are not separable (the settling "
                 "is not inside the recording)",
                 o->c_max);
        why = buf;
    } else if (r.singular || !(out->s_tau < 0.5 * out->tau)) {
        snprintf(buf, sizeof buf, "T is not determined (sigma_T %.3g s for T = %.3g s)", out->s_tau, out->tau);
        why = buf;
    } else if (!(fabs(out->c1) > 3.0 * out->s_c1)) {
        snprintf(buf, sizeof buf, "no settling above the noise (|C1| = %.3g <= 3 sigma = %.3g rad/s)", fabs(out->c1),
                 3.0 * out->s_c1);
        why = buf;
    }
    if (why == NULL) {
        out->identified = 1;
        out->use_c1 = out->c1;
        out->use_c2 = out->c2;
        out->use_tau = out->tau;
        out->use_s_c1 = out->s_c1;
        out->use_s_c2 = out->s_c2;
        out->use_s_tau = out->s_tau;
    } else {
        snprintf(out->why, sizeof out->why, "%s", why);
        out->use_c1 = 0.0;
        out->use_c2 = mean;
        out->use_tau = o->tau_default;
        out->use_s_c2 = out->s_mean;
    }
    return 0;
}
