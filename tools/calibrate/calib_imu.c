/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_imu.c — static positions, gyro bias, accelerometer and magnetometer
 * calibration (calib_imu.h).
 */
#include "calib_imu.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "calib_lm.h"
#include "calib_mat3.h"

#define PI      3.14159265358979323846
#define MAG_MAX 20000

void calib_imu_opts_default(calib_imu_opts_t *o)
{
    o->gravity = 9.80665;
    o->static_s = 2.0;
    o->min_orient = 6;
    o->use_mag = 1;
}

int calib_imu_add(calib_imu_data_t *d, double t, const hal_imu_sample_t *s, int keep_mag)
{
    if (d->n == d->cap) {
        size_t c = d->cap ? 2 * d->cap : 65536;
        double *t2 = realloc(d->t, c * sizeof *t2);
        if (t2 != NULL) {
            d->t = t2;
        }
        double(*g2)[3] = realloc(d->gyr, c * sizeof *g2);
        if (g2 != NULL) {
            d->gyr = g2;
        }
        double(*a2)[3] = realloc(d->acc, c * sizeof *a2);
        if (a2 != NULL) {
            d->acc = a2;
        }
        double(*m2)[3] = realloc(d->mag, c * sizeof *m2);
        if (m2 != NULL) {
            d->mag = m2;
        }
        uint8_t *v2 = realloc(d->magv, c * sizeof *v2);
        if (v2 != NULL) {
            d->magv = v2;
        }
        if (t2 == NULL || g2 == NULL || a2 == NULL || m2 == NULL || v2 == NULL) {
            return -1;
        }
        d->cap = c;
    }
    d->t[d->n] = t;
    for (int a = 0; a < 3; a++) {
        d->gyr[d->n][a] = (double)s->gyr[a];
        d->acc[d->n][a] = (double)s->acc[a];
        d->mag[d->n][a] = (double)s->mag[a];
    }
    d->magv[d->n] = keep_mag && (s->flags & HAL_IMU_MAG_VALID) != 0;
    d->n++;
    return 0;
}

