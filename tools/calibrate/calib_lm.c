/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_lm.c — Levenberg–Marquardt with scaling, box bounds and the
 * Jacobian-based covariance (calib_lm.h).
 */
#include "calib_lm.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define MP CALIB_LM_MAX_P

void calib_lm_options_default(calib_lm_options_t *o)
{
    o->max_iter = 200;
    o->ftol = 1e-15;
    o->xtol = 1e-10;
    o->gtol = 1e-10;
    o->mu0 = 1e-3;
}

int calib_lm_converged(int status)
{
    return status >= CALIB_LM_OK_G && status <= CALIB_LM_OK_ZERO;
}

typedef struct normal {
    double F;          /* sum r^2 */
    double A[MP * MP]; /* J'J */
    double g[MP];      /* J'r */
} normal_t;

/* Accumulates F, J'J, J'r at p. 0; 1 non-finite (index in *bad); 2 callback error. */
static int evaluate(const calib_lm_problem_t *pb, const double *p, normal_t *nm, size_t *bad, double *badval)
{
    int np = pb->np;
    memset(nm, 0, sizeof *nm);
    double grad[MP];
    for (size_t i = 0; i < pb->n; i++) {
        double r = 0.0;
        for (int k = 0; k < np; k++) {
            grad[k] = 0.0;
        }
        if (pb->f(pb->ctx, p, i, &r, grad) != 0) {
            *bad = i;
            return 2;
        }
        int fin = isfinite(r);
        for (int k = 0; k < np; k++) {
            fin = fin && isfinite(grad[k]);
        }
        if (!fin) {
            *bad = i;
            *badval = r;
            return 1;
        }
        nm->F += r * r;
        for (int a = 0; a < np; a++) {
            nm->g[a] += grad[a] * r;
            for (int b = a; b < np; b++) {
                nm->A[a * MP + b] += grad[a] * grad[b];
            }
        }
    }
    for (int a = 0; a < np; a++) {
        for (int b = 0; b < a; b++) {
            nm->A[a * MP + b] = nm->A[b * MP + a];
        }
    }
    if (!isfinite(nm->F)) {
        *bad = pb->n;
        *badval = nm->F;
        return 1;
    }
    return 0;
}

/* Cholesky of the m x m matrix M (stride MP) in place (lower triangle).
 * 0, or -1 when not positive definite. */
static int cholesky(double *M, int m)
{
    for (int j = 0; j < m; j++) {
        double d = M[j * MP + j];
        for (int k = 0; k < j; k++) {
            d -= M[j * MP + k] * M[j * MP + k];
        }
        if (!(d > 0.0) || !isfinite(d)) {
            return -1;
        }
        double l = sqrt(d);
        M[j * MP + j] = l;
        for (int i = j + 1; i < m; i++) {
            double s = M[i * MP + j];
            for (int k = 0; k < j; k++) {
                s -= M[i * MP + k] * M[j * MP + k];
            }
            M[i * MP + j] = s / l;
        }
    }
    return 0;
}

