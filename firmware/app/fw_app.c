/* SPDX-License-Identifier: Apache-2.0 */
/* fw_app.c — the fixed-rate firmware step. See fw_app.h. */
#include "fw_app.h"
#include "ctl_float.h"
#include "fw_params.h"
#include "fusion_quat.h"

#include <stddef.h>
#include <string.h>

#define FW_G 9.80665f /* m/s^2 */

const float fw_mount_identity[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};

void fw_config_default(fw_config_t *c)
{
#define DEF_F32(name, def)                                 c->name = def;
#define DEF_U32(name, def)                                 c->name = def;
#define DEF_U8(name, def)                                  c->name = def;
#define DEF_M33(name, def)                                 memcpy(c->name, def, sizeof c->name);
#define DEF_(name, kind, unit, def, lo, hi, id, cls, desc) DEF_##kind(name, def)
    FW_SYS_SETTINGS(DEF_)
    fusion_settings_default(&c->fusion);
    c->fusion.rate_hz = c->rate_hz;
    /* Tuning for a balancing vehicle (closed-loop sim, tools/sim):
     * - the vehicle accelerates for seconds at a time, and what the wheel
     *   speed does not explain of it tilts the apparent vertical: the
     *   accelerometer's noise follows that residual (acc_res_gain; without
     *   wheel sensors the whole acceleration is residual), from the
     *   fusion's acc_sigma up: it counts fully when nothing is unexplained
     *   and the drift model is corrected all the time;
     * - a balancing vehicle is never at rest, yet its micro-motion passes
     *   the rest test, and the rest update then kicks pitch by ~0.8 deg:
     *   rest detection off (the start-up still period still measures the
     *   drift). */
    c->fusion.acc_res_gain = 100.0f;
    c->fusion.rest_time_s = 0.0f;
    /* the reference vehicle's IMU, 0.15 m above the axle (tools/sim's too):
     * the lever arm of the fusion's odometry compensation */
    c->fusion.imu_height = 0.15f;
    ctl_balance_settings_default(&c->ctl);
    ctl_sup_settings_default(&c->sup);
    c->pitch_source = NULL;
    c->pitch_source_ctx = NULL;
    fusion_cal_default(&c->cal);
}

/* Duties 0, PWM and driver enable off. A driver that refuses any of them
 * is a motor fault cause (motor_io_fail) until all three succeed again. */
static void motors_off(fw_app_t *app)
{
    const hal_board_t *h = app->hal;
    static const float zero[2] = {0.0f, 0.0f};
    int ok = h->motor->set(h->motor->ctx, zero) == HAL_OK;
    ok &= h->motor->enable(h->motor->ctx, 0) == HAL_OK;
    ok &= h->gpio->write(h->gpio->ctx, HAL_GPIO_MOTOR_ENABLE, 0) == HAL_OK;
    app->motor_io_fail = (uint8_t)!ok;
    app->motors_on = 0;
    app->snap.cmd[0] = 0.0f;
    app->snap.cmd[1] = 0.0f;
}

/* 1 when the board has every interface the step calls unconditionally. */
static int board_complete(const hal_board_t *hal)
{
    return hal->imu && hal->imu->read && hal->motor && hal->motor->set && hal->motor->enable && hal->clock &&
           hal->clock->wait_tick && hal->watchdog && hal->watchdog->kick && hal->gpio && hal->gpio->write &&
           hal->gpio->read;
}

/* The configuration: its ranges and joint constraints (fw_config_check:
 * the calibration's too), and what it needs of the board (a supply reading,
 * a usable odometry). */
static hal_status_t check_config(const fw_config_t *c, const hal_board_t *hal)
{
    const int pst = fw_config_check(c);
    if (pst != FW_PARAM_OK) {
        return pst == FW_PARAM_E_RANGE ? HAL_E_RANGE : HAL_E_CONSTRAINT;
    }
    if (c->require_power && (!hal->power || !hal->power->supply_v)) {
        return HAL_E_PARAM; /* a supply reading is required, the board has none */
    }
    if (hal->odometry && (!hal->odometry->read || hal->odometry->counts_per_rev == 0u)) {
        return HAL_E_PARAM;
    }
    return HAL_OK;
}

