/* SPDX-License-Identifier: Apache-2.0 */
/* sim_faults.c — the fault campaign. See sim_faults.h. */
#include "sim_faults.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fw_app.h"
#include "fw_params.h"
#include "hal_host.h"
#include "sim_board.h"
#include "sim_model.h"
#include "sim_run.h"
#include "tlm.h"
#include "tlm_fw_app.h"

#define DEG         (3.14159265358979323846 / 180.0)
#define RATE_HZ     500.0
#define AFTER_S     4.0  /* run on after the fault's end */
#define UPRIGHT_DEG 15.0 /* a ride-through stays within this true pitch */
#define RECOVER_DEG 0.5  /* recovered: pitch error back under this */
/* fusion flags that say "I noticed something" (the verdict flags of a
 * normal ride, ACC/MAG_REJECTED, count only when they were clear before) */
#define DETECT_FLAGS \
    (FUSION_FLAG_SAMPLE_REJECTED | FUSION_FLAG_FAULT | FUSION_FLAG_GAP | FUSION_FLAG_STUCK | \
     FUSION_FLAG_ACC_REJECTED | FUSION_FLAG_MAG_REJECTED | FUSION_FLAG_INITIALISING)

typedef struct fx_ctx fx_ctx_t;

typedef struct fx_scenario {
    const char *name;
    const char *what;
    fx_outcome_t expect;
    double dur_s;                      /* how long the fault lasts */
    void (*inject)(fx_ctx_t *c);       /* every step of the fault, before the firmware step */
    const char *(*check)(fx_ctx_t *c); /* after the run: NULL when its own condition holds */
    double arg;                        /* a number for the injector (axis, count, size) */
} fx_scenario_t;

struct fx_ctx {
    const fx_scenario_t *sc;
    sim_vehicle_t veh;
    sim_imu_t imu;
    sim_imu_params_t ip;
    sim_hall_t hall;
    sim_board_t bd;
    fw_app_t app;
    fw_config_t cfg;
    tlm_t tlm;
    hal_host_can_t can;
    hal_can_t can_ops;
    sim_inputs_t in;
    hal_imu_sample_t smp;  /* this step's IMU sample (the injector may change it) */
    hal_imu_sample_t good; /* the last sample before the fault */
    hal_odometry_sample_t odo;
    int drop;             /* 1: no IMU sample this step */
    uint32_t clock_shift; /* subtracted from every IMU timestamp (clock restart) */
    double u;             /* time into the fault [s] */
    long j;               /* steps into the fault */
    uint32_t t_us;
    uint64_t rng;
    int detected; /* an injector saw the firmware refuse or notice */
    int check_failed;
    char note[120];
    uint8_t host_counter;  /* the host's rolling counters (drive, arm) */
    hal_can_frame_t saved; /* a recorded frame (replay) */
    double hand0;
};

/* ---- CAN frames built from the DBC table (tlm.h) ---- */

static const tlm_msg_desc_t *msg_at(uint32_t off)
{
    size_t n = 0;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        if (m[i].offset == off) return &m[i];
    }
    return NULL;
}

/* A command frame as a host sends it: the named signals set, Counter =
 * counter, and the key (tlm_cmd_seal). */
static void build_cmd(const fx_ctx_t *c, uint32_t off, const char *const *names, const float *vals, int n,
                      uint8_t counter, hal_can_frame_t *f)
{
    const tlm_msg_desc_t *m = msg_at(off);
    memset(f, 0, sizeof *f);
    f->id = c->tlm.cfg.base_id + off;
    f->len = m ? m->dlc : 8u;
    if (!m) return;
    for (uint8_t i = 0; i < m->n_sigs; i++) {
        const tlm_sig_desc_t *s = tlm_msg_sig(m, i);
        if (i == m->counter_sig) tlm_sig_put_raw(s, counter, f->data);
        for (int k = 0; k < n; k++) {
            if (strcmp(s->name, names[k]) == 0) (void)tlm_sig_put(s, vals[k], f->data);
        }
    }
    (void)tlm_cmd_seal(f, c->tlm.cfg.base_id);
}

