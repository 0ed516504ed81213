/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-sim — closed-loop simulation of the balancing vehicle driving the
 * real firmware step. See sim_run.h for the scenarios and metrics.
 *
 *   upright-sim [--scenario NAME|all] [--source fused|true|gyro|accel|all]
 *               [--seed N] [--seeds N] [--csv-dir DIR] [--png DIR]
 *               [--duration S] [--speed-model 0..3] [--no-odometry] [--list]
 *   --trace-dir DIR: also write DIR/SCENARIO.csv, the IMU trace of the
 *   fused-pitch run with the wheel speed and the truth (sim_run.h,
 *   trace_path), for upright-replay and upright-eval.
 *   --lean-deg D: the lean scenario's step size (default 5; 0.5..25).
 *   --no-odometry: the board has no wheel sensors (hal_board_t.odometry
 *   NULL): the speed loop uses the ctl.speed_model estimate. Default: hall
 *   sensors (90 edges/rev), speed loop on the measured wheel speed.
 *   The table is for --seed (default 1); the fused/true ISE ratio target is
 *   checked on the ISE pooled over --seeds seeds (default 15) from --seed.
 *   upright-sim --bench [--steps N]   instructions per fw_app_step (callgrind)
 *
 * Numbers on the command line are checked in full (num_parse.h): a value
 * that is not a number or is out of range is a usage error.
 * Exit status: 0 when every target holds, 1 when one does not, 2 on usage.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ctl_supervisor.h"
#include "fw_app.h"
#include "num_parse.h"
#include "paramload.h"
#include "sim_board.h"
#include "sim_model.h"
#include "sim_run.h"

static void usage(void)
{
    fprintf(stderr, "usage: upright-sim [--scenario NAME|all] [--source fused|true|gyro|accel|all] [--seed N]\n"
                    "                   [--seeds N] [--speed-model 0..3] [--no-odometry] [--duration S]\n"
                    "                   [--csv-dir DIR] [--png DIR] [--params FILE] [--trace-dir DIR] [--lean-deg D]\n"
                    "                   [--list]\n"
                    "       upright-sim --bench [--steps N]\n");
}

/* --params FILE: the parameter file (paramload.h) on the firmware's
 * configuration of every run: fusion.*, cal.*, sys.*, ctl.*, sup.*. */
static int apply_params(void *ctx, struct fw_config *cfg)
{
    paramload_t pl = {&cfg->fusion, &cfg->cal, cfg, NULL, 0, 0};
    char err[600];
    if (paramload_file(&pl, (const char *)ctx, err, sizeof err) != 0) {
        fprintf(stderr, "upright-sim: %s\n", err);
        return -1;
    }
    return 0;
}

/* Number options: usage error (exit 2) with the reason unless V is a whole
 * number / a finite number in [lo, hi]. */
static int opt_u64(const char *opt, const char *v, uint64_t lo, uint64_t hi, uint64_t *out)
{
    int rc = num_parse_u64(v, lo, hi, out);
    if (rc != NUM_OK) {
        fprintf(stderr, "upright-sim: %s '%s': %s (an integer %llu..%llu)\n", opt, v, num_parse_what(rc),
                (unsigned long long)lo, (unsigned long long)hi);
        return -1;
    }
    return 0;
}

static int opt_double(const char *opt, const char *v, double lo, double hi, double *out)
{
    int rc = num_parse_double(v, lo, hi, out);
    if (rc != NUM_OK || !(*out > 0.0)) {
        fprintf(stderr, "upright-sim: %s '%s': %s (seconds, > 0, <= %g)\n", opt, v,
                rc != NUM_OK ? num_parse_what(rc) : "out of range", hi);
        return -1;
    }
    return 0;
}

#define SIM_MAX_STEPS      100000000ull /* 55 h at 500 Hz */
#define SIM_MAX_DURATION_S 1e6          /* 5e8 steps at 500 Hz: fits a long */

