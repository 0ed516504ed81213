/* SPDX-License-Identifier: Apache-2.0 */
/* sim_run.c — closed-loop scenarios and metrics. See sim_run.h. */
#include "sim_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calib_drift.h"
#include "fw_app.h"
#include "sim_board.h"

#define DEG            (3.14159265358979323846 / 180.0)
#define SETTLE_DWELL_S 0.5 /* settled = inside the band for this long */

static const char *const k_names[SIM_SC_COUNT] = {"still",         "lean",   "push",        "slope",       "rough",
                                                  "sensor_faults", "pickup", "sensor_dead", "pickup_tilt", "turn"};
static const char *const k_what[SIM_SC_COUNT] = {
    "rider standing still (sway only)",
    "rider leans +5 deg (2.0 s), 0 (3.5 s), -5 deg (5.0 s), 0 (6.5 s)",
    "30 N*s push at the hips, 3.0 s",
    "5 deg slope from the start",
    "rough ground: 11-24 Hz vertical vibration (~3 m/s^2) and a restless rider (10 N*m sway)",
    "NaN (3.0 s), inf (3.5 s), stuck 10 ms (4.0 s), dropout 10 ms (5.0 s), bus timeout (5.5 s)",
    "lifted level at 3.0 s (wheels in the air): must stop",
    "IMU outputs NaN for good from 3.0 s: must stop",
    "lifted by the handle at 3.0 s and tilted to 30 deg: must stop",
    "turn: yaw-rate command 1 rad/s with a 3 deg lean, 2.0 .. 5.0 s"};
static const double k_duration[SIM_SC_COUNT] = {8.0, 8.0, 7.0, 8.0, 8.0, 7.0, 5.0, 5.0, 5.0, 7.0};
static const char *const k_src[SIM_SRC_COUNT] = {"fused", "true", "gyro", "accel"};

const char *sim_scenario_name(int sc)
{
    return sc >= 0 && sc < SIM_SC_COUNT ? k_names[sc] : "?";
}
const char *sim_scenario_what(int sc)
{
    return sc >= 0 && sc < SIM_SC_COUNT ? k_what[sc] : "?";
}
const char *sim_source_name(int src)
{
    return src >= 0 && src < SIM_SRC_COUNT ? k_src[src] : "?";
}
int sim_scenario_expect_stop(int sc)
{
    return sc == SIM_SC_PICKUP || sc == SIM_SC_SENSOR_DEAD || sc == SIM_SC_PICKUP_TILT;
}

void sim_options_default(sim_options_t *o)
{
    memset(o, 0, sizeof *o);
    o->seed = 1;
    o->lean_deg = 5.0;
    o->push_ns = 30.0;
    o->slope_deg = 5.0;
    o->speed_model = -1;
    o->hall_cpr = 90u;
    o->hall_noise = 0.02;
    o->odo_fault_s = 1e9;
}

typedef struct run_ctx {
    sim_vehicle_t veh;
    sim_imu_t imu;
    sim_source_t src;
    double dt;
    double gyro_pitch;
    int gyro_init;
    float fused_pitch; /* last fusion pitch (logged) */
} run_ctx_t;

/* Substitute estimators for the comparison (fw_config_t.pitch_source). */
static int pitch_source(void *ctx, const fusion_sample_t *x, float fused_pitch, float fused_rate, float *pitch,
                        float *rate)
{
    run_ctx_t *c = ctx;
    c->fused_pitch = fused_pitch;
    switch (c->src) {
    case SIM_SRC_TRUE:
        *pitch = (float)c->veh.s.th;
        *rate = (float)c->veh.s.thd;
        return 0;
    case SIM_SRC_GYRO:
        if (!c->gyro_init) {
            c->gyro_pitch = (double)fused_pitch;
            c->gyro_init = 1;
        } else {
            c->gyro_pitch += (double)x->gyr[1] * c->dt;
        }
        *pitch = (float)c->gyro_pitch;
        *rate = x->gyr[1];
        return 0;
    case SIM_SRC_ACCEL:
        *pitch = (float)atan2(-(double)x->acc[0], (double)x->acc[2]);
        *rate = x->gyr[1];
        return 0;
    default:
        *pitch = fused_pitch;
        *rate = fused_rate;
        return 0;
    }
}