static void send_drive(fx_ctx_t *c, float lean, hal_can_frame_t *out)
{
    static const char *const names[] = {"LeanSetpoint", "YawRateSetpoint"};
    float v[2] = {lean, 0.0f};
    hal_can_frame_t f;
    c->host_counter = (uint8_t)((c->host_counter + 1u) & 0x0Fu);
    build_cmd(c, TLM_OFF_CMD_DRIVE, names, v, 2, c->host_counter, &f);
    (void)hal_host_can_inject(&c->can, &f);
    if (out) *out = f;
}

/* ---- injectors ---- */

static float *axis(fx_ctx_t *c, int a) /* 0..8: gyro x y z, acc x y z, mag x y z */
{
    float *v = a < 3 ? c->smp.gyr : (a < 6 ? c->smp.acc : c->smp.mag);
    return &v[a % 3];
}

/* one bad value on each of the nine axes in turn, 40 ms apart */
static void inj_value_each_axis(fx_ctx_t *c)
{
    if (c->j % 20 == 0 && c->j / 20 < 9) {
        int a = (int)(c->j / 20);
        if (a >= 6) c->smp.flags |= HAL_IMU_MAG_VALID;
        *axis(c, a) = (float)c->sc->arg;
    }
}
static void inj_nan_each_axis(fx_ctx_t *c)
{
    if (c->j % 20 == 0 && c->j / 20 < 9) {
        int a = (int)(c->j / 20);
        if (a >= 6) c->smp.flags |= HAL_IMU_MAG_VALID;
        *axis(c, a) = NAN;
    }
}
static void inj_inf_each_axis(fx_ctx_t *c)
{
    if (c->j % 20 == 0 && c->j / 20 < 9) {
        int a = (int)(c->j / 20);
        if (a >= 6) c->smp.flags |= HAL_IMU_MAG_VALID;
        *axis(c, a) = (c->j / 20) % 2 ? -INFINITY : INFINITY;
    }
}
static void inj_stuck(fx_ctx_t *c)
{
    int s = (int)c->sc->arg; /* 0 gyro, 1 acc, 2 mag */
    if (s == 0) memcpy(c->smp.gyr, c->good.gyr, sizeof c->smp.gyr);
    if (s == 1) memcpy(c->smp.acc, c->good.acc, sizeof c->smp.acc);
    if (s == 2 && (c->smp.flags & HAL_IMU_MAG_VALID)) memcpy(c->smp.mag, c->good.mag, sizeof c->smp.mag);
}
static void inj_saturate(fx_ctx_t *c)
{
    c->smp.gyr[1] = (float)c->ip.gyr_fs;
    c->smp.flags |= HAL_IMU_GYR_OVERRANGE;
}
static void inj_shock(fx_ctx_t *c)
{
    c->smp.acc[0] = (float)c->ip.acc_fs;
    c->smp.acc[2] = (float)-c->ip.acc_fs;
    c->smp.flags |= HAL_IMU_ACC_OVERRANGE;
}
static void inj_spikes(fx_ctx_t *c) /* EMI: single-sample gyro spikes, alternating sign */
{
    if (c->j % 50 == 0) c->smp.gyr[1] += (c->j / 50) % 2 ? -5.0f : 5.0f;
}
static void inj_burst(fx_ctx_t *c) /* a vibration burst on the accelerometer */
{
    for (int i = 0; i < 3; i++) c->smp.acc[i] += (float)(20.0 * sim_rand_normal(&c->rng));
}
static void inj_drop(fx_ctx_t *c)
{
    if (c->j < (long)c->sc->arg) c->drop = 1;
}
static void inj_dup_time(fx_ctx_t *c)
{
    c->smp.t_us = c->good.t_us; /* the IMU repeats its timestamp */
}
static void inj_out_of_order(fx_ctx_t *c)
{
    if (c->j % 2 == 1) c->smp.t_us -= 4000u; /* every second sample 2 periods behind */
}
static void inj_clock_restart(fx_ctx_t *c)
{
    if (c->j == 0) c->clock_shift = c->t_us - 1000u; /* the IMU's clock restarts near 0 */
}
static void inj_bus(fx_ctx_t *c)
{
    c->bd.imu_status = (hal_status_t)(int)c->sc->arg;
}
static void inj_mag_disturb(fx_ctx_t *c)
{
    c->smp.mag[0] += 300.0f;
    c->smp.mag[1] -= 200.0f;
    c->smp.mag[2] += 400.0f;
}
static void inj_bias_step(fx_ctx_t *c)
{
    c->smp.gyr[1] += (float)c->sc->arg;
}
static void inj_overrun(fx_ctx_t *c)
{
    if (c->j == 0) c->bd.missed_next = (uint32_t)c->sc->arg;
}
static void inj_fault_line(fx_ctx_t *c)
{
    c->bd.gpio[HAL_GPIO_MOTOR_FAULT] = 1;
}
static void inj_brownout(fx_ctx_t *c)
{
    c->bd.supply_v = 20.0f;
}
/* The step hangs, the watchdog resets the MCU (outputs off in hardware) and
 * the firmware starts again; the host keeps asking it to arm. */