/* Which input transforms are the identity, bit for bit (then skipped). */
static void find_identities(fw_app_t *app, const fw_config_t *c)
{
    app->mount_identity = 1;
    for (int i = 0; i < 9; i++) {
        if (c->mount[i] != fw_mount_identity[i]) {
            app->mount_identity = 0;
        }
    }
    app->cal_identity = (uint8_t)fusion_cal_is_identity(&c->cal); /* then skipped: the raw bits */
    app->raw_identity = (uint8_t)(app->cal_identity & app->mount_identity);
}

/* The step's own state as at power-on: no store, no hook, no commands, no
 * odometry reading yet, an initialising snapshot. */
static void reset_step_state(fw_app_t *app)
{
    app->params_invalid = 0;
    app->store_paused = 0;
    fw_store_status_t no_store = {FW_STORE_NONE, 0xFFu, {FW_STORE_COPY_EMPTY, FW_STORE_COPY_EMPTY}, 0u, 0u};
    app->store = no_store;
    app->hook = NULL;
    app->hook_ctx = NULL;
    app->lean_cmd = 0.0f;
    app->yaw_rate_cmd = 0.0f;
    app->pitch = app->roll = app->pitch_rate = app->yaw_rate = app->vert_acc = 0.0f;
    app->ctl_flags = 0;
    app->eof = 0;
    app->odo_have = 0;
    app->odo_age = 0;
    app->odo_tick_lim = 0u;      /* computed at the first reading */
    app->odo.t_us = 0xFFFFFFFFu; /* "the same reading again" needs no odo_have test */
    app->odo.wheel_speed[0] = app->odo.wheel_speed[1] = 0.0f;
    app->odo.ticks[0] = app->odo.ticks[1] = 0u;
    fw_snapshot_t zero_snap = {0};
    app->snap = zero_snap;
    app->snap.q[0] = 1.0f;
    app->snap.fusion_flags = FUSION_FLAG_INITIALISING;
}

/* A watchdog reset latches FAULT until an operator CLEARs it; a watchdog
 * that does not start is a cause that stays (CLEAR refused for good). */
static void start_watchdog(fw_app_t *app, uint32_t timeout_ms)
{
    const hal_watchdog_t *wd = app->hal->watchdog;
    app->wd_fail = 0;
    if (wd->caused_reset && wd->caused_reset(wd->ctx)) {
        ctl_sup_force_fault(&app->sup, CTL_STOP_WATCHDOG);
    }
    if (wd->start && wd->start(wd->ctx, timeout_ms) != HAL_OK) {
        app->wd_fail = 1;
        ctl_sup_force_fault(&app->sup, CTL_STOP_WATCHDOG);
    }
}

hal_status_t fw_app_init(fw_app_t *app, const fw_config_t *c, const hal_board_t *hal)
{
    if (!app || !c || !hal || !board_complete(hal)) {
        return HAL_E_PARAM;
    }
    hal_status_t st = check_config(c, hal);
    if (st != HAL_OK) {
        return st;
    }
    app->cfg = *c;
    app->cfg.fusion.rate_hz = c->rate_hz;
    app->hal = hal;
    app->dt = 1.0f / c->rate_hz;
    /* checked above: these succeed */
    if ((st = fusion_init(&app->fusion, &app->cfg.fusion)) != HAL_OK ||
        (st = ctl_balance_init(&app->ctl, &app->cfg.ctl, app->dt)) != HAL_OK ||
        (st = ctl_sup_init(&app->sup, &app->cfg.sup, app->dt)) != HAL_OK) {
        return st;
    }
    find_identities(app, c);
    reset_step_state(app);
    motors_off(app);
    start_watchdog(app, c->watchdog_ms);
    app->snap.sup_state = (uint8_t)app->sup.state;
    app->snap.stop_reason = (uint8_t)app->sup.reason;
    app->initialised = 1;
    return HAL_OK;
}