enum {
    F_NONE,
    F_NAN,
    F_INF,
    F_STUCK,
    F_DROP,
    F_BUS
};

static int fault_at(int sc, double t)
{
    if (sc == SIM_SC_SENSOR_DEAD) {
        return t >= 3.0 ? F_NAN : F_NONE;
    }
    if (sc != SIM_SC_SENSOR_FAULTS) {
        return F_NONE;
    }
    if (t >= 3.0 && t < 3.006) return F_NAN;   /* 3 samples */
    if (t >= 3.5 && t < 3.502) return F_INF;   /* 1 sample */
    if (t >= 4.0 && t < 4.010) return F_STUCK; /* 5 samples (10 ms: shorter than the stuck-sensor limit) */
    if (t >= 5.0 && t < 5.010) return F_DROP;  /* 5 samples */
    if (t >= 5.5 && t < 5.504) return F_BUS;   /* 2 samples */
    return F_NONE;
}

static double lean_at(int sc, double t, double lean)
{
    if (sc == SIM_SC_TURN) return (t >= 2.0 && t < 5.0) ? 3.0 * DEG : 0.0;
    if (sc != SIM_SC_LEAN) return 0.0;
    if (t >= 2.0 && t < 3.5) return lean;
    if (t >= 5.0 && t < 6.5) return -lean;
    return 0.0;
}

int sim_calibrate_drift(const sim_imu_params_t *ip, uint64_t seed, float rate_hz, fusion_settings_t *fs)
{
    /* the last unit calibrated (the scenarios run the same unit many times) */
    static sim_imu_params_t last_ip;
    static uint64_t last_seed;
    static float last_rate, last_model[3][3];
    static int have_last;
    if (have_last && last_seed == seed && last_rate == rate_hz && memcmp(&last_ip, ip, sizeof *ip) == 0) {
        for (int i = 0; i < 3; i++) {
            fs->drift_c1[i] = last_model[i][0];
            fs->drift_c2[i] = last_model[i][1];
            fs->drift_tau_s[i] = last_model[i][2];
        }
        return 0;
    }
    enum {
        N_BLK = 600
    }; /* 1 s blocks: 10 minutes */
    static calib_block_t blk[3][N_BLK];
    sim_params_t vp;
    sim_params_default(&vp);
    static sim_vehicle_t v;
    static sim_imu_t imu;
    sim_vehicle_init(&v, &vp);
    sim_imu_init(&imu, ip, seed * 0x9E3779B97F4A7C15ULL + 0xCA1Bu); /* another recording of the same unit */
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1; /* on the bench, still and upright, from power-on */
    const long per = (long)((double)rate_hz + 0.5);
    const double dt_us = 1e6 / (double)rate_hz;
    for (int b = 0; b < N_BLK; b++) {
        double sum[3] = {0.0, 0.0, 0.0};
        for (long k = 0; k < per; k++) {
            hal_imu_sample_t smp;
            v.t = (double)(b * per + k) / (double)rate_hz; /* the model's clock: time since power-on */
            sim_imu_sample(&imu, &v, &in, (uint32_t)((double)(b * per + k) * dt_us + 0.5), &smp);
            for (int i = 0; i < 3; i++) sum[i] += (double)smp.gyr[i];
        }
        for (int i = 0; i < 3; i++) {
            blk[i][b].a = (double)b;
            blk[i][b].b = (double)b + 1.0;
            blk[i][b].y = sum[i] / (double)per;
            blk[i][b].n = (double)per;
        }
    }
    calib_drift_opts_t opt;
    calib_drift_opts_default(&opt, (double)N_BLK);
    for (int i = 0; i < 3; i++) {
        calib_drift_fit_t fit;
        char err[200];
        if (calib_drift_fit(blk[i], N_BLK, &opt, &fit, err, sizeof err) != 0) {
            fprintf(stderr, "sim: drift calibration, axis %d: %s\n", i, err);
            return -1;
        }
        fs->drift_c1[i] = last_model[i][0] = (float)fit.use_c1;
        fs->drift_c2[i] = last_model[i][1] = (float)fit.use_c2;
        fs->drift_tau_s[i] = last_model[i][2] = (float)fit.use_tau;
        if (getenv("UPRIGHT_SIM_CAL_VERBOSE")) {
            fprintf(stderr, "sim: drift %d: C1 %.5f C2 %.5f T %.1f (model %.5f %.5f %.1f)\n", i, fit.use_c1, fit.use_c2,
                    fit.use_tau, ip->drift_c1[i], ip->drift_c2[i], ip->drift_tau[i]);
        }
    }
    last_ip = *ip;
    last_seed = seed;
    last_rate = rate_hz;
    have_last = 1;
    return 0;
}