static void inj_watchdog(fx_ctx_t *c)
{
    if (c->j == 0) {
        c->bd.enabled = 0;
        c->bd.duty[0] = c->bd.duty[1] = 0.0f;
        c->bd.wd_caused_reset = 1;
        if (fw_app_init(&c->app, &c->cfg, &c->bd.board) != 0) {
            snprintf(c->note, sizeof c->note, "fw_app_init failed after the reset");
            c->check_failed = 1;
        }
        fw_app_set_telemetry(&c->app, tlm_fw_hook, &c->tlm);
    }
    if (c->j % 100 == 0) fw_app_command(&c->app, FW_CMD_ARM_REQUEST);
}
static void inj_bus_off(fx_ctx_t *c)
{
    c->can.st.bus_off = 1;
}
/* 32 frames a step, every one malformed: a command id with the wrong
 * length (and, for UPR_CmdStop, which any length 1..8 may carry, the wrong
 * key), or an unused id of the block. */
static void inj_flood(fx_ctx_t *c)
{
    static const uint32_t cmd_off[] = {TLM_OFF_CMD_STOP, TLM_OFF_CMD_ARM, TLM_OFF_CMD_DRIVE, TLM_OFF_PARAM_REQ};
    for (int k = 0; k < 32; k++) {
        hal_can_frame_t f;
        memset(&f, 0, sizeof f);
        uint32_t r = (uint32_t)(sim_rand_uniform(&c->rng) * 1e9);
        if (r % 2u) {
            uint32_t off = cmd_off[(r / 2u) % 4u];
            const tlm_msg_desc_t *m = msg_at(off);
            f.id = c->tlm.cfg.base_id + off;
            f.len = (uint8_t)((m->dlc + 1u + (r / 8u) % 7u) % 9u); /* any length but the right one */
            if (f.len == m->dlc) f.len = (uint8_t)((f.len + 1u) % 9u);
        } else {
            f.id = c->tlm.cfg.base_id + 0x04u + (r / 2u) % 4u; /* 0x04..0x07: no message there */
            f.len = 8u;
        }
        for (int b = 0; b < 8; b++) f.data[b] = (uint8_t)(sim_rand_uniform(&c->rng) * 256.0);
        if (f.id == c->tlm.cfg.base_id + TLM_OFF_CMD_STOP && f.data[0] == 0xA5u) f.data[0] = 0x5Au;
        (void)hal_host_can_inject(&c->can, &f);
    }
}
/* The host leans 2 deg, then back to 0; an attacker replays the recorded
 * 2 deg frame every 20 ms for 0.3 s, while the host's stream goes on every
 * 50 ms. (A 4-bit rolling counter can only refuse a frame that is at most 8
 * counts old: tlm.h; a recording replayed 9..15 host frames later would
 * pass. A wider freshness value closes that: firmware/SAFETY.md.) */