static void rotate(const float m[9], const float v[3], float out[3])
{
    out[0] = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
    out[1] = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
    out[2] = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
}

/* x - x is +0 for a finite x, NaN for NaN/inf: the sum is 0 exactly when
 * every term is finite (no FP contraction or reassociation in this build). */
static int sample_finite(const hal_imu_sample_t *s)
{
    float z = ((s->gyr[0] - s->gyr[0]) + (s->gyr[1] - s->gyr[1])) +
              ((s->gyr[2] - s->gyr[2]) + (s->acc[0] - s->acc[0])) + ((s->acc[1] - s->acc[1]) + (s->acc[2] - s->acc[2]));
    if (s->flags & HAL_IMU_MAG_VALID) {
        z += ((s->mag[0] - s->mag[0]) + (s->mag[1] - s->mag[1])) + (s->mag[2] - s->mag[2]);
    }
    return z == 0.0f;
}

/* Edges a wheel can pass in one step at odo_rate_max (rounded up); 0 =
 * recompute (fw_app_init and every fw_param_set clear it). */
static uint32_t fw_odo_tick_limit(fw_app_t *app, const hal_odometry_t *od)
{
    if (!app->odo_tick_lim) {
        app->odo_tick_lim = (uint32_t)(app->cfg.odo_rate_max * app->dt * (float)od->counts_per_rev * 0.15915494f) + 1u;
    }
    return app->odo_tick_lim;
}

/* Reads the wheel odometry (when present); 1 when the speed loop may use
 * app->odo this step. */
static int read_odometry(fw_app_t *app)
{
    const hal_odometry_t *od = app->hal->odometry;
    if (!od) {
        return 0;
    }
    hal_odometry_sample_t o;
    hal_status_t st = od->read(od->ctx, &o);
    uint32_t age = app->odo_age + (app->odo_age <= 1000u ? 1u : 0u); /* > any odo_stale_steps */
    app->odo_age = age;
    if (st == HAL_OK) {
        if (o.t_us == app->odo.t_us) {
            goto done; /* the same reading again: not fresh */
        }
        float rmax = app->cfg.odo_rate_max;
        /* false for NaN too */
        int ok = (int)(ctl_absf(o.wheel_speed[0]) <= rmax) & (int)(ctl_absf(o.wheel_speed[1]) <= rmax);
        if (app->odo_have) {
            /* counts the wheels can have turned since the last accepted
             * reading, at most (a counter that jumps stays refused: the
             * model takes over, counted) */
            uint32_t lim = fw_odo_tick_limit(app, od) * age + 2u;
            ok &= ((o.ticks[0] - app->odo.ticks[0] + lim) <= 2u * lim) &
                  ((o.ticks[1] - app->odo.ticks[1] + lim) <= 2u * lim);
        }
        if (ok) {
            app->odo = o;
            app->odo_have = 1;
            app->odo_age = 0;
            app->snap.wheel_rate[0] = o.wheel_speed[0];
            app->snap.wheel_rate[1] = o.wheel_speed[1];
            app->snap.odo_valid = 1;
            return 1;
        }
        app->snap.odo_rejects++;
    } else if (st != HAL_E_AGAIN) {
        app->snap.odo_rejects++;
    }
done:;
    int valid = app->odo_have && app->odo_age <= app->cfg.odo_stale_steps;
    app->snap.odo_fallbacks += (uint32_t)((app->snap.odo_valid != 0u) && !valid);
    app->snap.odo_valid = (uint8_t)valid;
    return valid;
}

/* The step's stages, in the order fw_app_step() runs them (README.md,
 * "Architecture"). Each reads and writes only what it names; the supervisor
 * input si collects what the stages observe. */

/* 0. Tick: waits for it and starts the cycle count. A failing tick source
 * counts as a full deadline miss. Returns the cycle counter at the start. */