void calib_imu_free(calib_imu_data_t *d)
{
    free(d->t);
    free(d->gyr);
    free(d->acc);
    free(d->mag);
    free(d->magv);
    memset(d, 0, sizeof *d);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double quantile(double *v, size_t n, double q)
{
    if (n == 0) {
        return 0.0;
    }
    qsort(v, n, sizeof *v, cmp_d);
    size_t k = (size_t)floor(q * (double)(n - 1));
    return v[k];
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static double angle_deg(const double a[3], const double b[3])
{
    double na = norm3(a), nb = norm3(b);
    if (!(na > 0.0 && nb > 0.0)) {
        return 180.0;
    }
    double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
    return acos(fmax(-1.0, fmin(1.0, c))) * 180.0 / PI;
}

typedef struct win {
    double gm[3], gs[3], am[3], as[3];
    int still;
} win_t;

/* ---- accelerometer model ------------------------------------------------ */

typedef struct accctx {
    const calib_imu_result_t *r;
    double g;
    int full;
} accctx_t;

static void acc_matrix(const double *p, int full, double M[9])
{
    memset(M, 0, 9 * sizeof *M);
    M[0] = p[3];
    M[4] = p[4];
    M[8] = p[5];
    if (full) {
        M[1] = M[3] = p[6];
        M[2] = M[6] = p[7];
        M[5] = M[7] = p[8];
    }
}

static int acc_resid(void *vc, const double *p, size_t i, double *res, double *grad)
{
    const accctx_t *c = vc;
    const double *a = c->r->seg[i].acc;
    double M[9], v[3] = {a[0] - p[0], a[1] - p[1], a[2] - p[2]}, u[3];
    acc_matrix(p, c->full, M);
    m3_mulv(M, v, u);
    double n = norm3(u);
    if (!(n > 0.0)) {
        return 1;
    }
    double du[3] = {u[0] / n, u[1] / n, u[2] / n}, go[3];
    *res = n - c->g;
    m3_tmulv(M, du, go);
    grad[0] = -go[0];
    grad[1] = -go[1];
    grad[2] = -go[2];
    grad[3] = du[0] * v[0];
    grad[4] = du[1] * v[1];
    grad[5] = du[2] * v[2];
    if (c->full) {
        grad[6] = du[0] * v[1] + du[1] * v[0];
        grad[7] = du[0] * v[2] + du[2] * v[0];
        grad[8] = du[1] * v[2] + du[2] * v[1];
    }
    return 0;
}

/* ---- magnetometer model -------------------------------------------------- */

typedef struct magctx {
    const double (*m)[3];
    const size_t *idx;
    double B;
} magctx_t;

static void mag_matrix(const double *p, double S[9])
{
    S[0] = p[3];
    S[4] = p[4];
    S[8] = p[5];
    S[1] = S[3] = p[6];
    S[2] = S[6] = p[7];
    S[5] = S[7] = p[8];
}

static int mag_resid(void *vc, const double *p, size_t i, double *res, double *grad)
{
    const magctx_t *c = vc;
    const double *m = c->m[c->idx[i]];
    double S[9], v[3] = {m[0] - p[0], m[1] - p[1], m[2] - p[2]}, u[3];
    mag_matrix(p, S);
    m3_mulv(S, v, u);
    double n = norm3(u);
    if (!(n > 0.0)) {
        return 1;
    }
    double du[3] = {u[0] / n, u[1] / n, u[2] / n}, gh[3];
    *res = n - c->B;
    m3_tmulv(S, du, gh);
    grad[0] = -gh[0];
    grad[1] = -gh[1];
    grad[2] = -gh[2];
    grad[3] = du[0] * v[0];
    grad[4] = du[1] * v[1];
    grad[5] = du[2] * v[2];
    grad[6] = du[0] * v[1] + du[1] * v[0];
    grad[7] = du[0] * v[2] + du[2] * v[0];
    grad[8] = du[1] * v[2] + du[2] * v[1];
    return 0;
}

/* Solves the n x n system A x = b (Gaussian elimination, partial pivoting). 0 or -1. */
static int solve(double *A, double *b, int n)
{
    for (int c = 0; c < n; c++) {
        int piv = c;
        for (int r = c + 1; r < n; r++) {
            if (fabs(A[r * n + c]) > fabs(A[piv * n + c])) {
                piv = r;
            }
        }
        if (!(fabs(A[piv * n + c]) > 1e-300)) {
            return -1;
        }
        if (piv != c) {
            for (int k = 0; k < n; k++) {
                double t = A[c * n + k];
                A[c * n + k] = A[piv * n + k];
                A[piv * n + k] = t;
            }
            double t = b[c];
            b[c] = b[piv];
            b[piv] = t;
        }
        for (int r = c + 1; r < n; r++) {
            double f = A[r * n + c] / A[c * n + c];
            for (int k = c; k < n; k++) {
                A[r * n + k] -= f * A[c * n + k];
            }
            b[r] -= f * b[c];
        }
    }
    for (int c = n - 1; c >= 0; c--) {
        double s = b[c];
        for (int k = c + 1; k < n; k++) {
            s -= A[c * n + k] * b[k];
        }
        b[c] = s / A[c * n + c];
    }
    return 0;
}

static void mag_quality(const calib_imu_data_t *d, const size_t *idx, size_t n, const double h[3], const double S[9],
                        calib_imu_result_t *r)
{
    double s1 = 0, s2 = 0, r1 = 0, r2 = 0, C[9] = {0};
    long bins[26] = {0};
    static double dirs[26][3];
    int nd = 0;
    for (int x = -1; x <= 1; x++) {
        for (int y = -1; y <= 1; y++) {
            for (int z = -1; z <= 1; z++) {
                if (x || y || z) {
                    double l = sqrt((double)(x * x + y * y + z * z));
                    dirs[nd][0] = x / l;
                    dirs[nd][1] = y / l;
                    dirs[nd][2] = z / l;
                    nd++;
                }
            }
        }
    }
    for (size_t i = 0; i < n; i++) {
        const double *m = d->mag[idx[i]];
        double v[3] = {m[0] - h[0], m[1] - h[1], m[2] - h[2]}, u[3], raw[3] = {m[0], m[1], m[2]};
        m3_mulv(S, v, u);
        double nu = norm3(u), nr = norm3(raw);
        s1 += nu;
        s2 += nu * nu;
        r1 += nr;
        r2 += nr * nr;
        for (int k = 0; k < 3; k++) {
            u[k] /= nu;
        }
        for (int a = 0; a < 3; a++) {
            for (int b = 0; b < 3; b++) {
                C[3 * a + b] += u[a] * u[b] / (double)n;
            }
        }
        int best = 0;
        double bd = -2.0;
        for (int j = 0; j < 26; j++) {
            double dd = u[0] * dirs[j][0] + u[1] * dirs[j][1] + u[2] * dirs[j][2];
            if (dd > bd) {
                bd = dd;
                best = j;
            }
        }
        bins[best]++;
    }
    double mean = s1 / (double)n, rmean = r1 / (double)n;
    r->mag_field = mean;
    r->mag_spread = sqrt(fmax(0.0, s2 / (double)n - mean * mean)) / mean;
    r->mag_raw_spread = sqrt(fmax(0.0, r2 / (double)n - rmean * rmean)) / rmean;
    double e[3], V[9];
    m3_sym_eig(C, e, V);
    r->mag_min_eig = fmin(e[0], fmin(e[1], e[2]));
    r->mag_bins = 0;
    for (int j = 0; j < 26; j++) {
        r->mag_bins += (double)bins[j] >= 0.005 * (double)n;
    }
}

int calib_imu_fit(const calib_imu_data_t *d, const calib_imu_opts_t *o, calib_imu_result_t *r, char *why,
                  size_t why_len)
{
    memset(r, 0, sizeof *r);
    fusion_cal_default(&r->cal);
    why[0] = '\0';
    if (d->n < 32) {
        snprintf(why, why_len, "too short: %zu samples", d->n);
        return -1;
    }
    double *tmp = malloc(d->n * sizeof *tmp);
    if (tmp == NULL) {
        snprintf(why, why_len, "out of memory");
        return -1;
    }
    size_t ndt = d->n - 1 < 4096 ? d->n - 1 : 4096;
    for (size_t i = 0; i < ndt; i++) {
        tmp[i] = d->t[i + 1] - d->t[i];
    }
    double dt = quantile(tmp, ndt, 0.5);
    r->rate = 1.0 / dt;
    r->duration = d->t[d->n - 1] - d->t[0] + dt;
    double need = fmax(10.0, o->min_orient * o->static_s);
    if (r->duration < need) {
        snprintf(why, why_len, "too short: %.1f s; %d orientations still for %.3g s each need at least %.3g s",
                 r->duration, o->min_orient, o->static_s, need);
        free(tmp);
        return -1;
    }

    /* 1. still windows */
    size_t nw = (size_t)llround(0.25 / dt);
    if (nw < 4) {
        nw = 4;
    }
    size_t nwin = d->n / nw;
    win_t *w = calloc(nwin, sizeof *w);
    if (w == NULL) {
        free(tmp);
        snprintf(why, why_len, "out of memory");
        return -1;
    }
    for (size_t k = 0; k < nwin; k++) {
        for (int a = 0; a < 3; a++) {
            double sg = 0, qg = 0, sa = 0, qa = 0;
            double g0 = d->gyr[k * nw][a], a0 = d->acc[k * nw][a];
            for (size_t i = k * nw; i < (k + 1) * nw; i++) {
                double x = d->gyr[i][a] - g0, y = d->acc[i][a] - a0;
                sg += x;
                qg += x * x;
                sa += y;
                qa += y * y;
            }
            double m = (double)nw;
            w[k].gm[a] = g0 + sg / m;
            w[k].gs[a] = sqrt(fmax(0.0, qg / m - (sg / m) * (sg / m)));
            w[k].am[a] = a0 + sa / m;
            w[k].as[a] = sqrt(fmax(0.0, qa / m - (sa / m) * (sa / m)));
        }
    }
    double ref_g[3], ref_a[3], med_g[3];
    for (int a = 0; a < 3; a++) {
        for (size_t k = 0; k < nwin; k++) {
            tmp[k] = w[k].gs[a];
        }
        ref_g[a] = quantile(tmp, nwin, 0.2);
        for (size_t k = 0; k < nwin; k++) {
            tmp[k] = w[k].as[a];
        }
        ref_a[a] = quantile(tmp, nwin, 0.2);
    }
    for (size_t k = 0; k < nwin; k++) {
        int s = 1;
        for (int a = 0; a < 3; a++) {
            s &= w[k].gs[a] < 3.0 * ref_g[a] + 0.005 && w[k].as[a] < 3.0 * ref_a[a] + 0.03;
        }
        w[k].still = s;
    }
    for (int a = 0; a < 3; a++) {
        size_t m = 0;
        for (size_t k = 0; k < nwin; k++) {
            if (w[k].still) {
                tmp[m++] = w[k].gm[a];
            }
        }
        med_g[a] = quantile(tmp, m, 0.5);
    }
    for (size_t k = 0; k < nwin; k++) {
        for (int a = 0; a < 3; a++) {
            if (fabs(w[k].gm[a] - med_g[a]) > 0.03) {
                w[k].still = 0;
            }
        }
    }
    /* runs -> segments */
    size_t k = 0;
    while (k < nwin) {
        if (!w[k].still) {
            k++;
            continue;
        }
        size_t k0 = k;
        double acc[3] = {w[k].am[0], w[k].am[1], w[k].am[2]};
        size_t cnt = 1;
        k++;
        while (k < nwin && w[k].still) {
            double mean[3] = {acc[0] / (double)cnt, acc[1] / (double)cnt, acc[2] / (double)cnt};
            if (angle_deg(mean, w[k].am) > 1.0) {
                break;
            }
            for (int a = 0; a < 3; a++) {
                acc[a] += w[k].am[a];
            }
            cnt++;
            k++;
        }
        size_t k1 = k; /* windows [k0, k1) */
        if (k1 - k0 >= 3 && (double)(k1 - k0 - 2) * (double)nw * dt >= o->static_s - 1e-9 &&
            r->n_seg < CALIB_IMU_MAX_SEG) {
            calib_imu_segment_t *s = &r->seg[r->n_seg++];
            s->i0 = (k0 + 1) * nw;
            s->i1 = (k1 - 1) * nw;
            double sa[3] = {0, 0, 0}, sg[3] = {0, 0, 0};
            for (size_t i = s->i0; i < s->i1; i++) {
                for (int a = 0; a < 3; a++) {
                    sa[a] += d->acc[i][a];
                    sg[a] += d->gyr[i][a];
                }
            }
            for (int a = 0; a < 3; a++) {
                s->acc[a] = sa[a] / (double)(s->i1 - s->i0);
                s->gyr[a] = sg[a] / (double)(s->i1 - s->i0);
            }
            r->static_time += (double)(s->i1 - s->i0) * dt;
        }
    }
    free(w);
    free(tmp);
    if (r->n_seg == 0) {
        snprintf(why, why_len, "moving: no still period of %.3g s in %.1f s", o->static_s, r->duration);
        return -1;
    }
    /* orientations */
    double cdir[CALIB_IMU_MAX_SEG][3];
    for (int i = 0; i < r->n_seg; i++) {
        int found = -1;
        for (int c = 0; c < r->n_orient && found < 0; c++) {
            if (angle_deg(cdir[c], r->seg[i].acc) < 20.0) {
                found = c;
            }
        }
        if (found < 0) {
            found = r->n_orient++;
            memset(cdir[found], 0, sizeof cdir[found]);
        }
        for (int a = 0; a < 3; a++) {
            cdir[found][a] += r->seg[i].acc[a];
        }
        r->seg[i].orient = found;
    }
    /* 2. gyro bias */
    double gsum[3] = {0, 0, 0}, wsum = 0.0;
    for (int i = 0; i < r->n_seg; i++) {
        double n = (double)(r->seg[i].i1 - r->seg[i].i0);
        for (int a = 0; a < 3; a++) {
            gsum[a] += n * r->seg[i].gyr[a];
        }
        wsum += n;
    }
    for (int a = 0; a < 3; a++) {
        r->cal.gyr_bias[a] = (float)(gsum[a] / wsum);
        double s = 0.0;
        for (int i = 0; i < r->n_seg; i++) {
            double e = r->seg[i].gyr[a] - gsum[a] / wsum;
            s += e * e;
        }
        r->gyr_seg_sd[a] = sqrt(s / (double)r->n_seg);
    }
    if (r->n_orient < o->min_orient) {
        snprintf(why, why_len, "too few orientations: %d distinct (of %d still periods), %d needed", r->n_orient,
                 r->n_seg, o->min_orient);
        return -1;
    }
    /* 3. accelerometer */
    r->misalign = r->n_orient >= 9 && r->n_seg >= 10;
    double mean_n = 0.0;
    for (int i = 0; i < r->n_seg; i++) {
        mean_n += norm3(r->seg[i].acc) / r->n_seg;
        double e = norm3(r->seg[i].acc) / o->gravity - 1.0;
        r->acc_raw_rms_g += e * e / r->n_seg;
        r->acc_raw_max_g = fmax(r->acc_raw_max_g, fabs(e));
    }
    r->acc_raw_rms_g = sqrt(r->acc_raw_rms_g);
    accctx_t ac = {r, o->gravity, r->misalign};
    double s0 = o->gravity / mean_n;
    double p0[9] = {0, 0, 0, s0, s0, s0, 0, 0, 0};
    calib_lm_problem_t pb = {r->misalign ? 9 : 6, (size_t)r->n_seg, acc_resid, &ac, NULL, NULL};
    calib_lm_result_t lr;
    int st = calib_lm_solve(&pb, p0, NULL, &lr);
    if (r->misalign && (!calib_lm_converged(st) || lr.singular)) {
        r->misalign = 0; /* the positions do not show the misalignment: scale only */
        ac.full = 0;
        pb.np = 6;
        st = calib_lm_solve(&pb, p0, NULL, &lr);
    }
    if (!calib_lm_converged(st)) {
        snprintf(why, why_len, "the accelerometer fit failed: %s", lr.msg);
        return -1;
    }
    r->acc_iter = lr.iterations;
    double M[9];
    acc_matrix(lr.p, ac.full, M);
    for (int a = 0; a < 3; a++) {
        r->cal.acc_offset[a] = (float)lr.p[a];
    }
    for (int i = 0; i < 9; i++) {
        r->cal.acc_m[i] = (float)M[i];
    }
    for (int i = 0; i < r->n_seg; i++) {
        double v[3] = {r->seg[i].acc[0] - lr.p[0], r->seg[i].acc[1] - lr.p[1], r->seg[i].acc[2] - lr.p[2]}, u[3];
        m3_mulv(M, v, u);
        double e = norm3(u) / o->gravity - 1.0;
        r->acc_rms_g += e * e / r->n_seg;
        r->acc_max_g = fmax(r->acc_max_g, fabs(e));
    }
    r->acc_rms_g = sqrt(r->acc_rms_g);

    /* 4. magnetometer */
    size_t nm = 0;
    const double *last = NULL;
    for (size_t i = 0; i < d->n; i++) {
        if (d->magv[i] && !(last && memcmp(last, d->mag[i], sizeof d->mag[i]) == 0)) {
            nm++;
            last = d->mag[i];
        }
    }
    if (!o->use_mag || nm == 0) {
        goto done;
    }
    size_t *idx = malloc(nm * sizeof *idx);
    if (idx == NULL) {
        snprintf(why, why_len, "out of memory");
        return -1;
    }
    size_t m = 0;
    last = NULL;
    for (size_t i = 0; i < d->n; i++) {
        if (d->magv[i] && !(last && memcmp(last, d->mag[i], sizeof d->mag[i]) == 0)) {
            idx[m++] = i;
            last = d->mag[i];
        }
    }
    if (m > MAG_MAX) { /* evenly thinned */
        for (size_t j = 0; j < MAG_MAX; j++) {
            idx[j] = idx[(size_t)((double)j * (double)m / MAG_MAX)];
        }
        m = MAG_MAX;
    }
    r->mag_n = m;
    double c0[3] = {0, 0, 0}, sc = 0.0;
    for (size_t j = 0; j < m; j++) {
        for (int a = 0; a < 3; a++) {
            c0[a] += d->mag[idx[j]][a] / (double)m;
        }
    }
    for (size_t j = 0; j < m; j++) {
        double v[3] = {d->mag[idx[j]][0] - c0[0], d->mag[idx[j]][1] - c0[1], d->mag[idx[j]][2] - c0[2]};
        sc += (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) / (double)m;
    }
    sc = sqrt(sc);
    double A[81] = {0}, b[9] = {0};
    for (size_t j = 0; j < m && sc > 0.0; j++) {
        double x = (d->mag[idx[j]][0] - c0[0]) / sc, y = (d->mag[idx[j]][1] - c0[1]) / sc,
               z = (d->mag[idx[j]][2] - c0[2]) / sc;
        double row[9] = {x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z};
        for (int a = 0; a < 9; a++) {
            b[a] += row[a];
            for (int c = 0; c < 9; c++) {
                A[9 * a + c] += row[a] * row[c];
            }
        }
    }
    double Q[9], hc[3], S0[9], h[3];
    int ok = sc > 0.0 && solve(A, b, 9) == 0;
    if (ok) {
        double Qn[9] = {b[0], b[3], b[4], b[3], b[1], b[5], b[4], b[5], b[2]}, Qi[9], lin[3] = {b[6], b[7], b[8]};
        ok = m3_inv(Qn, Qi) == 0;
        if (ok) {
            m3_mulv(Qi, lin, hc);
            for (int a = 0; a < 3; a++) {
                hc[a] = -hc[a];
            }
            double Qh[3];
            m3_mulv(Qn, hc, Qh);
            double kk = 1.0 + hc[0] * Qh[0] + hc[1] * Qh[1] + hc[2] * Qh[2];
            for (int i = 0; i < 9; i++) {
                Q[i] = Qn[i] / kk / (sc * sc);
            }
            for (int a = 0; a < 3; a++) {
                h[a] = c0[a] + sc * hc[a];
            }
            ok = kk > 0.0 && m3_sym_sqrt(Q, S0) == 0;
        }
    }
    if (!ok) {
        snprintf(why, why_len,
                 "too little magnetometer coverage: the %zu readings do not outline an ellipsoid "
                 "(turn the IMU through all directions)",
                 m);
        free(idx);
        return -1;
    }
    double B = 1.0 / cbrt(m3_det(S0));
    double pm[9] = {h[0], h[1], h[2], S0[0] * B, S0[4] * B, S0[8] * B, S0[1] * B, S0[2] * B, S0[5] * B};
    magctx_t mc = {(const double(*)[3])d->mag, idx, B};
    calib_lm_problem_t mp = {9, m, mag_resid, &mc, NULL, NULL};
    st = calib_lm_solve(&mp, pm, NULL, &lr);
    if (!calib_lm_converged(st)) {
        snprintf(why, why_len, "too little magnetometer coverage: the ellipsoid fit does not converge (%s)", lr.msg);
        free(idx);
        return -1;
    }
    r->mag_iter = lr.iterations;
    double S[9];
    mag_matrix(lr.p, S);
    mag_quality(d, idx, m, lr.p, S, r);
    free(idx);
    if (r->mag_min_eig < 0.1 || r->mag_bins < 13) {
        snprintf(why, why_len,
                 "too little magnetometer coverage: %d of 26 directions, smallest spread eigenvalue "
                 "%.3f (a sphere: 0.333; >= 13 and >= 0.1 needed): turn the IMU through all directions",
                 r->mag_bins, r->mag_min_eig);
        return -1;
    }
    for (int a = 0; a < 3; a++) {
        r->cal.mag_hard[a] = (float)lr.p[a];
    }
    for (int i = 0; i < 9; i++) {
        r->cal.mag_soft[i] = (float)S[i];
    }
    r->have_mag = 1;
done:
    if (fusion_cal_check(&r->cal) != FUSION_OK) {
        snprintf(why, why_len,
                 "the fitted calibration is outside the accepted ranges of fusion_cal.h "
                 "(a badly distorted sensor or a bad recording)");
        return -1;
    }
    return 0;
}

void calib_imu_report(const calib_imu_data_t *d, const calib_imu_opts_t *o, const calib_imu_result_t *r, FILE *fp)
{
    (void)o;
    fprintf(fp, "upright-calibrate imu: %zu samples, %.1f s at %.4g Hz; %d still periods (%.1f s) in %d orientations\n",
            d->n, r->duration, r->rate, r->n_seg, r->static_time, r->n_orient);
    if (r->n_seg > 0) {
        fprintf(fp, "%4s %9s %9s %6s %32s %8s\n", "#", "t0 [s]", "t1 [s]", "orient", "mean specific force [m/s^2]",
                "|f| [g]");
        for (int i = 0; i < r->n_seg; i++) {
            const calib_imu_segment_t *s = &r->seg[i];
            fprintf(fp, "%4d %9.2f %9.2f %6d %10.4f %10.4f %10.4f %8.5f\n", i, d->t[s->i0], d->t[s->i1 - 1], s->orient,
                    s->acc[0], s->acc[1], s->acc[2], norm3(s->acc) / o->gravity);
        }
    }
    if (r->n_orient == 0) {
        return;
    }
    fprintf(fp,
            "gyro bias [rad/s]: %.6e %.6e %.6e (spread of the still periods %.2e %.2e %.2e; includes the earth "
            "rate's projection, <= 7.3e-5, averaged over the positions)\n",
            (double)r->cal.gyr_bias[0], (double)r->cal.gyr_bias[1], (double)r->cal.gyr_bias[2], r->gyr_seg_sd[0],
            r->gyr_seg_sd[1], r->gyr_seg_sd[2]);
    if (r->acc_iter > 0) {
        fprintf(fp,
                "accelerometer: %s fitted (LM, %d iterations); norm residual over the still periods: rms %.5f g, "
                "max %.5f g (raw: rms %.5f g, max %.5f g)\n",
                r->misalign ? "offset + symmetric matrix (scale and misalignment)"
                            : "offset + scale (misalignment needs >= 9 orientations)",
                r->acc_iter, r->acc_rms_g, r->acc_max_g, r->acc_raw_rms_g, r->acc_raw_max_g);
    }
    if (r->have_mag) {
        fprintf(fp,
                "magnetometer: hard + soft iron (ellipsoid, LM %d iterations) on %zu readings; field %.3f uT, "
                "norm spread %.3f %% (raw %.2f %%); coverage %d of 26 directions, eigenvalue %.3f (sphere 0.333)\n",
                r->mag_iter, r->mag_n, r->mag_field, 100.0 * r->mag_spread, 100.0 * r->mag_raw_spread, r->mag_bins,
                r->mag_min_eig);
    } else if (r->acc_iter > 0) {
        fprintf(fp, "magnetometer: not calibrated (no readings, or --no-mag)\n");
    }
}

void calib_imu_comment(const calib_imu_result_t *r, char *buf, size_t n)
{
    snprintf(buf, n,
             "IMU calibration: %d still periods (%.1f s) in %d orientations of %.1f s\n"
             "accelerometer: %s; norm residual rms %.5f g, max %.5f g (raw max %.5f g)\n"
             "magnetometer: %s%.3f %% norm spread (raw %.2f %%), %d/26 directions, field %.2f uT\n",
             r->n_seg, r->static_time, r->n_orient, r->duration,
             r->misalign ? "offset + symmetric matrix" : "offset + scale", r->acc_rms_g, r->acc_max_g, r->acc_raw_max_g,
             r->have_mag ? "hard + soft iron, " : "not calibrated; ", 100.0 * r->mag_spread, 100.0 * r->mag_raw_spread,
             r->mag_bins, r->mag_field);
}

int calib_imu_write_plot_data(const calib_imu_data_t *d, const calib_imu_result_t *r, const char *dir)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/imu_segments.csv", dir);
    FILE *fp = fopen(path, "w");
    if (fp == NULL) {
        fprintf(stderr, "upright-calibrate: %s: cannot create\n", path);
        return -1;
    }
    fprintf(fp, "t0_s,t1_s,orient,ax,ay,az,norm_raw,norm_cal\n");
    double M[9], o[3];
    for (int i = 0; i < 9; i++) {
        M[i] = (double)r->cal.acc_m[i];
    }
    for (int a = 0; a < 3; a++) {
        o[a] = (double)r->cal.acc_offset[a];
    }
    for (int i = 0; i < r->n_seg; i++) {
        const calib_imu_segment_t *s = &r->seg[i];
        double v[3] = {s->acc[0] - o[0], s->acc[1] - o[1], s->acc[2] - o[2]}, u[3];
        m3_mulv(M, v, u);
        fprintf(fp, "%.4f,%.4f,%d,%.6f,%.6f,%.6f,%.6f,%.6f\n", d->t[s->i0], d->t[s->i1 - 1], s->orient, s->acc[0],
                s->acc[1], s->acc[2], norm3(s->acc), norm3(u));
    }
    fclose(fp);
    snprintf(path, sizeof path, "%s/imu_mag.csv", dir);
    fp = fopen(path, "w");
    if (fp == NULL) {
        fprintf(stderr, "upright-calibrate: %s: cannot create\n", path);
        return -1;
    }
    fprintf(fp, "mx,my,mz,cx,cy,cz\n");
    size_t step = d->n / 4000 + 1;
    double S[9], h[3];
    for (int i = 0; i < 9; i++) {
        S[i] = (double)r->cal.mag_soft[i];
    }
    for (int a = 0; a < 3; a++) {
        h[a] = (double)r->cal.mag_hard[a];
    }
    for (size_t i = 0; i < d->n; i += step) {
        if (!d->magv[i]) {
            continue;
        }
        double v[3] = {d->mag[i][0] - h[0], d->mag[i][1] - h[1], d->mag[i][2] - h[2]}, u[3];
        m3_mulv(S, v, u);
        fprintf(fp, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", d->mag[i][0], d->mag[i][1], d->mag[i][2], u[0], u[1], u[2]);
    }
    fclose(fp);
    return 0;
}