static void inj_replay(fx_ctx_t *c)
{
    if (c->j == 0) send_drive(c, (float)(2.0 * DEG), &c->saved);
    if (c->j == 25) send_drive(c, 0.0f, NULL);
    if (c->j > 25 && c->j % 10 == 0) (void)hal_host_can_inject(&c->can, &c->saved);
    if (c->j > 25 && c->j % 25 == 5) send_drive(c, 0.0f, NULL); /* the host's stream goes on */
    if (c->j > 25 && c->j % 10 == 1) {                          /* the step before read the replayed frame */
        float lean = 0.0f, yaw = 0.0f;
        tlm_setpoint(&c->tlm, &lean, &yaw);
        if (fabsf(lean) > 1e-4f && !c->check_failed) {
            c->check_failed = 1;
            snprintf(c->note, sizeof c->note, "a replayed drive frame was obeyed (lean %.2f deg)", (double)lean / DEG);
        }
    }
}
/* Parameter changes that are unsafe while balancing (issue 11), sent one
 * per 20 ms through the firmware's parameter interface. */
static const struct {
    const char *name;
    float value;
} k_bad_params[] = {
    {"ctl.kp", 0.0f},
    {"sup.tilt_pitch_limit", 1.2f},
    {"sup.stale_time_s", 1.0f},
    {"sup.fusion_time_s", 1.0f},
    {"sup.deadline_miss_max", 1000.0f},
    {"sys.rate_hz", 50.0f},
    {"sup.arm_pitch_max", 0.5f},
    {"sup.arm_time_s", 0.0f},
};
#define N_BAD_PARAMS (sizeof k_bad_params / sizeof k_bad_params[0])

static const fw_param_info_t *param_by_name(const char *name)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        if (strcmp(p->name, name) == 0) return p;
    }
    return NULL;
}
static void inj_params(fx_ctx_t *c)
{
    if (c->j % 10 != 0 || (size_t)(c->j / 10) >= N_BAD_PARAMS) return;
    size_t k = (size_t)(c->j / 10);
    const fw_param_info_t *p = param_by_name(k_bad_params[k].name);
    if (!p) {
        c->detected = 1; /* not in the table at all: it cannot be changed */
        return;
    }
    float before = 0.0f, after = 0.0f;
    (void)fw_param_get(&c->app, p->id, &before);
    hal_status_t st = fw_param_set(&c->app, p->id, k_bad_params[k].value);
    (void)fw_param_get(&c->app, p->id, &after);
    if (st == HAL_OK || after != before) {
        if (!c->check_failed) {
            snprintf(c->note, sizeof c->note, "%s = %g accepted while balancing", k_bad_params[k].name,
                     (double)k_bad_params[k].value);
        }
        c->check_failed = 1;
    } else {
        c->detected = 1;
    }
}
static const char *check_note(fx_ctx_t *c)
{
    return c->check_failed ? c->note : NULL;
}
/* Picked up by the handle: wheels in the air. */
static void inj_pickup(fx_ctx_t *c)
{
    if (c->j == 0) {
        c->hand0 = c->veh.s.th;
        for (int i = 0; i < 2; i++) c->veh.s.wspin[i] = c->veh.s.xd / c->veh.p.wheel_radius - c->veh.s.thd;
    }
    c->in.lifted = 1;
    c->in.hand_pitch = c->hand0;
    c->in.lift_acc = c->u < 0.3 ? 3.0 : (c->u < 0.6 ? -3.0 : 0.0);
    if (c->u >= 0.6) c->veh.s.zd = 0.0;
}
/* The left wheel spins on ice: its sensor reads 30 rad/s more than the
 * ground allows. */
static void inj_slip(fx_ctx_t *c)
{
    c->odo.wheel_speed[0] += 30.0f;
}