static uint32_t stage_tick(fw_app_t *app, ctl_sup_input_t *si)
{
    const hal_clock_t *clk = app->hal->clock;
    uint32_t missed = 0;
    if (clk->wait_tick(clk->ctx, &missed) != HAL_OK) {
        missed = app->cfg.sup.deadline_miss_max;
    }
    uint32_t c0 = clk->cycles ? clk->cycles(clk->ctx) : 0u;
    app->snap.overruns += missed;
    app->snap.sample_counter++;
    si->missed_ticks = missed;
    if (app->store_paused) {
        /* a store write (motors off) blocked the loop on purpose: counted, not a deadline fault */
        si->missed_ticks = 0u;
        app->store_paused = 0;
    }
    return c0;
}

/* 1. IMU: one raw sample, calibrated (fusion_cal_apply) and rotated into
 * the vehicle frame (each skipped when it is the identity: the fusion then
 * sees the raw bits). Notes in si whether it
 * is finite and not clipped (a sensor at full scale is not a measurement). */
static hal_status_t stage_read_imu(fw_app_t *app, fusion_sample_t *fs, ctl_sup_input_t *si)
{
    const hal_imu_t *imu = app->hal->imu;
    hal_imu_sample_t raw;
    hal_status_t rs = app->eof ? HAL_E_EOF : imu->read(imu->ctx, &raw);
    if (rs != HAL_OK) {
        return rs;
    }
    fs->t_us = raw.t_us;
    fs->mag_valid = (raw.flags & HAL_IMU_MAG_VALID) ? 1u : 0u;
    fs->wheel_v_valid = 0u; /* odometry_to_fusion() fills the wheel speed */
    for (int i = 0; i < 3; i++) {
        fs->gyr[i] = raw.gyr[i];
        fs->acc[i] = raw.acc[i];
        fs->mag[i] = raw.mag[i];
    }
    if (!app->raw_identity) { /* a calibration or a mounting (each skipped when the identity) */
        if (!app->cal_identity) {
            fusion_cal_apply(&app->cfg.cal, fs);
        }
        if (!app->mount_identity) {
            fusion_sample_t s = *fs;
            rotate(app->cfg.mount, s.gyr, fs->gyr);
            rotate(app->cfg.mount, s.acc, fs->acc);
            rotate(app->cfg.mount, s.mag, fs->mag);
        }
    }
    int finite = sample_finite(&raw);
    int clipped = (raw.flags & (HAL_IMU_GYR_OVERRANGE | HAL_IMU_ACC_OVERRANGE)) != 0u;
    si->sample_nonfinite = (uint8_t)!finite;
    si->sample_valid = (uint8_t)(finite && !clipped);
    return HAL_OK;
}

/* The fusion's wheel speed: the axle's speed over ground from the accepted
 * odometry reading, v = r (mean wheel rate + pitch rate), the expression
 * the speed loop takes its measured speed from (ctl_balance_step) with the
 * pitch rate it gets: this sample's drift-corrected gyro pitch rate, what
 * fusion_get_rate() returns after the step (the drift before it). No
 * reading the speed loop may use: no odometry for the fusion either. */
static void odometry_to_fusion(const fw_app_t *app, int odo_ok, fusion_sample_t *fs)
{
    if (!odo_ok) {
        return;
    }
    float b[3];
    fusion_get_bias(&app->fusion, b);
    const float pr = fs->gyr[1] - b[1];
    fs->wheel_v = app->cfg.ctl.wheel_radius * (0.5f * (app->odo.wheel_speed[0] + app->odo.wheel_speed[1]) + pr);
    fs->wheel_v_valid = 1u;
}

/* The estimate the supervisor and the controller get from an accepted
 * sample: pitch (from the pitch source when one is set), rates, roll, and
 * the earth-vertical specific force minus g (the lift detector). */