int sim_run(int sc, sim_source_t src, const sim_options_t *o, sim_metrics_t *m)
{
    if (sc < 0 || sc >= SIM_SC_COUNT || (int)src < 0 || src >= SIM_SRC_COUNT || !o || !m || o->odo_fault < 0 ||
        o->odo_fault >= SIM_ODO_COUNT || (!o->no_odometry && o->hall_cpr == 0u)) {
        return -1;
    }
    static run_ctx_t rc; /* large: keep off the stack */
    static sim_hall_t hall;
    static sim_board_t bd;
    static fw_app_t app;
    memset(&rc, 0, sizeof rc);
    memset(m, 0, sizeof *m);
    m->settle_s = -1.0;
    m->overshoot_pct = -1.0;
    m->t_release = m->t_stop = m->t_event = -1.0;
    m->expect_stop = sim_scenario_expect_stop(sc);

    sim_params_t vp;
    sim_params_default(&vp);
    if (sc == SIM_SC_SLOPE) vp.slope = o->slope_deg * DEG;
    /* the pitch that holds the vehicle at a steady speed on this ground: the
     * body balances the axle torque that holds the wheels against the slope */
    double th_eq =
        asin((vp.body_mass + vp.wheel_mass) * vp.wheel_radius * sin(vp.slope) / (vp.body_mass * vp.body_com_h));
    sim_imu_params_t ip;
    sim_imu_params_default(&ip);
    sim_vehicle_init(&rc.veh, &vp);
    sim_imu_init(&rc.imu, &ip, o->seed);
    rc.src = src;

    fw_config_t cfg;
    fw_config_default(&cfg);
    if (src != SIM_SRC_FUSED || o->csv_path) { /* fused + CSV: pass-through, to log the fused pitch */
        cfg.pitch_source = pitch_source;
        cfg.pitch_source_ctx = &rc;
    }
    /* Calibrated as a user would calibrate it: a still recording of this
     * IMU, the drift model fitted (sim_calibrate_drift). */
    if (sim_calibrate_drift(&ip, o->seed, cfg.rate_hz, &cfg.fusion) != 0) {
        return -2;
    }
    if (o->speed_model >= 0) cfg.ctl.speed_model = (uint32_t)o->speed_model;
    if (o->config_hook != NULL && o->config_hook(o->config_ctx, &cfg) != 0) return -4;
    sim_board_init(&bd, 1);
    if (!o->no_odometry) sim_board_enable_odometry(&bd, o->hall_cpr);
    sim_hall_init(&hall, &rc.veh, o->no_odometry ? 1u : o->hall_cpr, o->hall_noise, o->seed);
    if (fw_app_init(&app, &cfg, &bd.board) != 0) {
        return -2;
    }
    rc.dt = 1.0 / (double)cfg.rate_hz;
    double dt = rc.dt;
    fw_app_command(&app, FW_CMD_ARM_REQUEST);

    FILE *csv = NULL;
    if (o->csv_path) {
        csv = fopen(o->csv_path, "w");
        if (!csv) return -3;
        fprintf(csv, "t,pitch_true_deg,pitch_est_deg,setpoint_deg,lean_deg,duty_l,duty_r,state,reason,"
                     "x,v_true,v_est,motors,fused_deg,fusion_flags,odo_valid\n");
    }

    FILE *trace = NULL;
    if (o->trace_path) {
        trace = fopen(o->trace_path, "w");
        if (!trace) {
            if (csv) fclose(csv);
            return -3;
        }
        fprintf(trace,
                "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,wheel_v,"
                "gt_qw,gt_qx,gt_qy,gt_qz,moving,gt_pitch_deg,gt_v,gt_acc,gt_yaw_rate,lifted,gt_bx,gt_by,gt_bz\n");
    }

    uint64_t drng = o->seed * 0x2545F4914F6CDD1DULL + 77u; /* disturbances: same for every source */
    double sway = 0.0, a_sway = exp(-dt / 0.3);
    double sway_sigma = sc == SIM_SC_ROUGH ? 10.0 : 5.0;
    double ph[3] = {2.1, 0.7, 4.4};
    /* Event times are relative to the end of the fusion's still period. */
    double shift = (double)cfg.fusion.init_time_s - 0.5;
    if (shift < 0.0) shift = 0.0;
    double t_eval = 1.8 + shift;
    double dur = o->duration_s > 0.0 ? o->duration_s : k_duration[sc];
    long nsteps = (long)(dur / dt + 0.5);
    if (o->duration_s <= 0.0) nsteps += (long)(shift / dt + 0.5);
    int released = 0, lifted = 0, was_bal = 0, off_pending = 0;
    uint32_t off_count = 0;
    long bal_steps = 0, meas_steps = 0;
    double x_rel = 0.0, lean_prev = 0.0, hand0 = 0.0;
    hal_imu_sample_t last = {0};
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1;
    /* lean-step tracking */
    double step_t = -1.0, step_d = 0.0, st_settle = 1e9, st_in_since = -1.0, st_over = 0.0;
    double worst_settle = -1.0, worst_over = -1.0, st_over_cmd = 0.0, worst_over_cmd = -1.0;
    int step_from_neutral = 0;
    double push_last_out = -1.0;
    double yaw_sum = 0.0, err2 = 0.0;
    long yaw_n = 0, err_n = 0;
    if (sc == SIM_SC_PUSH || sc == SIM_SC_PICKUP || sc == SIM_SC_PICKUP_TILT || sc == SIM_SC_SENSOR_DEAD ||
        sc == SIM_SC_SENSOR_FAULTS) {
        m->t_event = 3.0 + shift;
    }

    for (long k = 0; k < nsteps; k++) {
        double t = (double)k * dt;
        double te = t - shift; /* event clock */
        uint32_t t_us = (uint32_t)k * (uint32_t)(1e6 * dt + 0.5);
        double lean = lean_at(sc, te, o->lean_deg * DEG);
        double yaw_cmd = (sc == SIM_SC_TURN && te >= 2.0 && te < 5.0) ? 1.0 : 0.0;
        fw_app_set_drive(&app, (float)lean, (float)yaw_cmd);

        /* Disturbances. */
        sway = a_sway * sway + sqrt(1.0 - a_sway * a_sway) * sway_sigma * sim_rand_normal(&drng);
        in.tau_rider = released && !lifted ? sway : 0.0;
        in.f_push = (sc == SIM_SC_PUSH && te >= 3.0 && te < 3.1) ? o->push_ns / 0.1 : 0.0;
        in.z_acc = 0.0;
        if (sc == SIM_SC_ROUGH && released) {
            in.z_acc = 1.5 * sin(2 * 3.14159265358979 * 11.0 * t + ph[0]) +
                       1.5 * sin(2 * 3.14159265358979 * 17.3 * t + ph[1]) +
                       1.5 * sin(2 * 3.14159265358979 * 23.9 * t + ph[2]) + 1.0 * sim_rand_normal(&drng);
        }
        if ((sc == SIM_SC_PICKUP || sc == SIM_SC_PICKUP_TILT) && te >= 3.0) {
            if (!lifted) {
                lifted = 1;
                hand0 = rc.veh.s.th;
                for (int i = 0; i < 2; i++) rc.veh.s.wspin[i] = rc.veh.s.xd / vp.wheel_radius - rc.veh.s.thd;
            }
            double u = te - 3.0;
            in.lifted = 1;
            double target = sc == SIM_SC_PICKUP_TILT ? 30.0 * DEG : hand0;
            in.hand_pitch = hand0 + (u < 1.0 ? u : 1.0) * (target - hand0);
            in.lift_acc = u < 0.3 ? 3.0 : (u < 0.6 ? -3.0 : 0.0);
            if (u >= 0.6) rc.veh.s.zd = 0.0;
        }

        /* IMU sample (computed outside the firmware step), faults. */
        hal_imu_sample_t smp;
        sim_imu_sample(&rc.imu, &rc.veh, &in, t_us, &smp);
        int f = fault_at(sc, te);
        bd.imu_status = HAL_OK;
        if (f == F_NAN) smp.gyr[1] = NAN;
        if (f == F_INF) smp.acc[2] = INFINITY;
        if (f == F_STUCK) {
            memcpy(smp.gyr, last.gyr, sizeof smp.gyr);
            memcpy(smp.acc, last.acc, sizeof smp.acc);
        } else {
            last = smp;
        }
        if (f == F_BUS) bd.imu_status = HAL_E_TIMEOUT;
        if (f == F_DROP) {
            bd.t_us = t_us;
            bd.imu_fresh = 0;
        } else {
            sim_board_put_sample(&bd, &smp);
        }

        /* Wheel odometry (hall sensors), faults. */
        if (!o->no_odometry) {
            hal_odometry_sample_t os;
            sim_hall_sample(&hall, t, t_us, &os);
            int of = te >= o->odo_fault_s ? o->odo_fault : SIM_ODO_OK;
            bd.odo_status = of == SIM_ODO_ERROR ? HAL_E_IO : HAL_OK;
            if (of == SIM_ODO_NAN) os.wheel_speed[0] = os.wheel_speed[1] = NAN;
            if (of == SIM_ODO_RANGE) {
                os.wheel_speed[0] = os.wheel_speed[1] = 1e4f;
                os.ticks[0] += 100000u;
            }
            if (of != SIM_ODO_STUCK) {
                sim_board_put_odometry(&bd, &os);
            } else {
                bd.odo_fresh = 1; /* the frozen driver hands out its last reading again */
            }
        }

        if (trace) {
            /* what the firmware measures: the wheel-centre speed r (mean wheel rate + pitch rate) */
            double wv = (double)NAN;
            if (!o->no_odometry && bd.odo_status == HAL_OK && bd.odo_fresh) {
                wv = vp.wheel_radius *
                     (0.5 * ((double)bd.odo.wheel_speed[0] + (double)bd.odo.wheel_speed[1]) + (double)smp.gyr[1]);
            }
            double nan = (double)NAN, cz = cos(0.5 * rc.veh.s.psi), sz = sin(0.5 * rc.veh.s.psi);
            double cy = cos(0.5 * rc.veh.s.th), sy = sin(0.5 * rc.veh.s.th);
            const double *mg = (smp.flags & HAL_IMU_MAG_VALID) ? NULL : &nan;
            fprintf(trace,
                    "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9f,%.9f,%.9f,%.9f,%d,%.6f,%.6f,"
                    "%.6f,%.6f,%d,%.7f,%.7f,%.7f\n",
                    (double)t_us * 1e-6, (double)smp.gyr[0], (double)smp.gyr[1], (double)smp.gyr[2], (double)smp.acc[0],
                    (double)smp.acc[1], (double)smp.acc[2], mg ? *mg : (double)smp.mag[0],
                    mg ? *mg : (double)smp.mag[1], mg ? *mg : (double)smp.mag[2], wv, cz * cy, -sz * sy, cz * sy,
                    sz * cy, released && m->t_stop < 0.0, rc.veh.s.th / DEG, rc.veh.s.xd, in.held ? 0.0 : rc.veh.xdd,
                    rc.veh.s.psid, in.lifted, sim_imu_drift(&ip, 0, rc.veh.t), sim_imu_drift(&ip, 1, rc.veh.t),
                    sim_imu_drift(&ip, 2, rc.veh.t));
        }

        /* The real firmware step. */
        fw_app_step(&app);
        const fw_snapshot_t *sn = fw_app_snapshot(&app);
        int bal = sn->sup_state == CTL_SUP_BALANCING;
        if (bal && !released) {
            released = 1;
            in.held = 0;
            m->t_release = t;
            x_rel = rc.veh.s.x;
            if (t + 0.5 > t_eval) t_eval = t + 0.5;
        }
        if (was_bal && !bal) {
            if (m->t_stop < 0.0) m->t_stop = t;
            off_pending = 1;
            off_count = 0;
        }
        if (off_pending) {
            if (!bd.enabled) {
                if (off_count > m->steps_to_off) m->steps_to_off = off_count;
                off_pending = 0;
            } else {
                off_count++;
            }
        }
        was_bal = bal;
        if (bd.enabled && !bal) m->enabled_not_balancing++;
        if (bal) {
            bal_steps++;
            meas_steps += sn->odo_valid ? 1 : 0;
        }
        if (fabs((double)bd.duty[0]) > m->max_abs_duty) m->max_abs_duty = fabs((double)bd.duty[0]);
        if (fabs((double)bd.duty[1]) > m->max_abs_duty) m->max_abs_duty = fabs((double)bd.duty[1]);

        /* Metrics on the true state. */
        double th = rc.veh.s.th;
        int active = released && m->t_stop < 0.0 && t >= t_eval;
        if (active) {
            double e = th - lean - th_eq;
            m->ise += e * e * dt;
            if (fabs(th) / DEG > m->max_pitch_deg) m->max_pitch_deg = fabs(th) / DEG;
            if (fabs(rc.veh.s.xd) > m->max_speed) m->max_speed = fabs(rc.veh.s.xd);
            fusion_euler_t eu;
            fusion_quat_to_euler(sn->q, &eu); /* the fusion's attitude (vehicle frame) */
            double pe = fabs((double)eu.pitch - th) / DEG;
            err2 += pe * pe;
            err_n++;
            if (pe > m->pitch_err_max_deg) m->pitch_err_max_deg = pe;
        }
        if (sc == SIM_SC_LEAN) {
            if (lean != lean_prev) {
                if (step_t >= 0.0) {
                    if (st_over_cmd > worst_over_cmd) worst_over_cmd = st_over_cmd;
                    if (st_settle > worst_settle) worst_settle = st_settle;
                    if (st_over > worst_over) worst_over = st_over;
                }
                step_t = t;
                step_d = lean - lean_prev;
                step_from_neutral = lean_prev == 0.0;
                st_settle = 1e9;
                st_in_since = -1.0;
                st_over = 0.0;
                st_over_cmd = 0.0;
            }
            if (step_t >= 0.0 && released) {
                double err = th - (double)sn->pitch_setpoint;
                double rel = err * (step_d > 0 ? 1.0 : -1.0) / fabs(step_d) * 100.0;
                if (rel > st_over) st_over = rel;
                /* vs the command: only the steps out of neutral (the steps back to
                 * neutral brake from speed: the speed loop leans back on purpose) */
                double rel_cmd = (th - lean) * (step_d > 0 ? 1.0 : -1.0) / fabs(step_d) * 100.0;
                if (step_from_neutral && rel_cmd > st_over_cmd) st_over_cmd = rel_cmd;
                if (fabs(err) > 0.1 * fabs(step_d)) {
                    st_in_since = -1.0;
                } else {
                    if (st_in_since < 0.0) st_in_since = t;
                    if (st_settle >= 1e9 && t - st_in_since >= SETTLE_DWELL_S - 0.5 * dt)
                        st_settle = st_in_since - step_t;
                }
            }
        }
        if (sc == SIM_SC_PUSH && te >= 3.0 && m->t_stop < 0.0 && fabs(th - lean) > 1.0 * DEG) {
            push_last_out = te - 3.0 + dt;
        }
        if (sc == SIM_SC_TURN && te >= 3.5 && te < 5.0) {
            yaw_sum += rc.veh.s.psid;
            yaw_n++;
        }
        lean_prev = lean;

        if (csv) {
            fprintf(csv, "%.4f,%.4f,%.4f,%.4f,%.3f,%.4f,%.4f,%u,%u,%.4f,%.4f,%.4f,%d,%.4f,%u,%u\n", t, th / DEG,
                    (double)sn->pitch / DEG, (double)sn->pitch_setpoint / DEG, lean / DEG, (double)bd.duty[0],
                    (double)bd.duty[1], (unsigned)sn->sup_state, (unsigned)sn->stop_reason, rc.veh.s.x, rc.veh.s.xd,
                    (double)sn->speed_est, bd.enabled, (double)rc.fused_pitch / DEG, (unsigned)sn->fusion_flags,
                    (unsigned)sn->odo_valid);
        }

        /* Physics over the tick with what the motors were told. */
        in.enabled = bd.enabled;
        in.duty[0] = bd.enabled ? (double)bd.duty[0] : 0.0;
        in.duty[1] = bd.enabled ? (double)bd.duty[1] : 0.0;
        sim_vehicle_step(&rc.veh, &in, dt);
        sim_hall_update(&hall, &rc.veh, in.lifted, t + dt, dt);
    }
    m->overshoot_cmd_pct = -1.0;
    if (sc == SIM_SC_LEAN && step_t >= 0.0) {
        if (st_over_cmd > worst_over_cmd) worst_over_cmd = st_over_cmd;
        m->overshoot_cmd_pct = worst_over_cmd;
        if (st_settle > worst_settle) worst_settle = st_settle;
        if (st_over > worst_over) worst_over = st_over;
        m->settle_s = worst_settle;
        m->overshoot_pct = worst_over;
    }
    if (sc == SIM_SC_PUSH) {
        m->settle_s = m->t_stop >= 0.0 ? 1e9 : (push_last_out < 0.0 ? 0.0 : push_last_out);
    }
    if (off_pending) m->steps_to_off = 1000000u;
    if (yaw_n > 0) m->yaw_rate_mean = yaw_sum / (double)yaw_n;
    m->pitch_err_rms_deg = err_n > 0 ? sqrt(err2 / (double)err_n) : 0.0;
    const fw_snapshot_t *sn = fw_app_snapshot(&app);
    m->stop_reason = sn->stop_reason;
    m->final_state = sn->sup_state;
    m->fallen = rc.veh.fallen;
    m->nonfinite_cmds = bd.nonfinite_duty;
    m->final_speed = fabs(rc.veh.s.xd);
    m->measured_frac = bal_steps > 0 ? (double)meas_steps / (double)bal_steps : 0.0;
    m->odo_rejects = sn->odo_rejects;
    m->odo_fallbacks = sn->odo_fallbacks;
    m->odo_valid_end = sn->odo_valid;
    m->distance_m = released ? fabs(rc.veh.s.x - x_rel) : 0.0;
    if (csv) fclose(csv);
    if (trace && fclose(trace) != 0) return -3;
    return released ? 0 : -4;
}
