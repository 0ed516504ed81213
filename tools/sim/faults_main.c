/* SPDX-License-Identifier: Apache-2.0 */
/*
 * faults_main.c — upright-faults: the fault campaign (sim_faults.h).
 *
 *   upright-faults [--seed N] [--list] [--trace-dir DIR] [SCENARIO...]
 *
 * Runs the named scenarios (all without names) and prints per scenario the
 * expected and observed outcome, detection time, time to motors off, the
 * steps from the stop to motors off, the largest pitch estimate error and
 * the recovery time. Exit status 0 when every scenario passed, 1 when one
 * failed, 2 on a usage error.
 * --trace-dir DIR also writes DIR/SCENARIO.upti per scenario: every IMU
 * sample the firmware was given, in step order (hal_trace.h "UPTI", the
 * emulated MCU's input; tools/bench/qemu-faults-bench replays them there).
 * The files are written as every host tool writes (out_file.h); an I/O
 * error exits 1, a path that must not be written 2.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "out_file.h"
#include "sim_faults.h"
#include "trace_bin.h"

static int usage(void)
{
    fprintf(stderr, "usage: upright-faults [--seed N] [--list] [--trace-dir DIR] [SCENARIO...]\n");
    return 2;
}

static void print_ms(double s)
{
    if (s < 0.0) {
        printf(" %8s", "-");
    } else {
        printf(" %8.1f", s * 1e3);
    }
}

/* --trace-dir: one UPTI file per scenario, fed by the campaign's IMU tap. */
typedef struct {
    out_file_t of;
    trace_bin_t tb;
    int failed;
} trace_out_t;

static void trace_tap(void *ctx, const hal_imu_sample_t *s)
{
    trace_out_t *t = ctx;
    if (!t->failed && trace_bin_write_in(&t->tb, s) != 0) t->failed = 1;
}

static int trace_open(trace_out_t *t, const char *dir, const char *name)
{
    char path[OUT_FILE_PATH_MAX];
    memset(t, 0, sizeof *t);
    int n = snprintf(path, sizeof path, "%s/%s.upti", dir, name);
    if (n < 0 || (size_t)n >= sizeof path) {
        fprintf(stderr, "upright-faults: --trace-dir: path too long\n");
        return 2;
    }
    int rc = out_file_open(&t->of, path, NULL, 0);
    if (rc != OUT_FILE_OK) {
        fprintf(stderr, "upright-faults: --trace-dir: %s\n", out_file_error(&t->of));
        return rc == OUT_FILE_REFUSED ? 2 : 1;
    }
    if (trace_bin_begin(&t->tb, t->of.fp, path, TRACE_BIN_KIND_IN) != 0) {
        fprintf(stderr, "upright-faults: --trace-dir: %s\n", trace_bin_error(&t->tb));
        out_file_abort(&t->of);
        return 1;
    }
    fx_set_imu_tap(trace_tap, t);
    return 0;
}

static int trace_close(trace_out_t *t)
{
    fx_set_imu_tap(NULL, NULL);
    if (t->failed || trace_bin_end(&t->tb) != 0) {
        fprintf(stderr, "upright-faults: --trace-dir: %s\n", trace_bin_error(&t->tb));
        out_file_abort(&t->of);
        return 1;
    }
    if (out_file_commit(&t->of) != OUT_FILE_OK) {
        fprintf(stderr, "upright-faults: --trace-dir: %s\n", out_file_error(&t->of));
        return 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    unsigned long long seed = 1;
    const char *trace_dir = NULL;
    int first = 1;
    for (; first < argc && argv[first][0] == '-'; first++) {
        if (strcmp(argv[first], "--list") == 0) {
            for (int i = 0; i < fx_count(); i++) printf("%-22s %s\n", fx_name(i), fx_what(i));
            return 0;
        }
        if (strcmp(argv[first], "--seed") == 0 && first + 1 < argc) {
            char *end = NULL;
            errno = 0;
            seed = strtoull(argv[++first], &end, 10);
            if (errno || !end || *end || argv[first][0] == '-' || argv[first][0] == '\0') {
                fprintf(stderr, "upright-faults: --seed needs a whole number, not '%s'\n", argv[first]);
                return 2;
            }
            continue;
        }
        if (strcmp(argv[first], "--trace-dir") == 0 && first + 1 < argc && argv[first + 1][0] != '\0') {
            trace_dir = argv[++first];
            continue;
        }
        return usage();
    }
    int idx[64], n = 0;
    if (first == argc) {
        for (int i = 0; i < fx_count() && n < 64; i++) idx[n++] = i;
    }
    for (int a = first; a < argc; a++) {
        int i = fx_find(argv[a]);
        if (i < 0) {
            fprintf(stderr, "upright-faults: no scenario '%s' (--list shows them)\n", argv[a]);
            return 2;
        }
        if (n < 64) idx[n++] = i;
    }
    printf("%-20s %-8s %-8s %8s %8s %5s %8s %8s %6s  %s\n", "scenario", "expect", "observed", "detect_ms", "off_ms",
           "steps", "err_deg", "recov_ms", "reason", "result");
    int failed = 0;
    for (int k = 0; k < n; k++) {
        fx_result_t r;
        static trace_out_t tr;
        int trc = trace_dir ? trace_open(&tr, trace_dir, fx_name(idx[k])) : 0;
        if (trc != 0) return trc;
        if (fx_run(idx[k], (uint64_t)seed, &r) != 0) {
            fprintf(stderr, "upright-faults: %s: setup failed\n", fx_name(idx[k]));
            if (trace_dir) {
                fx_set_imu_tap(NULL, NULL);
                out_file_abort(&tr.of);
            }
            return 2;
        }
        if (trace_dir && (trc = trace_close(&tr)) != 0) return trc;
        printf("%-20s %-8s %-8s", fx_name(idx[k]), fx_outcome_name(r.expected), fx_outcome_name(r.observed));
        print_ms(r.detect_s);
        print_ms(r.off_s);
        printf(" %5u %8.3f", r.steps_to_off > 99999u ? 99999u : r.steps_to_off, r.max_err_deg);
        print_ms(r.recover_s);
        printf(" %6d  %s%s\n", r.stop_reason, r.pass ? "PASS" : "FAIL: ", r.why);
        failed += !r.pass;
    }
    printf("%d passed, %d failed\n", n - failed, failed);
    return failed ? 1 : 0;
}