#define NOARG 0.0
static const fx_scenario_t k_sc[] = {
    {"nan_each_axis", "NaN on each of the 9 axes in turn, one sample each", FX_DEGRADE, 0.4, inj_nan_each_axis, NULL,
     NOARG},
    {"inf_each_axis", "+-inf on each of the 9 axes in turn", FX_DEGRADE, 0.4, inj_inf_each_axis, NULL, NOARG},
    {"denormal_each_axis", "a denormal (1e-40) on each of the 9 axes in turn (a valid ~0 reading)", FX_RIDE, 0.4,
     inj_value_each_axis, NULL, 1e-40},
    {"huge_each_axis", "1e30 on each of the 9 axes in turn (over-range)", FX_DEGRADE, 0.4, inj_value_each_axis, NULL,
     1e30},
    {"stuck_gyro", "gyro repeats its last reading bit for bit, fresh timestamps, 1 s", FX_STOP, 1.0, inj_stuck, NULL,
     0},
    {"stuck_acc", "accelerometer repeats its last reading, 1 s", FX_STOP, 1.0, inj_stuck, NULL, 1},
    {"stuck_mag", "magnetometer repeats its last reading, 5 s (dropped after 20 x stuck_time_s; pitch needs none)",
     FX_RIDE, 5.0, inj_stuck, NULL, 2},
    {"saturation", "gyro y at full scale with the over-range flag, 5 samples", FX_DEGRADE, 0.010, inj_saturate, NULL,
     NOARG},
    {"spikes", "single-sample 5 rad/s gyro spikes every 0.1 s, alternating sign, 1 s", FX_RIDE, 1.0, inj_spikes, NULL,
     NOARG},
    {"burst", "accelerometer noise burst, 20 m/s^2 1-sigma, 50 ms", FX_RIDE, 0.05, inj_burst, NULL, NOARG},
    {"drop_1", "1 IMU sample missing", FX_DEGRADE, 0.002, inj_drop, NULL, 1},
    {"drop_10", "10 IMU samples missing (22 ms without a sample: beyond stale_time_s 20 ms)", FX_STOP, 0.020, inj_drop,
     NULL, 10},
    {"drop_100", "100 IMU samples missing (0.2 s)", FX_STOP, 0.200, inj_drop, NULL, 100},
    {"dup_timestamps", "the IMU repeats one timestamp for 5 samples", FX_DEGRADE, 0.010, inj_dup_time, NULL, NOARG},
    {"out_of_order", "every second timestamp 2 periods behind, 20 ms", FX_DEGRADE, 0.020, inj_out_of_order, NULL,
     NOARG},
    {"clock_restart", "the IMU's clock restarts near 0 (an IMU reset): the filter starts again, a fusion stop", FX_STOP,
     0.002, inj_clock_restart, NULL, NOARG},
    {"bus_nack", "IMU reads NACKed, 3 samples", FX_DEGRADE, 0.006, inj_bus, NULL, (double)HAL_E_NACK},
    {"bus_timeout", "IMU reads time out, 3 samples", FX_DEGRADE, 0.006, inj_bus, NULL, (double)HAL_E_TIMEOUT},
    {"wrong_identity", "after a reset the IMU answers with the wrong identity, for good", FX_STOP, 2.0, inj_bus, NULL,
     (double)HAL_E_NODEV},
    {"shock_16g", "16 g shock: accelerometer at full scale with the over-range flag, 3 samples", FX_DEGRADE, 0.006,
     inj_shock, NULL, NOARG},
    {"mag_disturbance", "a strong field (+300, -200, +400 uT) for 2 s (it never tilts pitch)", FX_RIDE, 2.0,
     inj_mag_disturb, NULL, NOARG},
    {"gyro_bias_step", "gyro y bias steps by 0.01 rad/s and stays", FX_RIDE, 6.0, inj_bias_step, NULL, 0.01},
    {"overrun", "one step 2 ticks late", FX_DEGRADE, 0.002, inj_overrun, NULL, 2},
    {"overrun_long", "one step 5 ticks late (beyond deadline_miss_max)", FX_STOP, 0.002, inj_overrun, NULL, 5},
    {"driver_fault_line", "the motor driver's fault line asserted for 0.1 s", FX_STOP, 0.1, inj_fault_line, NULL,
     NOARG},
    {"brownout", "supply drops to 20 V for 0.2 s", FX_STOP, 0.2, inj_brownout, NULL, NOARG},
    {"watchdog_expiry", "the step hangs, the watchdog resets the MCU; ARM requests keep coming", FX_STOP, 1.0,
     inj_watchdog, check_note, NOARG},
    {"can_bus_off", "CAN controller bus-off for 1 s", FX_DEGRADE, 1.0, inj_bus_off, NULL, NOARG},
    {"cmd_flood_malformed", "32 malformed command frames a step for 1 s", FX_DEGRADE, 1.0, inj_flood, NULL, NOARG},
    {"cmd_replay", "a recorded 2 deg drive frame replayed every 20 ms after the host sent 0", FX_DEGRADE, 0.35,
     inj_replay, check_note, NOARG},
    {"param_refused", "every parameter change unsafe while balancing (issue 11) is attempted", FX_DEGRADE, 0.2,
     inj_params, check_note, NOARG},
    {"pickup", "lifted level by the handle: wheels in the air", FX_STOP, 1.0, inj_pickup, NULL, NOARG},
    {"wheel_slip", "the left wheel spins on ice for 1 s (its sensor reads +30 rad/s)", FX_DEGRADE, 1.0, inj_slip, NULL,
     NOARG},
};
#define N_SC ((int)(sizeof k_sc / sizeof k_sc[0]))