static void take_estimate(fw_app_t *app, const fusion_sample_t *fs, ctl_sup_input_t *si)
{
    fw_snapshot_t *sn = &app->snap;
    fusion_euler_t e;
    float w[3], R[9]; /* the attitude as a matrix: the angles and the vertical from one */
    fusion_get_quat(&app->fusion, sn->q);
    fusion_quat_to_matrix(sn->q, R);
    fusion_matrix_to_euler(R, &e);
    fusion_get_rate(&app->fusion, w);
    float p = e.pitch, pr = w[1];
    if (app->cfg.pitch_source && app->cfg.pitch_source(app->cfg.pitch_source_ctx, fs, e.pitch, w[1], &p, &pr) != 0) {
        p = pr = 0.0f;
        si->estimate_nonfinite = 1;
    }
    app->pitch = p;
    app->pitch_rate = pr;
    app->roll = e.roll;
    app->yaw_rate = w[2];
    sn->t_us = fs->t_us;
    sn->roll = e.roll;
    sn->pitch = p;
    sn->yaw = e.yaw;
    sn->pitch_rate = pr;
    sn->yaw_rate = w[2];
    fusion_get_bias(&app->fusion, sn->bias);
    /* the earth-vertical specific force: the z row of R (fusion_quat_rotate's bits) */
    app->vert_acc = (R[6] * fs->acc[0] + R[7] * fs->acc[1] + R[8] * fs->acc[2]) - FW_G;
}

/* 2. Fusion (it rejects non-finite and over-range samples itself), then the
 * estimate; fs is NULL when no sample came this tick. */
static void stage_fusion(fw_app_t *app, const fusion_sample_t *fs, ctl_sup_input_t *si)
{
    fw_snapshot_t *sn = &app->snap;
    if (fs) {
        sn->fusion_flags = fusion_step(&app->fusion, fs);
        si->sample_valid &= (uint8_t) !(sn->fusion_flags & FUSION_FLAG_SAMPLE_REJECTED);
        if (si->sample_valid) {
            take_estimate(app, fs, si);
        }
    } else {
        sn->fusion_flags = fusion_flags(&app->fusion);
    }
    uint32_t ff = sn->fusion_flags;
    si->fusion_ready = (uint8_t) !(ff & FUSION_FLAG_INITIALISING);
    si->fusion_fault = (uint8_t)((ff & (FUSION_FLAG_FAULT | FUSION_FLAG_STUCK)) != 0u);
    si->pitch = app->pitch;
    si->roll = app->roll;
    si->vert_acc = si->sample_valid ? app->vert_acc : 0.0f;
    si->pitch_rate = app->pitch_rate;
    si->estimate_nonfinite |= (uint8_t) !(((app->yaw_rate - app->yaw_rate) + (app->pitch - app->pitch)) +
                                              ((app->pitch_rate - app->pitch_rate) + (app->roll - app->roll)) ==
                                          0.0f);
}

/* A fault or stop input line: its level, or require_fault_line when it
 * cannot be read (a broken line is a fault when the board has to have it). */
static uint8_t read_line(const fw_app_t *app, hal_gpio_line_t line)
{
    const hal_gpio_t *g = app->hal->gpio;
    int v = 0;
    if (g->read(g->ctx, line, &v) == HAL_OK) {
        return (uint8_t)(v != 0);
    }
    return app->cfg.require_fault_line;
}

/* 3a. The supervisor's other inputs: fault lines, supply, saturation. */
static void read_safety_inputs(const fw_app_t *app, ctl_sup_input_t *si)
{
    const hal_power_t *pw = app->hal->power;
    si->motor_fault = read_line(app, HAL_GPIO_MOTOR_FAULT) | app->motor_io_fail;
    si->stop_button = read_line(app, HAL_GPIO_STOP_BUTTON);
    si->watchdog_fault = app->wd_fail;
    if (pw && pw->supply_v) {
        float volts = 0.0f;
        if (pw->supply_v(pw->ctx, &volts) == HAL_OK) {
            si->supply_present = 1;
            si->supply_v = volts;
        } else if (app->cfg.require_power) {
            si->supply_present = 1;
            si->supply_v = -1.0f; /* out of range: counts toward a supply stop */
        }
    }
    si->ctl_saturated = (uint8_t)((app->ctl_flags & CTL_OUT_SATURATED) != 0u);
}

