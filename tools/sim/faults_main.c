/* SPDX-License-Identifier: Apache-2.0 */
/*
 * faults_main.c — upright-faults: the fault campaign (sim_faults.h).
 *
 *   upright-faults [--seed N] [--list] [SCENARIO...]
 *
 * Runs the named scenarios (all without names) and prints per scenario the
 * expected and observed outcome, detection time, time to motors off, the
 * steps from the stop to motors off, the largest pitch estimate error and
 * the recovery time. Exit status 0 when every scenario passed, 1 when one
 * failed, 2 on a usage error.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_faults.h"

static int usage(void)
{
    fprintf(stderr, "usage: upright-faults [--seed N] [--list] [SCENARIO...]\n");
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

int main(int argc, char **argv)
{
    unsigned long long seed = 1;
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
        if (fx_run(idx[k], (uint64_t)seed, &r) != 0) {
            fprintf(stderr, "upright-faults: %s: setup failed\n", fx_name(idx[k]));
            return 2;
        }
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