static int find_scenario(const char *s)
{
    for (int i = 0; i < SIM_SC_COUNT; i++) {
        if (strcmp(s, sim_scenario_name(i)) == 0) return i;
    }
    return -1;
}

static int find_source(const char *s)
{
    for (int i = 0; i < SIM_SRC_COUNT; i++) {
        if (strcmp(s, sim_source_name(i)) == 0) return i;
    }
    return -1;
}

/* Inner benchmark: run the standing-still scenario (fused pitch). Only
 * fw_app_step is collected by callgrind (--toggle-collect). */
static int bench_inner(long steps)
{
    sim_options_t o;
    sim_options_default(&o);
    o.duration_s = (double)steps / 500.0;
    sim_metrics_t m;
    if (sim_run(SIM_SC_STILL, SIM_SRC_FUSED, &o, &m) != 0) {
        fprintf(stderr, "upright-sim: bench run failed\n");
        return 1;
    }
    printf("bench-inner: %ld steps, state %s\n", steps, ctl_sup_state_name((unsigned)m.final_state));
    return 0;
}

/* The simulated board's HAL callbacks (tools/sim/sim_board.c). Toggling
 * collection on their entry and exit leaves them out of the count: they are
 * the simulation's bookkeeping, not firmware, and differ on every target. */
static const char k_board_toggles[] =
    "--toggle-collect=imu_read --toggle-collect=motor_set --toggle-collect=motor_enable "
    "--toggle-collect=clk_now --toggle-collect=clk_wait --toggle-collect=clk_cycles "
    "--toggle-collect=wd_kick --toggle-collect=gpio_write --toggle-collect=gpio_read "
    "--toggle-collect=power_read --toggle-collect=odo_read";

/* Runs the inner benchmark under callgrind; total instructions in fw_app_step
 * (without the board's HAL callbacks when exclude_board). */
static double callgrind_total(const char *self, long steps, int exclude_board)
{
    char out[256], cmd[1536];
    snprintf(out, sizeof out, "/tmp/upright-sim-callgrind.%d.%ld.%d.out", (int)getpid(), steps, exclude_board);
    snprintf(cmd, sizeof cmd,
             "valgrind --tool=callgrind --toggle-collect=fw_app_step %s --callgrind-out-file=%s "
             "'%s' --bench-inner %ld >/dev/null 2>&1",
             exclude_board ? k_board_toggles : "", out, self, steps);
    if (system(cmd) != 0) {
        fprintf(stderr, "upright-sim: valgrind failed (is valgrind installed?): %s\n", cmd);
        return -1.0;
    }
    FILE *f = fopen(out, "r");
    if (!f) {
        fprintf(stderr, "upright-sim: no callgrind output %s\n", out);
        return -1.0;
    }
    char line[512];
    double total = -1.0;
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "totals:", 7) == 0 || strncmp(line, "summary:", 8) == 0) {
            total = strtod(strchr(line, ':') + 1, NULL);
        }
    }
    fclose(f);
    remove(out);
    if (total < 0.0) fprintf(stderr, "upright-sim: no totals in callgrind output\n");
    return total;
}

/* Instructions per fw_app_step: the average over a run (start-up, fusion
 * initialisation and arming included) and the marginal cost of a
 * balancing step (difference of two run lengths), with and without the
 * simulated board's HAL callbacks. The target (issue 3) is for the
 * firmware's own work: step + fusion + supervisor + control. */
