/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-bench-step — host time per fusion_step() call.
 *
 *   upright-bench-step [--6d] [--rows N] [--passes P] TRACE
 *
 * Loads up to N rows (default all, at most BENCH_MAX_ROWS) of a trace CSV
 * (trace_csv.h) into memory, then runs P passes (default 5) of fusion_init +
 * fusion_step over all rows, timing only the step loop with CLOCK_MONOTONIC.
 * Prints "key=value" lines: rows, passes, mode, rate_hz, ns_per_step_min,
 * ns_per_step_median, and a checksum of the final attitude (keeps the work
 * observable). The rate is derived like upright-replay (median timestamp
 * difference of the first rows). For instruction counts run it under
 * valgrind --tool=callgrind --toggle-collect=fusion_step with --passes 1
 * (upright-bench does). Exit 2 on bad input.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fusion.h"
#include "trace_csv.h"

#define BENCH_MAX_ROWS   400000
#define BENCH_MAX_PASSES 50

static trace_csv_t g_rd;
static fusion_sample_t g_x[BENCH_MAX_ROWS];
static fusion_t g_f;

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    int six_d = 0;
    long max_rows = BENCH_MAX_ROWS, passes = 5;
    const char *path = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--6d") == 0) {
            six_d = 1;
        } else if (strcmp(argv[i], "--rows") == 0 && i + 1 < argc) {
            max_rows = strtol(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--passes") == 0 && i + 1 < argc) {
            passes = strtol(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--help") == 0) {
            puts("usage: upright-bench-step [--6d] [--rows N] [--passes P] TRACE");
            return 0;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "upright-bench-step: unknown option '%s'\n", argv[i]);
            return 2;
        } else {
            path = argv[i];
        }
    }
    if (path == NULL || max_rows < 2 || max_rows > BENCH_MAX_ROWS || passes < 1 || passes > BENCH_MAX_PASSES) {
        fputs("usage: upright-bench-step [--6d] [--rows N (2..400000)] [--passes P (1..50)] TRACE\n", stderr);
        return 2;
    }
    if (trace_csv_open(&g_rd, path) != 0) {
        fprintf(stderr, "upright-bench-step: %s\n", trace_csv_error(&g_rd));
        return 2;
    }
    long n = 0;
    int rc;
    while (n < max_rows && (rc = trace_csv_next(&g_rd)) == TRACE_CSV_ROW) {
        const hal_imu_sample_t *h = trace_csv_sample(&g_rd);
        fusion_sample_t *x = &g_x[n++];
        x->t_us = h->t_us;
        memcpy(x->gyr, h->gyr, sizeof x->gyr);
        memcpy(x->acc, h->acc, sizeof x->acc);
        memcpy(x->mag, h->mag, sizeof x->mag);
        x->mag_valid = (h->flags & HAL_IMU_MAG_VALID) ? 1 : 0;
    }
    if (n < max_rows && rc == TRACE_CSV_ERR) {
        fprintf(stderr, "upright-bench-step: %s\n", trace_csv_error(&g_rd));
        return 2;
    }
    int has_mag = trace_csv_has_mag(&g_rd);
    trace_csv_close(&g_rd);

    fusion_settings_t s;
    fusion_settings_default(&s);
    if (six_d || !has_mag) {
        s.use_mag = 0;
    }
    uint32_t d[64];
    int nd = 0;
    for (long i = 1; i < n && nd < 64; i++) {
        d[nd++] = g_x[i].t_us - g_x[i - 1].t_us;
    }
    qsort(d, (size_t)nd, sizeof d[0], cmp_u32);
    if (nd > 0 && d[nd / 2] > 0) {
        double r = 1e6 / (double)d[nd / 2];
        if (r >= 20.0 && r <= 4000.0) {
            s.rate_hz = (float)r;
        }
    }
    double per[BENCH_MAX_PASSES];
    uint32_t flags_or = 0;
    for (long p = 0; p < passes; p++) {
        if (fusion_init(&g_f, &s) != FUSION_OK) {
            fprintf(stderr, "upright-bench-step: fusion_init rejected the settings\n");
            return 2;
        }
        double t0 = now_ns();
        for (long i = 0; i < n; i++) {
            flags_or |= fusion_step(&g_f, &g_x[i]);
        }
        double t1 = now_ns();
        per[p] = (t1 - t0) / (double)n;
    }
    qsort(per, (size_t)passes, sizeof per[0], cmp_d);
    float q[4];
    fusion_get_quat(&g_f, q);
    printf("rows=%ld\npasses=%ld\nmode=%s\nrate_hz=%.6g\nns_per_step_min=%.1f\nns_per_step_median=%.1f\n"
           "checksum=%.9g\nflags_seen=0x%x\n",
           n, passes, s.use_mag ? "9d" : "6d", (double)s.rate_hz, per[0], per[passes / 2],
           (double)(q[0] + 2.0f * q[1] + 3.0f * q[2] + 4.0f * q[3]), (unsigned)flags_or);
    return 0;
}
