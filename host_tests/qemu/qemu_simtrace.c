/* SPDX-License-Identifier: Apache-2.0 */
/*
 * qemu_simtrace.c — upright-qemu-simtrace: a closed-loop simulated ride
 * for the emulated-MCU tests.
 *
 *   upright-qemu-simtrace TRACE.csv SNAP.csv [--seconds S] [--seed N]
 *
 * The project's vehicle + IMU model (hal/sim/sim_model.h) drives the real
 * fw_app_step() on the host through the in-memory sim_board, with the
 * configuration the emulation image uses (fw_config_default, fusion =
 * fusion_settings_default, 500 Hz) and the same arming policy as its --arm
 * (FW_CMD_ARM_REQUEST after every step that ends DISARMED). The rider holds
 * the vehicle upright until the supervisor balances, then sways (random
 * torque) and pushes once at 4 s.
 *   TRACE.csv: every IMU sample the step read (t_s, gyr, acc, mag; mag nan
 *     when not new), floats printed with 9 significant digits, so
 *     upright-trace2bin gives the emulated MCU exactly these bits.
 *   SNAP.csv: per step what the step decided: t_us, supervisor state, stop
 *     reason, motors enabled, duty left/right (%a, exact).
 * The emulated image replaying TRACE.csv with --arm --snap-out must make the
 * same decisions bit for bit (host_tests/qemu/qemu_test.py simloop).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_app.h"
#include "sim_board.h"
#include "sim_model.h"

int main(int argc, char **argv)
{
    double seconds = 8.0;
    uint64_t seed = 11u;
    const char *trace_path = NULL, *snap_path = NULL;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--seconds") == 0 && k + 1 < argc) {
            seconds = atof(argv[++k]);
        } else if (strcmp(argv[k], "--seed") == 0 && k + 1 < argc) {
            seed = strtoull(argv[++k], NULL, 10);
        } else if (!trace_path) {
            trace_path = argv[k];
        } else if (!snap_path) {
            snap_path = argv[k];
        } else {
            trace_path = NULL;
            break;
        }
    }
    if (!trace_path || !snap_path || !(seconds > 0.5 && seconds < 600.0)) {
        fprintf(stderr, "usage: upright-qemu-simtrace TRACE.csv SNAP.csv [--seconds S] [--seed N]\n");
        return 2;
    }
    FILE *tr = fopen(trace_path, "w");
    FILE *sn = fopen(snap_path, "w");
    if (!tr || !sn) {
        perror("upright-qemu-simtrace");
        return 1;
    }

    static sim_board_t bd;
    static fw_app_t app;
    static fw_config_t cfg;
    sim_params_t vp;
    sim_imu_params_t ip;
    sim_vehicle_t veh;
    sim_imu_t imu;
    sim_params_default(&vp);
    sim_imu_params_default(&ip);
    sim_vehicle_init(&veh, &vp);
    sim_imu_init(&imu, &ip, seed);
    fw_config_default(&cfg);
    fusion_settings_default(&cfg.fusion);
    cfg.rate_hz = 500.0f;
    cfg.fusion.rate_hz = cfg.rate_hz;
    sim_board_init(&bd, 0);
    if (fw_app_init(&app, &cfg, &bd.board) != 0) {
        fprintf(stderr, "upright-qemu-simtrace: fw_app_init failed\n");
        return 1;
    }
    const double dt = 1.0 / 500.0;
    const long n = (long)(seconds / dt + 0.5);
    uint64_t rng = seed * 0x9E3779B97F4A7C15ull + 1u;
    double sway = 0.0;
    const double a_sway = exp(-dt / 0.3);
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1;
    int released = 0;
    fprintf(tr, "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n");
    fprintf(sn, "t_us,state,reason,enabled,duty_l,duty_r\n");
    long balancing = 0;
    for (long k = 0; k < n; k++) {
        const double t = (double)k * dt;
        const uint32_t t_us = (uint32_t)k * 2000u;
        sway = a_sway * sway + sqrt(1.0 - a_sway * a_sway) * 5.0 * sim_rand_normal(&rng);
        in.tau_rider = released ? sway : 0.0;
        in.f_push = (t >= 4.0 && t < 4.1) ? 100.0 : 0.0;
        hal_imu_sample_t s;
        sim_imu_sample(&imu, &veh, &in, t_us, &s);
        /* what the CSV round trip gives: 9 significant digits are exact for
         * binary32, and t_s -> t_us rounds back to the same microsecond */
        fprintf(tr, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", t, (double)s.gyr[0], (double)s.gyr[1], (double)s.gyr[2],
                (double)s.acc[0], (double)s.acc[1], (double)s.acc[2]);
        if (s.flags & HAL_IMU_MAG_VALID) {
            fprintf(tr, ",%.9g,%.9g,%.9g\n", (double)s.mag[0], (double)s.mag[1], (double)s.mag[2]);
        } else {
            fprintf(tr, ",nan,nan,nan\n");
        }
        s.flags &= HAL_IMU_MAG_VALID; /* the CSV carries only this flag */
        s.t_us = t_us;
        sim_board_put_sample(&bd, &s);
        fw_app_step(&app);
        const fw_snapshot_t *p = fw_app_snapshot(&app);
        fprintf(sn, "%u,%u,%u,%u,%a,%a\n", (unsigned)t_us, (unsigned)p->sup_state, (unsigned)p->stop_reason,
                (unsigned)p->motors_enabled, (double)p->cmd[0], (double)p->cmd[1]);
        if (p->sup_state == CTL_SUP_BALANCING) {
            balancing++;
            if (!released) {
                released = 1;
                in.held = 0;
            }
        }
        if (p->sup_state == CTL_SUP_DISARMED) fw_app_command(&app, FW_CMD_ARM_REQUEST);
        in.enabled = bd.enabled;
        in.duty[0] = bd.enabled ? (double)bd.duty[0] : 0.0;
        in.duty[1] = bd.enabled ? (double)bd.duty[1] : 0.0;
        sim_vehicle_step(&veh, &in, dt);
    }
    const int bad = ferror(tr) || ferror(sn);
    if (fclose(tr) != 0 || fclose(sn) != 0 || bad) {
        fprintf(stderr, "upright-qemu-simtrace: write error\n");
        return 1;
    }
    printf("upright-qemu-simtrace: %ld steps, %ld balancing, fallen %d, final state %u reason %u\n", n, balancing,
           veh.fallen, (unsigned)fw_app_snapshot(&app)->sup_state, (unsigned)fw_app_snapshot(&app)->stop_reason);
    return 0;
}
