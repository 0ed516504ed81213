/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_calib.c — the fits behind upright-calibrate (tools/calibrate):
 *   drift_exact      eq. 17 block means without noise: C1, C2, T to 1e-6
 *   drift_noise      consumer-MEMS noise (ICM-20948, 2.6e-4 rad/s/sqrt(Hz) at
 *                    500 Hz, 1 s blocks, 20 min): C1, C2 within 2 %, T within
 *                    5 %, each within 3 reported sigma, over 10 seeds; the
 *                    sigmas are honest (pull sd 0.5 .. 1.6)
 *   drift_scaled     a badly scaled case (C ~ 2e-5 rad/s, T ~ 2e4 s over
 *                    28 h of 10 s blocks): recovered (parameters 1e9 apart)
 *   drift_constant   no settling: not identified, the written model is the
 *                    mean with T = 30000 s; a slow ramp: T at its bound, the
 *                    reason says so; a rest long after the settling: C1 and
 *                    C2 not separable, not identified, the mean is C1 + C2
 *   drift_nan        a NaN block mean is refused with the block named
 *   allan_white      white noise: sigma(tau0) = the sample sigma, the ARW =
 *                    sigma / sqrt(rate) within 3 %, the slope -1/2, BI flagged
 *                    as an upper bound (the curve never turns up)
 *   allan_rrw        a rate random walk: sigma(tau) -> K sqrt(tau / 3); the
 *                    minimum is inside the curve: BI = min / 0.664
 *   mat3             symmetric eigen-decomposition and square root
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/tcase.h"
#include "calib_allan.h"
#include "calib_drift.h"
#include "calib_mat3.h"