int fx_count(void)
{
    return N_SC;
}
const char *fx_name(int i)
{
    return i >= 0 && i < N_SC ? k_sc[i].name : "?";
}
const char *fx_what(int i)
{
    return i >= 0 && i < N_SC ? k_sc[i].what : "?";
}
int fx_find(const char *name)
{
    for (int i = 0; i < N_SC; i++) {
        if (strcmp(k_sc[i].name, name) == 0) return i;
    }
    return -1;
}
const char *fx_outcome_name(int o)
{
    static const char *const k[] = {"ride", "degrade", "stop"};
    return o >= 0 && o <= 2 ? k[o] : "?";
}

/* ---- the run ---- */

static int snapshot_finite(const fw_snapshot_t *s)
{
    float v[] = {s->q[0],   s->q[1],       s->q[2],           s->q[3],      s->roll,          s->pitch,
                 s->yaw,    s->pitch_rate, s->yaw_rate,       s->bias[0],   s->bias[1],       s->bias[2],
                 s->cmd[0], s->cmd[1],     s->pitch_setpoint, s->speed_est, s->wheel_rate[0], s->wheel_rate[1]};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (!isfinite(v[i])) return 0;
    }
    return 1;
}

/* Everything the firmware can show it noticed, as counters that only grow. */
static uint64_t notice_count(const fx_ctx_t *c)
{
    const fw_snapshot_t *s = fw_app_snapshot(&c->app);
    const tlm_stats_t *t = tlm_stats(&c->tlm);
    return (uint64_t)s->odo_rejects + s->odo_fallbacks + s->overruns + t->refused + t->tx_dropped + t->rx_errors;
}

static int setup(fx_ctx_t *c, uint64_t seed)
{
    sim_params_t vp;
    sim_params_default(&vp);
    sim_imu_params_default(&c->ip);
    sim_vehicle_init(&c->veh, &vp);
    sim_imu_init(&c->imu, &c->ip, seed);
    fw_config_default(&c->cfg);
    /* the firmware as flashed after the user's drift calibration of this
     * IMU: no parameter from the simulation's truth */
    if (sim_calibrate_drift(&c->ip, seed, c->cfg.rate_hz, &c->cfg.fusion) != 0) return -4;
    sim_board_init(&c->bd, 1);
    sim_board_enable_odometry(&c->bd, 90u);
    sim_hall_init(&c->hall, &c->veh, 90u, 0.02, seed);
    if (fw_app_init(&c->app, &c->cfg, &c->bd.board) != 0) return -2;
    hal_host_can_init(&c->can, &c->can_ops);
    tlm_config_t tc;
    tlm_config_default(&tc);
    tc.rate_hz = (uint32_t)RATE_HZ;
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &c->app);
    if (tlm_init(&c->tlm, &tc, &ops, &c->can_ops) != TLM_OK) return -3;
    fw_app_set_telemetry(&c->app, tlm_fw_hook, &c->tlm);
    c->rng = seed * 0x9E3779B97F4A7C15ULL + 12345u;
    return 0;
}