/* 4. Control: the balance law's duties into co. 0 when the command must
 * not reach the motors (a non-finite value: the supervisor faults). */
static int stage_control(fw_app_t *app, int odo_ok, ctl_balance_output_t *co)
{
    fw_snapshot_t *sn = &app->snap;
    if (!app->motors_on) {
        ctl_balance_reset(&app->ctl);
    }
    ctl_balance_input_t ci = {app->pitch,      app->pitch_rate,   app->yaw_rate,
                              app->lean_cmd,   app->yaw_rate_cmd, {app->odo.wheel_speed[0], app->odo.wheel_speed[1]},
                              (uint32_t)odo_ok};
    app->ctl_flags = ctl_balance_step(&app->ctl, &ci, co);
    sn->pitch_setpoint = co->pitch_setpoint;
    sn->speed_est = co->speed_est;
    sn->speed_source = (uint8_t)co->speed_source;
    /* Last stage: a non-finite command never reaches a motor. */
    if ((app->ctl_flags & CTL_OUT_NONFINITE) || !ctl_finite(co->duty[0]) || !ctl_finite(co->duty[1])) {
        ctl_sup_force_fault(&app->sup, CTL_STOP_NONFINITE);
        return 0;
    }
    return 1;
}

/* Driver enable line and the PWM enable, once on the way into BALANCING. */
static int motors_enable(fw_app_t *app)
{
    const hal_board_t *h = app->hal;
    if (!app->motors_on) {
        if (h->gpio->write(h->gpio->ctx, HAL_GPIO_MOTOR_ENABLE, 1) != HAL_OK ||
            h->motor->enable(h->motor->ctx, 1) != HAL_OK) {
            return 0;
        }
        app->motors_on = 1;
    }
    return 1;
}

/* 5. Motors: the duties when allowed, else off. A driver that refuses
 * either is a motor fault, and the motors go off in this step. */
static void stage_motors(fw_app_t *app, int allowed, const ctl_balance_output_t *co)
{
    const hal_motor_t *m = app->hal->motor;
    if (allowed && (!motors_enable(app) || m->set(m->ctx, co->duty) != HAL_OK)) {
        ctl_sup_force_fault(&app->sup, CTL_STOP_MOTOR_FAULT);
        allowed = 0;
    }
    if (allowed) {
        app->snap.cmd[0] = co->duty[0];
        app->snap.cmd[1] = co->duty[1];
    } else {
        app->ctl_flags = 0;
        motors_off(app);
    }
}

/* 6. Telemetry: the snapshot completed and handed to the hook (a tap: it
 * cannot change the step). */
static void stage_telemetry(fw_app_t *app, uint32_t c0)
{
    const hal_clock_t *clk = app->hal->clock;
    fw_snapshot_t *sn = &app->snap;
    sn->sup_state = (uint8_t)app->sup.state;
    sn->stop_reason = (uint8_t)app->sup.reason;
    sn->motors_enabled = app->motors_on;
    if (clk->cycles) {
        uint32_t c = clk->cycles(clk->ctx) - c0;
        sn->step_cycles = c;
        if (c > sn->step_cycles_max) {
            sn->step_cycles_max = c;
        }
    }
    if (app->hook) {
        app->hook(app->hook_ctx, sn);
    }
}

/* 7. Watchdog. */
static void stage_watchdog(const fw_app_t *app)
{
    const hal_watchdog_t *wd = app->hal->watchdog;
    wd->kick(wd->ctx);
}