static uint64_t g_s = 88172645463325252ull;
static double uni(void)
{
    g_s ^= g_s << 13;
    g_s ^= g_s >> 7;
    g_s ^= g_s << 17;
    return ((double)(g_s >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void)
{
    return sqrt(-2.0 * log(uni())) * cos(6.283185307179586 * uni());
}

/* blocks of width w over [0, n w) of eq. 17 plus noise of block sigma sb */
static void make_blocks(calib_block_t *b, size_t n, double w, double c1, double c2, double tau, double sb)
{
    for (size_t i = 0; i < n; i++) {
        b[i].a = (double)i * w;
        b[i].b = (double)(i + 1) * w;
        b[i].n = 500.0 * w;
        b[i].y = calib_drift_block_model(c1, c2, tau, b[i].a, b[i].b) + sb * gauss();
    }
}

static void t_drift_exact(void)
{
    static calib_block_t b[600];
    make_blocks(b, 600, 1.0, 8e-3, 4e-3, 120.0, 0.0);
    calib_drift_opts_t o;
    calib_drift_opts_default(&o, 600.0);
    calib_drift_fit_t f;
    char err[200];
    CHECK_EQ(calib_drift_fit(b, 600, &o, &f, err, sizeof err), 0);
    printf("drift_exact: C1 %.9e C2 %.9e T %.9g (%d iterations)\n", f.c1, f.c2, f.tau, f.iterations);
    CHECK(fabs(f.c1 / 8e-3 - 1) < 1e-6 && fabs(f.c2 / 4e-3 - 1) < 1e-6 && fabs(f.tau / 120.0 - 1) < 1e-6);
    CHECK(f.identified && f.use_c1 == f.c1 && f.use_tau == f.tau);
}

static void t_drift_noise(void)
{
    static calib_block_t b[1200];
    const double c1 = -6e-3, c2 = 5e-3, tau = 180.0, sb = 2.618e-4; /* 1 s mean of 2.6e-4 rad/s/sqrt(Hz) */
    double pull[3][10], worst[3] = {0, 0, 0};
    for (int s = 0; s < 10; s++) {
        make_blocks(b, 1200, 1.0, c1, c2, tau, sb);
        calib_drift_opts_t o;
        calib_drift_opts_default(&o, 1200.0);
        calib_drift_fit_t f;
        char err[200];
        CHECK_EQ(calib_drift_fit(b, 1200, &o, &f, err, sizeof err), 0);
        double rel[3] = {fabs(f.c1 / c1 - 1), fabs(f.c2 / c2 - 1), fabs(f.tau / tau - 1)};
        pull[0][s] = (f.c1 - c1) / f.s_c1;
        pull[1][s] = (f.c2 - c2) / f.s_c2;
        pull[2][s] = (f.tau - tau) / f.s_tau;
        for (int k = 0; k < 3; k++) {
            worst[k] = fmax(worst[k], rel[k]);
            CHECK(fabs(pull[k][s]) <= 3.0);
        }
        CHECK(rel[0] <= 0.02 && rel[1] <= 0.02 && rel[2] <= 0.05);
        CHECK(f.identified);
        CHECK(fabs(f.rms / sb - 1.0) < 0.1);
    }
    for (int k = 0; k < 3; k++) {
        double m = 0, v = 0;
        for (int s = 0; s < 10; s++) {
            m += pull[k][s] / 10;
        }
        for (int s = 0; s < 10; s++) {
            v += (pull[k][s] - m) * (pull[k][s] - m) / 9;
        }
        printf("drift_noise: %s worst relative error %.3f %%, pulls mean %.2f sd %.2f\n",
               k == 0   ? "C1"
               : k == 1 ? "C2"
                        : "T",
               100 * worst[k], m, sqrt(v));
        CHECK(sqrt(v) > 0.5 && sqrt(v) < 1.6);
    }
}

static void t_drift_scaled(void)
{
    static calib_block_t b[10000];
    make_blocks(b, 10000, 10.0, 2.0e-5, -3.0e-5, 2.0e4, 2e-7);
    calib_drift_opts_t o;
    calib_drift_opts_default(&o, 1e5);
    calib_drift_fit_t f;
    char err[200];
    CHECK_EQ(calib_drift_fit(b, 10000, &o, &f, err, sizeof err), 0);
    printf("drift_scaled: C1 %.5e +- %.1e, C2 %.5e +- %.1e, T %.6g +- %.2g\n", f.c1, f.s_c1, f.c2, f.s_c2, f.tau,
           f.s_tau);
    CHECK(f.identified);
    CHECK(fabs(f.c1 - 2.0e-5) <= 3 * f.s_c1 && fabs(f.c2 + 3.0e-5) <= 3 * f.s_c2 && fabs(f.tau - 2e4) <= 3 * f.s_tau);
    CHECK(fabs(f.tau / 2e4 - 1) < 0.05);
}

static void t_drift_constant(void)
{
    static calib_block_t b[300];
    make_blocks(b, 300, 1.0, 0.0, 3e-3, 100.0, 2.6e-4);
    calib_drift_opts_t o;
    calib_drift_opts_default(&o, 300.0);
    calib_drift_fit_t f;
    char err[200];
    CHECK_EQ(calib_drift_fit(b, 300, &o, &f, err, sizeof err), 0);
    printf("drift_constant: identified %d (%s); written C1 %g C2 %.5e +- %.1e T %g\n", f.identified, f.why, f.use_c1,
           f.use_c2, f.use_s_c2, f.use_tau);
    CHECK(!f.identified && f.why[0] != '\0');
    CHECK(f.use_c1 == 0.0 && f.use_tau == 30000.0 && f.use_s_c1 == 0.0 && f.use_s_tau == 0.0);
    CHECK(fabs(f.use_c2 - 3e-3) < 4 * f.use_s_c2 && f.use_s_c2 > 0.0 && f.use_s_c2 < 5e-5);
    /* a ramp of 1e-6 rad/s per s over 300 s: T far beyond the recording */
    for (int i = 0; i < 300; i++) {
        b[i].y = 1e-3 + 1e-6 * (b[i].a + 0.5) + 2e-5 * gauss();
    }
    CHECK_EQ(calib_drift_fit(b, 300, &o, &f, err, sizeof err), 0);
    printf("drift_constant: ramp: identified %d (%s)\n", f.identified, f.why);
    CHECK(!f.identified && (strstr(f.why, "upper bound") != NULL || strstr(f.why, "not determined") != NULL));
    /* a rest that starts long after the settling (t from 150 s, T = 10 s):
     * C1 and C2 cannot be told apart, only their sum */
    for (int i = 0; i < 300; i++) {
        b[i].a = 150.0 + (double)i;
        b[i].b = b[i].a + 1.0;
        b[i].y = calib_drift_block_model(1e-3, 2e-3, 10.0, b[i].a, b[i].b) + 1e-4 * gauss();
    }
    CHECK_EQ(calib_drift_fit(b, 300, &o, &f, err, sizeof err), 0);
    printf("drift_constant: late rest: identified %d (%s); C1 + C2 = %.4e\n", f.identified, f.why, f.use_c2);
    CHECK(!f.identified && fabs(f.use_c2 - 3e-3) < 3e-5 && f.use_c1 == 0.0);
}

static void t_drift_nan(void)
{
    static calib_block_t b[100];
    make_blocks(b, 100, 1.0, 1e-3, 1e-3, 30.0, 1e-4);
    b[42].y = (double)NAN;
    calib_drift_opts_t o;
    calib_drift_opts_default(&o, 100.0);
    calib_drift_fit_t f;
    char err[200];
    CHECK_EQ(calib_drift_fit(b, 100, &o, &f, err, sizeof err), -1);
    printf("drift_nan: %s\n", err);
    CHECK(strstr(err, "block 42") != NULL && strstr(err, "not finite") != NULL);
    CHECK_EQ(calib_drift_fit(b, 5, &o, &f, err, sizeof err), -1);
    CHECK(strstr(err, "at least 8") != NULL);
}

static void t_allan_white(void)
{
    size_t n = 200000;
    float *x = malloc(n * sizeof *x);
    double sig = 5.8e-3, fs = 500.0;
    for (size_t i = 0; i < n; i++) {
        x[i] = (float)(0.01 + sig * gauss());
    }
    calib_allan_t a;
    CHECK_EQ(calib_allan(x, n, 1, 1.0 / fs, &a), 0);
    printf("allan_white: %d points, adev(tau0) %.4e (sigma %.4e), ARW %.4e (expected %.4e) from %d points, BI %.3e "
           "at %g s, at end %d\n",
           a.n, a.adev[0], sig, a.arw, sig / sqrt(fs), a.arw_points, a.bias_inst, a.bi_tau, a.bi_at_end);
    CHECK(fabs(a.adev[0] / sig - 1) < 0.01);
    CHECK(fabs(a.arw / (sig / sqrt(fs)) - 1) < 0.03 && !a.arw_fallback && a.arw_points >= 8);
    for (int i = 0; i + 1 < a.n && a.tau[i + 1] * 200 < (double)n / fs; i++) { /* >= 200 intervals */
        double slope = log(a.adev[i + 1] / a.adev[i]) / log(2.0);
        CHECK(fabs(slope + 0.5) < 0.1);
    }
    CHECK(a.bi_at_end);
    x[77] = NAN;
    CHECK_EQ(calib_allan(x, n, 1, 1.0 / fs, &a), -1);
    CHECK_EQ(calib_allan(x, 10, 1, 1.0 / fs, &a), -1);
    free(x);
}

static void t_allan_rrw(void)
{
    size_t n = 1000000;
    float *x = malloc(n * sizeof *x);
    double fs = 100.0, sig = 2e-3, K = 2e-5; /* rate random walk K [rad/s/sqrt(s)] */
    double w = 0.0;
    for (size_t i = 0; i < n; i++) {
        w += K * sqrt(1.0 / fs) * gauss();
        x[i] = (float)(w + sig * gauss());
    }
    calib_allan_t a;
    CHECK_EQ(calib_allan(x, n, 1, 1.0 / fs, &a), 0);
    int imin = 0;
    for (int i = 0; i < a.n; i++) {
        if (a.tau[i] * 9 <= (double)n / fs && a.adev[i] < a.adev[imin]) {
            imin = i;
        }
    }
    /* from tau ~ 150 s the random walk dominates: adev ~ K sqrt(tau / 3) (60 intervals) */
    int k = 0;
    while (k < a.n && a.tau[k] < 150.0) {
        k++;
    }
    double expect = sqrt(K * K * a.tau[k] / 3.0 + sig * sig / fs / a.tau[k]);
    printf("allan_rrw: adev(%g s) %.3e, expected %.3e; minimum %.3e at %g s, BI %.3e, at end %d\n", a.tau[k], a.adev[k],
           expect, a.adev[imin], a.tau[imin], a.bias_inst, a.bi_at_end);
    CHECK(fabs(a.adev[k] / expect - 1) < 0.25);
    CHECK(!a.bi_at_end && fabs(a.bias_inst - a.adev[imin] / 0.664) < 1e-15 && a.bi_tau == a.tau[imin]);
    free(x);
}

static void t_mat3(void)
{
    for (int it = 0; it < 200; it++) {
        double B[9], A[9], Bt[9];
        for (int i = 0; i < 9; i++) {
            B[i] = gauss();
        }
        m3_transpose(B, Bt);
        m3_mul(Bt, B, A); /* symmetric positive (semi)definite */
        for (int i = 0; i < 3; i++) {
            A[4 * i] += 0.1;
        }
        double e[3], V[9], S[9], S2[9], VtV[9], Vt[9];
        m3_sym_eig(A, e, V);
        m3_transpose(V, Vt);
        m3_mul(Vt, V, VtV);
        double err = 0.0, orth = 0.0;
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                double r = 0.0;
                for (int k = 0; k < 3; k++) {
                    r += V[3 * i + k] * e[k] * V[3 * j + k];
                }
                err = fmax(err, fabs(r - A[3 * i + j]));
                orth = fmax(orth, fabs(VtV[3 * i + j] - (i == j)));
            }
        }
        CHECK(err < 1e-12 * (1.0 + fabs(e[0]) + fabs(e[1]) + fabs(e[2])) && orth < 1e-12);
        CHECK_EQ(m3_sym_sqrt(A, S), 0);
        m3_mul(S, S, S2);
        for (int i = 0; i < 9; i++) {
            CHECK(fabs(S2[i] - A[i]) < 1e-10 * (1.0 + fabs(A[i])));
            CHECK(fabs(S[i] - S[3 * (i % 3) + i / 3]) < 1e-12); /* symmetric */
        }
    }
    double neg[9] = {1, 0, 0, 0, -1, 0, 0, 0, 1}, S[9], Ai[9], I[9];
    CHECK_EQ(m3_sym_sqrt(neg, S), -1);
    double A[9] = {2, 1, 0, 1, 3, 1, 0, 1, 4};
    CHECK_EQ(m3_inv(A, Ai), 0);
    m3_mul(A, Ai, I);
    for (int i = 0; i < 9; i++) {
        CHECK(fabs(I[i] - (i % 4 == 0)) < 1e-14);
    }
    double z[9] = {0};
    CHECK_EQ(m3_inv(z, Ai), -1);
}

int main(int argc, char **argv)
{
    static const struct tcase cases[] = {{"drift_exact", t_drift_exact},   {"drift_noise", t_drift_noise},
                                         {"drift_scaled", t_drift_scaled}, {"drift_constant", t_drift_constant},
                                         {"drift_nan", t_drift_nan},       {"allan_white", t_allan_white},
                                         {"allan_rrw", t_allan_rrw},       {"mat3", t_mat3}};
    return tcase_main(cases, sizeof cases / sizeof cases[0], argc, argv);
}