static void chol_solve(const double *L, int m, double *x)
{
    for (int i = 0; i < m; i++) {
        double s = x[i];
        for (int k = 0; k < i; k++) {
            s -= L[i * MP + k] * x[k];
        }
        x[i] = s / L[i * MP + i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = x[i];
        for (int k = i + 1; k < m; k++) {
            s -= L[k * MP + i] * x[k];
        }
        x[i] = s / L[i * MP + i];
    }
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

int calib_lm_solve(const calib_lm_problem_t *pb, const double *p0, const calib_lm_options_t *opt,
                   calib_lm_result_t *res)
{
    memset(res, 0, sizeof *res);
    calib_lm_options_t o;
    if (opt != NULL) {
        o = *opt;
    } else {
        calib_lm_options_default(&o);
    }
    if (pb == NULL || pb->f == NULL || p0 == NULL || pb->np < 1 || pb->np > MP || pb->n < (size_t)pb->np) {
        res->status = CALIB_LM_E_ARGS;
        snprintf(res->msg, sizeof res->msg, "bad problem: %d parameters, %zu residuals", pb ? pb->np : 0,
                 pb ? pb->n : (size_t)0);
        return res->status;
    }
    const int np = pb->np;
    double lo[MP], hi[MP], x[MP];
    for (int k = 0; k < np; k++) {
        lo[k] = pb->lo != NULL ? pb->lo[k] : -HUGE_VAL;
        hi[k] = pb->hi != NULL ? pb->hi[k] : HUGE_VAL;
        if (!isfinite(p0[k]) || isnan(lo[k]) || isnan(hi[k]) || lo[k] > hi[k]) {
            res->status = CALIB_LM_E_NONFINITE;
            snprintf(res->msg, sizeof res->msg, "start point or bounds of parameter %d not finite/ordered", k);
            return res->status;
        }
        x[k] = clampd(p0[k], lo[k], hi[k]);
    }
    static normal_t cur, trial; /* not reentrant; large for a stack */
    size_t bad = 0;
    double badval = 0.0;
    int rc = evaluate(pb, x, &cur, &bad, &badval);
    res->evaluations = 1;
    if (rc != 0) {
        res->status = rc == 1 ? CALIB_LM_E_NONFINITE : CALIB_LM_E_CALLBACK;
        if (rc == 1) {
            snprintf(res->msg, sizeof res->msg,
                     "residual %zu of %zu is not finite (%g) at the start point: the input holds NaN or inf", bad,
                     pb->n, badval);
        } else {
            snprintf(res->msg, sizeof res->msg, "the residual callback failed at residual %zu", bad);
        }
        return res->status;
    }
    double D2[MP]; /* scaling: the largest diag(J'J) so far */
    for (int k = 0; k < np; k++) {
        D2[k] = cur.A[k * MP + k] > 0.0 ? cur.A[k * MP + k] : 1.0;
    }
    double mu = o.mu0; /* relative: the damping term is mu D^2, D^2 ~ diag(J'J) */
    double nu = 2.0;
    int status = CALIB_LM_MAXITER, rejected_nonfinite = 0, it = 0;
    for (it = 1; it <= o.max_iter; it++) {
        if (cur.F == 0.0) {
            status = CALIB_LM_OK_ZERO;
            break;
        }
        /* active set: held at a bound when the descent direction leaves the box */
        int freei[MP], m = 0;
        for (int k = 0; k < np; k++) {
            int held = (x[k] <= lo[k] && cur.g[k] > 0.0) || (x[k] >= hi[k] && cur.g[k] < 0.0);
            if (!held) {
                freei[m++] = k;
            }
        }
        double gmax = 0.0;
        for (int a = 0; a < m; a++) {
            int k = freei[a];
            double ak = cur.A[k * MP + k];
            if (ak > 0.0) {
                gmax = fmax(gmax, fabs(cur.g[k]) / (sqrt(ak) * sqrt(cur.F)));
            }
        }
        if (m == 0 || gmax <= o.gtol) {
            status = CALIB_LM_OK_G;
            break;
        }
        for (int k = 0; k < np; k++) {
            D2[k] = fmax(D2[k], cur.A[k * MP + k]);
        }
        double M[MP * MP], h[MP] = {0};
        int solved = 0;
        for (int tries = 0; tries < 60 && !solved; tries++) {
            for (int a = 0; a < m; a++) {
                for (int b = 0; b < m; b++) {
                    M[a * MP + b] = cur.A[freei[a] * MP + freei[b]];
                }
                M[a * MP + a] += mu * D2[freei[a]];
            }
            if (cholesky(M, m) == 0) {
                solved = 1;
            } else {
                mu *= 10.0;
            }
        }
        if (!solved) {
            status = CALIB_LM_E_SINGULAR;
            snprintf(res->msg, sizeof res->msg, "J'J + mu D^2 not positive definite even with mu = %g", mu);
            break;
        }
        double hr[MP];
        for (int a = 0; a < m; a++) {
            hr[a] = -cur.g[freei[a]];
        }
        chol_solve(M, m, hr);
        double xn[MP];
        memcpy(xn, x, sizeof xn);
        for (int a = 0; a < m; a++) {
            int k = freei[a];
            xn[k] = clampd(x[k] + hr[a], lo[k], hi[k]);
        }
        double dh = 0.0, dx = 0.0;
        for (int k = 0; k < np; k++) {
            h[k] = xn[k] - x[k];
            dh += D2[k] * h[k] * h[k];
            dx += D2[k] * x[k] * x[k];
        }
        dh = sqrt(dh);
        dx = sqrt(dx);
        if (dh <= o.xtol * (dx + o.xtol)) {
            status = CALIB_LM_OK_X;
            break;
        }
        /* predicted reduction of F: -(2 h'g + h'Ah) */
        double hg = 0.0, hAh = 0.0;
        for (int a = 0; a < np; a++) {
            hg += h[a] * cur.g[a];
            for (int b = 0; b < np; b++) {
                hAh += h[a] * cur.A[a * MP + b] * h[b];
            }
        }
        double pred = -(2.0 * hg + hAh);
        rc = evaluate(pb, xn, &trial, &bad, &badval);
        res->evaluations++;
        if (rc == 2) {
            status = CALIB_LM_E_CALLBACK;
            snprintf(res->msg, sizeof res->msg, "the residual callback failed at residual %zu", bad);
            break;
        }
        if (rc == 1) {
            if (++rejected_nonfinite >= 30) {
                status = CALIB_LM_E_NONFINITE;
                snprintf(res->msg, sizeof res->msg, "the model is not finite around the current point");
                break;
            }
            mu *= nu;
            nu *= 2.0;
            continue;
        }
        rejected_nonfinite = 0;
        double actual = cur.F - trial.F;
        double rho = pred > 0.0 ? actual / pred : -1.0;
        if (rho > 0.0 && actual > 0.0) {
            double Fold = cur.F;
            memcpy(x, xn, sizeof x);
            cur = trial;
            double t = 2.0 * rho - 1.0;
            mu *= fmax(1.0 / 3.0, 1.0 - t * t * t);
            nu = 2.0;
            if (actual <= o.ftol * Fold && pred <= o.ftol * Fold) {
                status = CALIB_LM_OK_F;
                break;
            }
        } else {
            mu *= nu;
            nu *= 2.0;
            if (!(actual > 0.0) && pred <= o.ftol * cur.F && fabs(actual) <= o.ftol * cur.F) {
                status = CALIB_LM_OK_F; /* no further reduction is possible at this precision */
                break;
            }
        }
    }
    res->iterations = it > o.max_iter ? o.max_iter : it;
    res->status = status;
    memcpy(res->p, x, sizeof(double) * (size_t)np);
    res->cost = cur.F;
    res->rms = sqrt(cur.F / (double)pb->n);
    res->s2 = pb->n > (size_t)np ? cur.F / (double)(pb->n - (size_t)np) : 0.0;
    if (status < 0) {
        return status;
    }
    /* covariance over the parameters not held at a bound */
    int freei[MP], m = 0;
    for (int k = 0; k < np; k++) {
        int held = (x[k] <= lo[k] && cur.g[k] >= 0.0) || (x[k] >= hi[k] && cur.g[k] <= 0.0);
        res->at_bound[k] = held;
        if (!held) {
            freei[m++] = k;
        }
    }
    double M[MP * MP];
    /* scale to unit diagonal first: the inverse of a badly scaled J'J stays accurate */
    double sc[MP];
    for (int a = 0; a < m; a++) {
        double d = cur.A[freei[a] * MP + freei[a]];
        sc[a] = d > 0.0 ? 1.0 / sqrt(d) : 0.0;
    }
    for (int a = 0; a < m; a++) {
        for (int b = 0; b < m; b++) {
            M[a * MP + b] = cur.A[freei[a] * MP + freei[b]] * sc[a] * sc[b];
        }
    }
    for (int k = 0; k < np * np; k++) {
        res->cov[k] = 0.0;
    }
    int sing = 0;
    for (int a = 0; a < m; a++) {
        sing |= sc[a] == 0.0;
    }
    if (!sing && cholesky(M, m) == 0) {
        for (int b = 0; b < m; b++) {
            double col[MP] = {0};
            col[b] = 1.0;
            chol_solve(M, m, col);
            for (int a = 0; a < m; a++) {
                res->cov[freei[a] * np + freei[b]] = res->s2 * col[a] * sc[a] * sc[b];
            }
        }
    } else {
        sing = 1;
    }
    res->singular = sing;
    for (int k = 0; k < np; k++) {
        double v = res->cov[k * np + k];
        int is_free = 0;
        for (int a = 0; a < m; a++) {
            is_free |= freei[a] == k;
        }
        res->sigma[k] = !is_free ? 0.0 : sing ? HUGE_VAL : sqrt(v > 0.0 ? v : 0.0);
    }
    static const char *const names[] = {"not converged", "gradient", "step", "reduction", "zero residual"};
    snprintf(res->msg, sizeof res->msg, "%s after %d iterations (%s), rms %.6g%s",
             calib_lm_converged(status) ? "converged" : "NOT converged", res->iterations, names[status], res->rms,
             sing ? ", J'J singular: some parameters not identified" : "");
    return status;
}
