/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_allan.c — overlapping Allan deviation, ARW and bias instability
 * (calib_allan.h).
 */
#include "calib_allan.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int calib_allan(const float *x, size_t n, size_t stride, double tau0, calib_allan_t *out)
{
    memset(out, 0, sizeof *out);
    if (x == NULL || n < 16 || !(tau0 > 0.0) || stride == 0) {
        return -1;
    }
    double *th = malloc((n + 1) * sizeof *th);
    if (th == NULL) {
        return -1;
    }
    /* angle, with the mean rate removed (it cancels in the second
     * difference; removing it keeps th small and the sums exact to ~1e-16) */
    double mean = 0.0;
    for (size_t i = 0; i < n; i++) {
        double v = (double)x[i * stride];
        if (!isfinite(v)) {
            free(th);
            return -1;
        }
        mean += v;
    }
    mean /= (double)n;
    th[0] = 0.0;
    for (size_t i = 0; i < n; i++) {
        th[i + 1] = th[i] + ((double)x[i * stride] - mean) * tau0;
    }
    size_t N = n + 1;
    for (size_t m = 1; 2 * m < N && out->n < CALIB_ALLAN_MAX; m *= 2) {
        double s = 0.0;
        for (size_t k = 0; k + 2 * m < N; k++) {
            double d = th[k + 2 * m] - 2.0 * th[k + m] + th[k];
            s += d * d;
        }
        double tau = (double)m * tau0;
        out->tau[out->n] = tau;
        out->adev[out->n] = sqrt(s / (2.0 * tau * tau * (double)(N - 2 * m)));
        out->n++;
    }
    free(th);

    /* ARW: the slope -1/2 part, read at tau = 1 s */
    double lsum = 0.0;
    int cnt = 0;
    for (int i = 0; i + 1 < out->n; i++) {
        if (out->tau[i] > 10.0 || !(out->adev[i] > 0.0) || !(out->adev[i + 1] > 0.0)) {
            continue;
        }
        double slope = log(out->adev[i + 1] / out->adev[i]) / log(out->tau[i + 1] / out->tau[i]);
        if (fabs(slope + 0.5) <= 0.15) {
            lsum += log(out->adev[i] * sqrt(out->tau[i]));
            cnt++;
        }
    }
    if (cnt > 0) {
        out->arw = exp(lsum / cnt);
        out->arw_points = cnt;
    } else {
        int best = 0;
        for (int i = 1; i < out->n; i++) {
            if (fabs(log(out->tau[i])) < fabs(log(out->tau[best]))) {
                best = i;
            }
        }
        out->arw = out->adev[best] * sqrt(out->tau[best]);
        out->arw_fallback = 1;
    }

    /* bias instability: the minimum over taus with >= 9 clusters */
    double t_rec = (double)n * tau0;
    int imin = -1, ilast = -1;
    for (int i = 0; i < out->n; i++) {
        if (out->tau[i] * 9.0 > t_rec) {
            break;
        }
        ilast = i;
        if (imin < 0 || out->adev[i] < out->adev[imin]) {
            imin = i;
        }
    }
    if (imin < 0) {
        imin = ilast = 0;
    }
    out->bias_inst = out->adev[imin] / 0.664;
    out->bi_tau = out->tau[imin];
    out->bi_at_end = imin == ilast;
    return 0;
}