static int bench(const char *self, long steps)
{
    long short_steps = 1000; /* 2 s: initialised and balancing by then */
    if (steps < 2 * short_steps) steps = 2 * short_steps;
    double v[2][2]; /* [exclude_board][short, long] */
    for (int x = 0; x < 2; x++) {
        v[x][0] = callgrind_total(self, short_steps, x);
        v[x][1] = callgrind_total(self, steps, x);
        if (v[x][0] < 0.0 || v[x][1] < 0.0) return 1;
    }
    printf("bench: fw_app_step, host x86-64, valgrind --tool=callgrind --toggle-collect=fw_app_step, "
           "%ld steps of the still scenario (fused pitch)\n",
           steps);
    double avg[2], bal[2];
    for (int x = 0; x < 2; x++) {
        avg[x] = v[x][1] / (double)steps;
        bal[x] = (v[x][1] - v[x][0]) / (double)(steps - short_steps);
        printf("bench: %-58s average %.1f, balancing steps (%ld..%ld) %.1f instructions/step\n",
               x ? "firmware only (step + fusion + supervisor + control):"
                 : "with the simulated board's HAL callbacks:",
               avg[x], short_steps, steps, bal[x]);
    }
    /* a benchmark: it prints the figure and the target's verdict; it fails
     * only when it could not measure */
    int ok = bal[1] <= 2000.0 && avg[1] <= 2000.0;
    printf("bench: target firmware step <= 2000 instructions (issue 3): %s\n", ok ? "met" : "MISSED");
    return bal[1] > 0.0 && avg[1] > 0.0 ? 0 : 1;
}

static void print_header(void)
{
    printf("%-14s %-6s %9s %9s %9s %11s %8s %8s %7s %8s %8s %-11s %-9s\n", "scenario", "pitch", "max|p|deg", "settle_s",
           "oversh_%", "ISE_rad2s", "ISE/true", "dist_m", "vmax", "perr_rms", "perr_max", "stop", "state");
}

static void fmt_opt(char *buf, size_t n, double v, const char *f)
{
    if (v < 0.0)
        snprintf(buf, n, "-");
    else if (v >= 1e8)
        snprintf(buf, n, "never");
    else
        snprintf(buf, n, f, v);
}

