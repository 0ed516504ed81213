/* SPDX-License-Identifier: Apache-2.0 */
/*
 * soak_main.c — upright-soak: a long closed-loop ride (a benchmark).
 *
 *   upright-soak [--hours H] [--seed N]
 *
 * The real fw_app_step() balances the simulated vehicle (sim_model.h) at
 * 500 Hz for H simulated hours (default 24) with the firmware as flashed
 * after the user's drift calibration (sim_calibrate_drift: a still
 * recording fitted; no parameter from the simulation's truth). The gyro drifts by eq. 17
 * (the IMU model's C1, C2, T) plus a temperature term: the temperature
 * follows a daily cycle of +-10 K with a slow random walk, at 2e-4 rad/s
 * per K on each axis (a consumer MEMS gyro's bias tempco, ~0.01 deg/s/K).
 * The rider leans (random commands of up to +-3 deg held 2..20 s), turns
 * (up to +-0.5 rad/s), pushes (10..25 N s at random moments) and rides over
 * rough ground now and then; the rider sways all the time.
 *
 * Prints: simulated hours, steps, wall time, the largest | |q| - 1 |, the
 * RMS and largest |fused - true| pitch, the stops (a stop ends the ride),
 * and whether the targets hold: | |q| - 1 | <= 1e-5, pitch RMS <= 0.3 deg,
 * zero stops. Exit status 0 when they hold, 1 when not, 2 on a usage error.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fw_app.h"
#include "sim_board.h"
#include "sim_model.h"
#include "sim_run.h"

#define DEG    (3.14159265358979323846 / 180.0)
#define TWO_PI 6.28318530717958647692
#define TEMPCO 2e-4 /* rad/s per K */