hal_status_t fw_app_step(fw_app_t *app)
{
    if (!app || !app->initialised) {
        return HAL_E_PARAM;
    }
    ctl_sup_input_t si = {0};
    uint32_t c0 = stage_tick(app, &si);
    fusion_sample_t fs;
    hal_status_t rs = stage_read_imu(app, &fs, &si);
    if (rs == HAL_E_EOF) {
        /* a recorded source has ended: stop for good */
        app->eof = 1;
        ctl_sup_force_stop(&app->sup, CTL_STOP_EOF);
        motors_off(app);
    } else {
        int odo_ok = read_odometry(app); /* before the fusion: it uses the wheel speed too */
        app->snap.wheel_v = 0.0f;
        app->snap.wheel_v_valid = 0u;
        if (rs == HAL_OK) {
            odometry_to_fusion(app, odo_ok, &fs);
            /* the telemetry's WheelV (UPR_ImuTime): a non-finite speed (a NaN
             * gyro in its pitch-rate term) is no reading for the fusion either */
            if (fs.wheel_v_valid && fs.wheel_v - fs.wheel_v == 0.0f) {
                app->snap.wheel_v = fs.wheel_v;
                app->snap.wheel_v_valid = 1u;
            }
        }
        stage_fusion(app, rs == HAL_OK ? &fs : NULL, &si);
        read_safety_inputs(app, &si);
        int allowed = ctl_sup_step(&app->sup, &si); /* a stop takes effect in this step */
        ctl_balance_output_t co = {0};
        if (allowed) {
            allowed = stage_control(app, odo_ok, &co);
        }
        stage_motors(app, allowed, &co);
    }
    stage_telemetry(app, c0);
    stage_watchdog(app);
    return rs == HAL_E_EOF ? HAL_E_EOF : HAL_OK;
}

int fw_app_command(fw_app_t *app, fw_command_t cmd)
{
    if (!app || !app->initialised) {
        return CTL_SUP_E_STATE;
    }
    int r;
    switch (cmd) {
    case FW_CMD_OPERATOR_STOP:
        r = ctl_sup_command(&app->sup, CTL_SUP_CMD_OPERATOR_STOP);
        break;
    case FW_CMD_ARM_REQUEST:
        r = app->eof ? (int)CTL_STOP_EOF : ctl_sup_command(&app->sup, CTL_SUP_CMD_ARM);
        break;
    case FW_CMD_DISARM:
        r = ctl_sup_command(&app->sup, CTL_SUP_CMD_DISARM);
        break;
    case FW_CMD_CLEAR_FAULT:
        /* the recorded source is gone, or the stored parameters failed
         * validation (until a valid set is stored): causes CLEAR cannot remove */
        r = app->eof              ? (int)CTL_STOP_EOF
            : app->params_invalid ? (int)CTL_STOP_PARAMS
                                  : ctl_sup_command(&app->sup, CTL_SUP_CMD_CLEAR_FAULT);
        break;
    default:
        r = CTL_SUP_E_STATE;
        break;
    }
    app->snap.sup_state = (uint8_t)app->sup.state;
    app->snap.stop_reason = (uint8_t)app->sup.reason;
    return r;
}

void fw_app_set_store(fw_app_t *app, const fw_store_status_t *st)
{
    if (!app || !app->initialised || !st) {
        return;
    }
    app->store = *st;
    app->snap.store_status = st->result;
    app->params_invalid = st->result == FW_STORE_INVALID;
    if (app->params_invalid) {
        ctl_sup_force_fault(&app->sup, CTL_STOP_PARAMS);
        app->snap.sup_state = (uint8_t)app->sup.state;
        app->snap.stop_reason = (uint8_t)app->sup.reason;
    }
}

void fw_app_set_drive(fw_app_t *app, float lean_rad, float yaw_rate_cmd)
{
    if (!app) {
        return;
    }
    if (ctl_finite(lean_rad)) {
        app->lean_cmd = lean_rad;
    }
    if (ctl_finite(yaw_rate_cmd)) {
        app->yaw_rate_cmd = yaw_rate_cmd;
    }
}

const fw_snapshot_t *fw_app_snapshot(const fw_app_t *app)
{
    return &app->snap;
}

void fw_app_set_telemetry(fw_app_t *app, fw_telemetry_hook_t hook, void *ctx)
{
    app->hook = hook;
    app->hook_ctx = ctx;
}