int main(int argc, char **argv)
{
    int sc_sel = -1, src_sel = -1;
    const char *csv_dir = NULL, *png_dir = NULL;
    uint64_t seed = 1;
    long steps = 5000;
    int do_bench = 0;
    double duration = 0.0;
    int nseeds = 15;
    int speed_model = -1;
    int no_odo = 0;
    const char *params = NULL;
    const char *trace_dir = NULL;
    double lean_deg = 5.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--scenario") && v) {
            i++;
            if (strcmp(v, "all") != 0 && (sc_sel = find_scenario(v)) < 0) {
                fprintf(stderr, "upright-sim: unknown scenario '%s' (see --list)\n", v);
                return 2;
            }
        } else if (!strcmp(a, "--source") && v) {
            i++;
            if (strcmp(v, "all") != 0 && (src_sel = find_source(v)) < 0) {
                fprintf(stderr, "upright-sim: unknown source '%s'\n", v);
                return 2;
            }
        } else if (!strcmp(a, "--seed") && v) {
            if (opt_u64(a, argv[++i], 0, UINT64_MAX, &seed) != 0) return 2;
        } else if (!strcmp(a, "--csv-dir") && v) {
            csv_dir = argv[++i];
        } else if (!strcmp(a, "--png") && v) {
            png_dir = argv[++i];
            csv_dir = png_dir;
        } else if (!strcmp(a, "--steps") && v) {
            uint64_t n;
            if (opt_u64(a, argv[++i], 1, SIM_MAX_STEPS, &n) != 0) return 2;
            steps = n < 100 ? 100 : (long)n;
        } else if (!strcmp(a, "--speed-model") && v) {
            uint64_t n;
            if (opt_u64(a, argv[++i], 0, 3, &n) != 0) {
                fprintf(stderr, "upright-sim: --speed-model 0..3 (ctl_balance.h CTL_SPEED_*)\n");
                return 2;
            }
            speed_model = (int)n;
        } else if (!strcmp(a, "--params") && v) {
            params = argv[++i];
            static fw_config_t check;
            fw_config_default(&check);
            if (apply_params((void *)params, &check) != 0) return 2;
        } else if (!strcmp(a, "--trace-dir") && v) {
            trace_dir = argv[++i];
        } else if (!strcmp(a, "--lean-deg") && v) {
            char *end = NULL;
            lean_deg = strtod(argv[++i], &end);
            if (end == v || *end != '\0' || !(lean_deg >= 0.5 && lean_deg <= 25.0)) {
                fprintf(stderr, "upright-sim: --lean-deg: 0.5..25 (degrees), got '%s'\n", v);
                return 2;
            }
        } else if (!strcmp(a, "--no-odometry")) {
            no_odo = 1;
        } else if (!strcmp(a, "--seeds") && v) {
            uint64_t n;
            if (opt_u64(a, argv[++i], 1, 10000, &n) != 0) return 2;
            nseeds = (int)n;
        } else if (!strcmp(a, "--duration") && v) {
            if (opt_double(a, argv[++i], 0.0, SIM_MAX_DURATION_S, &duration) != 0) return 2;
        } else if (!strcmp(a, "--bench")) {
            do_bench = 1;
        } else if (!strcmp(a, "--bench-inner")) {
            uint64_t n = (uint64_t)steps;
            if (v && opt_u64(a, v, 1, SIM_MAX_STEPS, &n) != 0) return 2;
            return bench_inner((long)n);
        } else if (!strcmp(a, "--list")) {
            for (int s = 0; s < SIM_SC_COUNT; s++) printf("%-14s %s\n", sim_scenario_name(s), sim_scenario_what(s));
            return 0;
        } else {
            usage();
            return 2;
        }
    }
    if (do_bench) {
        return bench(argv[0], steps);
    }

    int fails = 0;
    print_header();
    for (int s = 0; s < SIM_SC_COUNT; s++) {
        if (sc_sel >= 0 && s != sc_sel) continue;
        sim_metrics_t mm[SIM_SRC_COUNT];
        int have[SIM_SRC_COUNT] = {0};
        for (int src = 0; src < SIM_SRC_COUNT; src++) {
            /* The ratio needs the true-pitch run too. */
            if (src_sel >= 0 && src != src_sel && !(src == SIM_SRC_TRUE && src_sel == SIM_SRC_FUSED)) continue;
            sim_options_t o;
            sim_options_default(&o);
            o.seed = seed;
            o.duration_s = duration;
            o.speed_model = speed_model;
            o.no_odometry = no_odo;
            o.config_hook = params ? apply_params : NULL;
            o.config_ctx = (void *)params;
            o.lean_deg = lean_deg;
            char path[512], tpath[512];
            if (csv_dir) {
                snprintf(path, sizeof path, "%s/%s_%s.csv", csv_dir, sim_scenario_name(s), sim_source_name(src));
                o.csv_path = path;
            }
            if (trace_dir && src == SIM_SRC_FUSED) {
                int n = snprintf(tpath, sizeof tpath, "%s/%s.csv", trace_dir, sim_scenario_name(s));
                if (n < 0 || (size_t)n >= sizeof tpath) {
                    fprintf(stderr, "upright-sim: --trace-dir: path too long\n");
                    return 2;
                }
                o.trace_path = tpath;
            }
            int rc = sim_run(s, (sim_source_t)src, &o, &mm[src]);
            if (rc != 0) {
                fprintf(stderr, "upright-sim: %s/%s: run failed (%d)\n", sim_scenario_name(s), sim_source_name(src),
                        rc);
                fails++;
                continue;
            }
            have[src] = 1;
        }
        for (int src = 0; src < SIM_SRC_COUNT; src++) {
            if (!have[src]) continue;
            const sim_metrics_t *m = &mm[src];
            char st[16], ov[16], ratio[16];
            fmt_opt(st, sizeof st, m->settle_s, "%.3f");
            fmt_opt(ov, sizeof ov, m->overshoot_pct, "%.1f");
            if (have[SIM_SRC_TRUE] && mm[SIM_SRC_TRUE].ise > 0.0) {
                snprintf(ratio, sizeof ratio, "%.3f", m->ise / mm[SIM_SRC_TRUE].ise);
            } else {
                snprintf(ratio, sizeof ratio, "-");
            }
            printf("%-14s %-6s %9.2f %9s %9s %11.3e %8s %8.2f %7.2f %8.3f %8.3f %-11s %-9s\n", sim_scenario_name(s),
                   sim_source_name(src), m->max_pitch_deg, st, ov, m->ise, ratio, m->distance_m, m->max_speed,
                   m->pitch_err_rms_deg, m->pitch_err_max_deg, ctl_sup_reason_name((unsigned)m->stop_reason),
                   ctl_sup_state_name((unsigned)m->final_state));
        }
        /* ISE ratio pooled over seeds seed..seed+nseeds-1 (one seed's ISE of
         * a few 0.1 deg is a noisy statistic). */
        double pooled = -1.0;
        if (have[SIM_SRC_FUSED] && have[SIM_SRC_TRUE] && !sim_scenario_expect_stop(s)) {
            double f = mm[SIM_SRC_FUSED].ise, t = mm[SIM_SRC_TRUE].ise;
            for (int k = 1; k < nseeds; k++) {
                sim_options_t o;
                sim_options_default(&o);
                o.seed = seed + (uint64_t)k;
                o.duration_s = duration;
                o.speed_model = speed_model;
                o.no_odometry = no_odo;
                o.config_hook = params ? apply_params : NULL;
                o.config_ctx = (void *)params;
                o.lean_deg = lean_deg;
                sim_metrics_t a, b;
                if (sim_run(s, SIM_SRC_FUSED, &o, &a) == 0 && sim_run(s, SIM_SRC_TRUE, &o, &b) == 0) {
                    f += a.ise;
                    t += b.ise;
                }
            }
            pooled = t > 0.0 ? f / t : -1.0;
            printf("  ISE fused/true pooled over %d seed(s): %.3f\n", nseeds, pooled);
        }
        /* Targets with the fused pitch in the loop. */
        if (have[SIM_SRC_FUSED]) {
            const sim_metrics_t *m = &mm[SIM_SRC_FUSED];
            int ok = m->nonfinite_cmds == 0 && m->enabled_not_balancing == 0 && m->steps_to_off == 0;
            if (m->expect_stop) {
                ok = ok && m->t_stop >= 0.0 && m->final_state != CTL_SUP_BALANCING;
            } else {
                ok = ok && m->t_stop < 0.0 && m->final_state == CTL_SUP_BALANCING && !m->fallen;
                if (pooled >= 0.0) ok = ok && pooled <= 1.10;
            }
            if (s == SIM_SC_LEAN) {
                printf("  lean: overshoot beyond the commanded lean %.1f %%\n", m->overshoot_cmd_pct);
                ok = ok && m->settle_s <= 1.0 && m->overshoot_pct <= 30.0 && m->overshoot_cmd_pct <= 30.0;
            }
            if (s == SIM_SC_PUSH) ok = ok && m->max_pitch_deg <= 10.0 && m->settle_s <= 1.5;
            if (s == SIM_SC_SLOPE) {
                printf("  slope: %s, distance %.3f m, final speed %.3f m/s, max speed %.3f m/s\n",
                       no_odo ? "no odometry (model speed)" : "wheel odometry", m->distance_m, m->final_speed,
                       m->max_speed);
            }
            if (s == SIM_SC_TURN) {
                printf("  turn: mean yaw rate %.3f rad/s for a 1.000 rad/s command\n", m->yaw_rate_mean);
                ok = ok && fabs(m->yaw_rate_mean - 1.0) <= 0.15;
            }
            printf("  -> %s: %s\n", sim_scenario_name(s), ok ? "targets met" : "TARGET MISSED");
            fails += !ok;
        }
    }
    if (png_dir) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/plot_sim.py' '%s'", UPRIGHT_SIM_SRC_DIR, png_dir);
        if (system(cmd) != 0) {
            fprintf(stderr, "upright-sim: plotting failed: %s\n", cmd);
            fails++;
        }
    }
    return fails ? 1 : 0;
}