static int parse_num(const char *s, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || !end || end == s || *end || !(v >= lo && v <= hi)) return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    double hours = 24.0, seed_d = 1.0;
    for (int i = 1; i < argc; i += 2) { /* option, value */
        double *dst = NULL;
        double lo = 0.0, hi = 0.0;
        if (strcmp(argv[i], "--hours") == 0) {
            dst = &hours;
            lo = 1e-3;
            hi = 1000.0;
        } else if (strcmp(argv[i], "--seed") == 0) {
            dst = &seed_d;
            lo = 0.0;
            hi = 4294967295.0;
        }
        if (!dst || i + 1 >= argc || parse_num(argv[i + 1], lo, hi, dst) != 0 ||
            (dst == &seed_d && seed_d != floor(seed_d))) {
            fprintf(stderr, "usage: upright-soak [--hours 0.001..1000] [--seed 0..4294967295]\n");
            return 2;
        }
    }
    uint64_t seed = (uint64_t)seed_d;
    static sim_vehicle_t veh;
    static sim_imu_t imu;
    static sim_hall_t hall;
    static sim_board_t bd;
    static fw_app_t app;
    sim_params_t vp;
    sim_imu_params_t ip;
    sim_params_default(&vp);
    sim_imu_params_default(&ip);
    sim_vehicle_init(&veh, &vp);
    sim_imu_init(&imu, &ip, seed);
    fw_config_t cfg;
    fw_config_default(&cfg);
    /* the user's drift calibration of this IMU (sim_run.h), nothing from the truth */
    if (sim_calibrate_drift(&ip, seed, cfg.rate_hz, &cfg.fusion) != 0) {
        fprintf(stderr, "upright-soak: the drift calibration failed\n");
        return 2;
    }
    sim_board_init(&bd, 1);
    sim_board_enable_odometry(&bd, 90u);
    sim_hall_init(&hall, &veh, 90u, 0.02, seed);
    if (fw_app_init(&app, &cfg, &bd.board) != 0) {
        fprintf(stderr, "upright-soak: fw_app_init failed\n");
        return 2;
    }
    fw_app_command(&app, FW_CMD_ARM_REQUEST);

    const double dt = 1.0 / (double)cfg.rate_hz;
    const long nsteps = (long)(hours * 3600.0 / dt + 0.5);
    uint64_t rng = seed * 0x9E3779B97F4A7C15ULL + 99u;
    double sway = 0.0, a_sway = exp(-dt / 0.3), temp_walk = 0.0;
    double lean = 0.0, yaw = 0.0, next_cmd = 5.0, push_until = -1.0, push_f = 0.0, next_push = 30.0;
    double rough_until = -1.0, next_rough = 60.0;
    double tempco[3] = {TEMPCO, -TEMPCO, 0.7 * TEMPCO};
    double err2 = 0.0, err_max = 0.0, qn_max = 0.0;
    long n_err = 0, stops = 0;
    double t_stop = -1.0;
    int released = 0;
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1;
    clock_t c0 = clock();
    long k = 0;
    for (; k < nsteps; k++) {
        double t = (double)k * dt;
        uint32_t t_us = (uint32_t)((uint64_t)k * 2000u);
        if (released && t >= next_cmd) { /* the rider's next command */
            lean = (2.0 * sim_rand_uniform(&rng) - 1.0) * 3.0 * DEG;
            yaw = sim_rand_uniform(&rng) < 0.3 ? (2.0 * sim_rand_uniform(&rng) - 1.0) * 0.5 : 0.0;
            next_cmd = t + 2.0 + 18.0 * sim_rand_uniform(&rng);
        }
        fw_app_set_drive(&app, (float)lean, (float)yaw);
        if (released && t >= next_push) {
            push_f = (10.0 + 15.0 * sim_rand_uniform(&rng)) / 0.1 * (sim_rand_uniform(&rng) < 0.5 ? -1.0 : 1.0);
            push_until = t + 0.1;
            next_push = t + 20.0 + 100.0 * sim_rand_uniform(&rng);
        }
        if (released && t >= next_rough) {
            rough_until = t + 5.0 + 25.0 * sim_rand_uniform(&rng);
            next_rough = rough_until + 60.0 + 300.0 * sim_rand_uniform(&rng);
        }
        sway = a_sway * sway + sqrt(1.0 - a_sway * a_sway) * 5.0 * sim_rand_normal(&rng);
        in.tau_rider = released ? sway : 0.0;
        in.f_push = t < push_until ? push_f : 0.0;
        in.z_acc = t < rough_until ? 1.5 * sin(TWO_PI * 13.0 * t) + 1.0 * sim_rand_normal(&rng) : 0.0;

        hal_imu_sample_t smp;
        sim_imu_sample(&imu, &veh, &in, t_us, &smp);
        /* temperature: daily cycle + slow random walk [K from 25 C] */
        temp_walk += 0.002 * sim_rand_normal(&rng) * sqrt(dt);
        double dtemp = 10.0 * sin(TWO_PI * t / 86400.0) + temp_walk;
        for (int i = 0; i < 3; i++) smp.gyr[i] += (float)(tempco[i] * dtemp);
        sim_board_put_sample(&bd, &smp);
        hal_odometry_sample_t os;
        sim_hall_sample(&hall, t, t_us, &os);
        sim_board_put_odometry(&bd, &os);

        fw_app_step(&app);
        const fw_snapshot_t *sn = fw_app_snapshot(&app);
        int bal = sn->sup_state == CTL_SUP_BALANCING;
        if (bal && !released) {
            released = 1;
            in.held = 0;
        }
        if (released && !bal) {
            stops++;
            t_stop = t;
            break;
        }
        if (released) {
            double qn2 = 0.0;
            for (int i = 0; i < 4; i++) qn2 += (double)sn->q[i] * (double)sn->q[i];
            double qn = fabs(sqrt(qn2) - 1.0);
            if (qn > qn_max) qn_max = qn;
            double e = fabs((double)sn->pitch - veh.s.th) / DEG;
            err2 += e * e;
            n_err++;
            if (e > err_max) err_max = e;
        }
        in.enabled = bd.enabled;
        in.duty[0] = bd.enabled ? (double)bd.duty[0] : 0.0;
        in.duty[1] = bd.enabled ? (double)bd.duty[1] : 0.0;
        sim_vehicle_step(&veh, &in, dt);
        sim_hall_update(&hall, &veh, 0, t + dt, dt);
    }
    double wall = (double)(clock() - c0) / CLOCKS_PER_SEC;
    double rms = n_err ? sqrt(err2 / (double)n_err) : 0.0;
    int ok = released && stops == 0 && qn_max <= 1e-5 && rms <= 0.3;
    printf("soak: %.3f simulated h, %ld steps at %.0f Hz, %.1f s CPU (%.2f us/step)\n", (double)k * dt / 3600.0, k,
           (double)cfg.rate_hz, wall, k ? wall / (double)k * 1e6 : 0.0);
    printf("soak: max | |q| - 1 | = %.2e (target <= 1e-5)\n", qn_max);
    printf("soak: pitch error RMS %.3f deg, max %.3f deg (target RMS <= 0.3)\n", rms, err_max);
    printf("soak: stops %ld%s (target 0); final reason %u\n", stops, released ? "" : " (never balanced)",
           (unsigned)fw_app_snapshot(&app)->stop_reason);
    if (t_stop >= 0.0) printf("soak: stopped at %.1f s\n", t_stop);
    printf("soak: %s\n", ok ? "targets hold" : "TARGETS MISSED");
    return ok ? 0 : 1;
}