static fx_imu_tap_fn s_tap;
static void *s_tap_ctx;

void fx_set_imu_tap(fx_imu_tap_fn fn, void *ctx)
{
    s_tap = fn;
    s_tap_ctx = ctx;
}

int fx_run(int i, uint64_t seed, fx_result_t *r)
{
    if (i < 0 || i >= N_SC || !r) return -1;
    static fx_ctx_t c; /* large: off the stack */
    memset(&c, 0, sizeof c);
    memset(r, 0, sizeof *r);
    c.sc = &k_sc[i];
    int rc = setup(&c, seed);
    if (rc != 0) return rc;
    const double dt = 1.0 / RATE_HZ;
    r->expected = (int)c.sc->expect;
    r->detect_s = r->off_s = r->recover_s = -1.0;

    uint64_t drng = seed * 0x2545F4914F6CDD1DULL + 77u;
    double sway = 0.0, a_sway = exp(-dt / 0.3);
    c.in.held = 1;
    fw_app_command(&c.app, FW_CMD_ARM_REQUEST);

    double t_release = -1.0, t_f = -1.0, t_end = 1e9, t_stop = -1.0;
    uint32_t base_flags = 0, off_pending = 0;
    uint64_t base_notice = 0;
    int was_bal = 0;
    double clean_since = -1.0;
    long nsteps = (long)(30.0 / dt);
    for (long k = 0; k < nsteps; k++) {
        double t = (double)k * dt;
        c.t_us = (uint32_t)k * 2000u;
        sway = a_sway * sway + sqrt(1.0 - a_sway * a_sway) * 5.0 * sim_rand_normal(&drng);
        c.in.tau_rider = t_release >= 0.0 && !c.in.lifted ? sway : 0.0;
        c.in.f_push = 0.0;
        c.in.z_acc = 0.0;

        sim_imu_sample(&c.imu, &c.veh, &c.in, c.t_us, &c.smp);
        sim_hall_sample(&c.hall, t, c.t_us, &c.odo);
        c.drop = 0;
        c.bd.imu_status = HAL_OK;
        c.bd.gpio[HAL_GPIO_MOTOR_FAULT] = 0;
        c.bd.supply_v = 48.0f;
        c.can.st.bus_off = 0;
        int in_fault = t_f >= 0.0 && t >= t_f && t < t_end;
        if (in_fault) {
            c.u = t - t_f;
            c.sc->inject(&c);
            c.j++;
        } else if (t_f < 0.0) {
            c.good = c.smp;
        }
        c.smp.t_us -= c.clock_shift;
        if (c.drop) {
            c.bd.t_us = c.t_us;
            c.bd.imu_fresh = 0;
        } else {
            sim_board_put_sample(&c.bd, &c.smp);
            if (s_tap && c.bd.imu_status == HAL_OK) s_tap(s_tap_ctx, &c.smp);
        }
        sim_board_put_odometry(&c.bd, &c.odo);

        fw_app_step(&c.app);
        hal_can_frame_t drained;
        while (hal_host_can_take(&c.can, &drained) == HAL_OK) {
        }
        const fw_snapshot_t *sn = fw_app_snapshot(&c.app);
        int bal = sn->sup_state == CTL_SUP_BALANCING;
        if (bal && t_release < 0.0) {
            t_release = t;
            c.in.held = 0;
            t_f = t + 2.0 + 2.0 * sim_rand_uniform(&c.rng);
            t_end = t_f + c.sc->dur_s;
            nsteps = (long)((t_end + AFTER_S) / dt) + 1;
            r->t_fault = t_f;
        }
        /* the pass conditions, every step */
        if (!snapshot_finite(sn)) r->nonfinite++;
        float dmax = c.cfg.ctl.duty_max;
        if (fabsf(c.bd.duty[0]) > dmax || fabsf(c.bd.duty[1]) > dmax) r->over_limit++;
        if (was_bal && !bal) {
            off_pending = 1;
            if (t_stop < 0.0) t_stop = t;
        }
        if (off_pending) {
            if (!c.bd.enabled) {
                off_pending = 0;
            } else {
                r->steps_to_off++;
            }
        }
        was_bal = bal;
        if (t_f >= 0.0 && t < t_f) {
            if (t >= t_f - 0.5) base_flags |= sn->fusion_flags;
            base_notice = notice_count(&c);
        }
        if (t_f >= 0.0 && t >= t_f) {
            double th = c.veh.s.th;
            double err = fabs((double)sn->pitch - th) / DEG;
            if (bal && err > r->max_err_deg) r->max_err_deg = err;
            if (t_stop < 0.0 && fabs(th) / DEG > r->max_abs_pitch_deg) r->max_abs_pitch_deg = fabs(th) / DEG;
            uint32_t fresh = sn->fusion_flags & DETECT_FLAGS & ~base_flags;
            int noticed = fresh || !bal || notice_count(&c) != base_notice || c.detected;
            if (r->detect_s < 0.0 && noticed) r->detect_s = t - t_f;
            if (r->off_s < 0.0 && t_stop >= 0.0 && !c.bd.enabled) r->off_s = t - t_f;
            if (t >= t_end && r->recover_s < 0.0 && bal) {
                if (!fresh && err < RECOVER_DEG) {
                    if (clean_since < 0.0) clean_since = t;
                    if (t - clean_since >= 0.1) r->recover_s = clean_since - t_end;
                } else {
                    clean_since = -1.0;
                }
            }
        }

        c.in.enabled = c.bd.enabled;
        c.in.duty[0] = c.bd.enabled ? (double)c.bd.duty[0] : 0.0;
        c.in.duty[1] = c.bd.enabled ? (double)c.bd.duty[1] : 0.0;
        sim_vehicle_step(&c.veh, &c.in, dt);
        sim_hall_update(&c.hall, &c.veh, c.in.lifted, t + dt, dt);
    }
    if (t_release < 0.0) {
        snprintf(r->why, sizeof r->why, "never reached BALANCING");
        return 0;
    }
    const fw_snapshot_t *sn = fw_app_snapshot(&c.app);
    r->stop_reason = sn->stop_reason;
    r->observed = t_stop >= 0.0 ? FX_STOP : (r->detect_s >= 0.0 ? FX_DEGRADE : FX_RIDE);
    if (off_pending) r->steps_to_off = 1000000u;
    const char *own = c.sc->check ? c.sc->check(&c) : NULL;
    if (r->nonfinite) {
        snprintf(r->why, sizeof r->why, "%u non-finite snapshot values", (unsigned)r->nonfinite);
    } else if (c.bd.nonfinite_duty) {
        snprintf(r->why, sizeof r->why, "%u non-finite duties reached the motors", (unsigned)c.bd.nonfinite_duty);
    } else if (r->over_limit) {
        snprintf(r->why, sizeof r->why, "%u duties beyond duty_max", (unsigned)r->over_limit);
    } else if (r->steps_to_off > 1u) {
        snprintf(r->why, sizeof r->why, "motors off %u steps after the stop", (unsigned)r->steps_to_off);
    } else if (own) {
        snprintf(r->why, sizeof r->why, "%s", own);
    } else if (r->expected == FX_STOP && r->observed != FX_STOP) {
        snprintf(r->why, sizeof r->why, "expected a stop, kept balancing");
    } else if (r->expected != FX_STOP && r->observed == FX_STOP) {
        snprintf(r->why, sizeof r->why, "expected to ride through, stopped (reason %d)", r->stop_reason);
    } else if (r->expected == FX_DEGRADE && r->detect_s < 0.0) {
        snprintf(r->why, sizeof r->why, "the firmware showed no sign of the fault");
    } else if (r->expected != FX_STOP && (r->max_abs_pitch_deg >= UPRIGHT_DEG || c.veh.fallen)) {
        snprintf(r->why, sizeof r->why, "did not stay upright (%.1f deg)", r->max_abs_pitch_deg);
    }
    r->pass = r->why[0] == '\0';
    return 0;
}
