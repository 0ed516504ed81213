/* Unit tests of the firmware step (firmware/app/fw_app.h) on the in-memory
 * board (tools/sim/sim_board.h): pipeline, every stop reason through the
 * step with motors off in the step of detection, NaN never reaching a
 * motor, EOF, deadline accounting, watchdog, mounting rotation, telemetry
 * hook, parameter table (and its ranges equal to the modules' own). */
#include <math.h>
#include <string.h>

#include "../control/check.h"
#include "fw_app.h"
#include "fw_params.h"
#include "sim_board.h"

static fw_app_t app;
static sim_board_t bd;
static uint32_t t_us;
static uint32_t rng = 12345u;

static float noise(float a)
{
    rng = rng * 1664525u + 1013904223u;
    return a * ((float)(rng >> 8) / 16777216.0f - 0.5f);
}

/* A level, still IMU sample (with a little noise: no stuck sensor). */
static hal_imu_sample_t level(void)
{
    hal_imu_sample_t s;
    memset(&s, 0, sizeof s);
    s.t_us = t_us;
    for (int i = 0; i < 3; i++) {
        s.gyr[i] = noise(2e-3f);
        s.acc[i] = noise(2e-2f);
    }
    s.acc[2] += 9.80665f;
    return s;
}

static hal_status_t step_with(const hal_imu_sample_t *s)
{
    sim_board_put_sample(&bd, s);
    t_us += 2000u;
    return fw_app_step(&app);
}

static void steps(int n)
{
    for (int k = 0; k < n; k++) {
        hal_imu_sample_t s = level();
        step_with(&s);
    }
}

static int motors_off(void)
{
    return !bd.enabled && bd.duty[0] == 0.0f && bd.duty[1] == 0.0f && bd.gpio[HAL_GPIO_MOTOR_ENABLE] == 0;
}

static const fw_snapshot_t *snap(void) { return fw_app_snapshot(&app); }

/* Fresh app, armed and balancing on a level still vehicle. */
static void start(int balance)
{
    fw_config_t c;
    fw_config_default(&c);
    sim_board_init(&bd, 1);
    t_us = 0;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    CHECK(motors_off());
    if (balance) {
        fw_app_command(&app, FW_CMD_ARM_REQUEST);
        steps(600); /* 0.5 s fusion init + 0.5 s arming */
        CHECK_MSG(snap()->sup_state == CTL_SUP_BALANCING, "state %u reason %u flags 0x%x",
                  snap()->sup_state, snap()->stop_reason, snap()->fusion_flags);
        CHECK(bd.enabled && bd.gpio[HAL_GPIO_MOTOR_ENABLE] == 1 && snap()->motors_enabled);
    }
}

static void test_init(void)
{
    fw_config_t c;
    fw_config_default(&c);
    CHECK(c.rate_hz == 500.0f);
    sim_board_init(&bd, 1);
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    CHECK(bd.wd_started && bd.wd_timeout_ms == c.watchdog_ms);
    fw_config_t b = c;
    b.rate_hz = 10.0f;
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    b = c;
    b.mount[0] = 2.0f; /* not a rotation */
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    b = c;
    b.mount[0] = -1.0f; /* reflection: det -1 */
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    b = c;
    b.ctl.kp = NAN;
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    b = c;
    b.sup.stale_time_s = 0.0f;
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    hal_board_t nb = bd.board;
    nb.imu = NULL;
    CHECK(fw_app_init(&app, &c, &nb) < 0);
    b = c;
    b.require_power = 1;
    nb = bd.board;
    nb.power = NULL;
    CHECK(fw_app_init(&app, &b, &nb) < 0);
    /* not armed without a request, however long */
    start(0);
    steps(2000);
    CHECK(snap()->sup_state == CTL_SUP_DISARMED && motors_off());
    CHECK(bd.kicks == 2000u);
    CHECK(snap()->sample_counter == 2000u);
}

static void test_balancing_pipeline(void)
{
    start(1);
    /* leaning forward (gyro pitches the estimate forward): drives forward */
    for (int k = 0; k < 25; k++) {
        hal_imu_sample_t s = level();
        s.gyr[1] = 0.2f;
        step_with(&s);
    }
    CHECK(snap()->pitch > 0.0f && bd.duty[0] > 0.0f && bd.duty[1] > 0.0f);
    CHECK(snap()->cmd[0] == bd.duty[0]);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
}

typedef struct {
    const char *name;
    ctl_sup_reason_t reason;
    ctl_sup_state_t state;
} expect_t;

/* Applies the cause each step until the state leaves BALANCING; checks the
 * motors are off in that very step and the reason. */
static void expect_stop(const expect_t *e, void (*cause)(hal_imu_sample_t *s, int k), int max_steps)
{
    int k;
    for (k = 0; k < max_steps; k++) {
        hal_imu_sample_t s = level();
        cause(&s, k);
        step_with(&s);
        if (snap()->sup_state != CTL_SUP_BALANCING) break;
        CHECK(bd.enabled);
    }
    CHECK_MSG(k < max_steps, "%s: no stop within %d steps", e->name, max_steps);
    CHECK_MSG(motors_off(), "%s: motors still on in the step of detection", e->name);
    CHECK_MSG(snap()->sup_state == e->state && snap()->stop_reason == e->reason, "%s: state %u reason %u",
              e->name, snap()->sup_state, snap()->stop_reason);
    CHECK(!snap()->motors_enabled && snap()->cmd[0] == 0.0f);
    CHECK(bd.nonfinite_duty == 0u);
    /* never re-arms by itself; an ARM request in FAULT/STOPPED is ignored */
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(1500);
    CHECK_MSG(motors_off() && snap()->sup_state == e->state, "%s: re-armed", e->name);
}

static void c_none(hal_imu_sample_t *s, int k) { (void)s; (void)k; }
static void c_tilt(hal_imu_sample_t *s, int k) { (void)k; s->gyr[1] = 2.0f; }
static void c_nan(hal_imu_sample_t *s, int k) { (void)k; s->gyr[0] = NAN; }
static void c_inf(hal_imu_sample_t *s, int k) { (void)k; s->acc[2] = INFINITY; }
static hal_imu_sample_t stuck_sample;
static void c_clip(hal_imu_sample_t *s, int k) { (void)k; s->flags |= HAL_IMU_GYR_OVERRANGE; }
static void c_lift(hal_imu_sample_t *s, int k) { (void)k; s->acc[2] += 4.0f; }
static void c_stuck(hal_imu_sample_t *s, int k)
{
    if (k == 0) stuck_sample = *s;
    uint32_t t = s->t_us;
    *s = stuck_sample;
    s->t_us = t;
}

static void test_stop_reasons(void)
{
    const fw_config_t *c = &app.cfg;

    start(1);
    expect_t e1 = {"tilt", CTL_STOP_TILT, CTL_SUP_FAULT};
    expect_stop(&e1, c_tilt, 200);

    start(1);
    bd.gpio[HAL_GPIO_MOTOR_FAULT] = 1;
    expect_t e2 = {"motor fault line", CTL_STOP_MOTOR_FAULT, CTL_SUP_FAULT};
    expect_stop(&e2, c_none, 2);
    /* clearing is refused while the line is asserted, then allowed */
    fw_app_command(&app, FW_CMD_CLEAR_FAULT);
    CHECK(snap()->sup_state == CTL_SUP_FAULT);
    bd.gpio[HAL_GPIO_MOTOR_FAULT] = 0;
    steps(2);
    fw_app_command(&app, FW_CMD_CLEAR_FAULT);
    CHECK(snap()->sup_state == CTL_SUP_DISARMED);
    steps(10);
    CHECK(motors_off()); /* needs a new ARM */
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(300);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING && bd.enabled);

    start(1);
    bd.gpio[HAL_GPIO_STOP_BUTTON] = 1;
    expect_t e3 = {"stop button", CTL_STOP_OPERATOR, CTL_SUP_STOPPED};
    expect_stop(&e3, c_none, 2);
    bd.gpio[HAL_GPIO_STOP_BUTTON] = 0;

    start(1);
    bd.gpio_read_status = HAL_E_IO; /* required lines unreadable */
    expect_t e4 = {"fault line unreadable", CTL_STOP_MOTOR_FAULT, CTL_SUP_FAULT};
    expect_stop(&e4, c_none, 2);
    bd.gpio_read_status = HAL_OK;

    start(1);
    bd.supply_v = 20.0f;
    expect_t e5 = {"undervoltage", CTL_STOP_SUPPLY, CTL_SUP_FAULT};
    expect_stop(&e5, c_none, (int)(c->sup.supply_time_s * c->rate_hz) + 2);
    bd.supply_v = 48.0f;

    start(1);
    bd.supply_v = NAN;
    expect_t e6 = {"supply NaN", CTL_STOP_NONFINITE, CTL_SUP_FAULT};
    expect_stop(&e6, c_none, 2);
    bd.supply_v = 48.0f;

    start(1);
    expect_t e7 = {"NaN gyro", CTL_STOP_NONFINITE, CTL_SUP_FAULT};
    expect_stop(&e7, c_nan, (int)(c->sup.stale_time_s * c->rate_hz) + 2);

    start(1);
    expect_t e8 = {"inf accel", CTL_STOP_NONFINITE, CTL_SUP_FAULT};
    expect_stop(&e8, c_inf, (int)(c->sup.stale_time_s * c->rate_hz) + 2);

    start(1);
    expect_t e9 = {"stuck sensor", CTL_STOP_FUSION, CTL_SUP_FAULT};
    expect_stop(&e9, c_stuck, (int)(c->fusion.stuck_time_s * c->rate_hz) + 20);

    start(1);
    expect_t e11 = {"gyro at full scale", CTL_STOP_IMU_STALE, CTL_SUP_FAULT};
    expect_stop(&e11, c_clip, (int)(c->sup.stale_time_s * c->rate_hz) + 2);

    start(1);
    expect_t e10 = {"lift", CTL_STOP_LIFT, CTL_SUP_FAULT};
    expect_stop(&e10, c_lift, (int)((c->sup.lift_time_s + 0.2f) * c->rate_hz));

    /* stale: no new sample (HAL_E_AGAIN), then a bus timeout */
    for (int variant = 0; variant < 2; variant++) {
        start(1);
        int k, lim = (int)(c->sup.stale_time_s * c->rate_hz + 0.5f);
        for (k = 0; k < 100; k++) {
            if (variant == 0) {
                bd.imu_fresh = 0;
            } else {
                bd.imu_status = HAL_E_TIMEOUT;
            }
            fw_app_step(&app);
            if (snap()->sup_state != CTL_SUP_BALANCING) break;
        }
        bd.imu_status = HAL_OK;
        CHECK_MSG(k == lim - 1, "stale after %d steps, expected %d", k + 1, lim);
        CHECK(motors_off() && snap()->stop_reason == CTL_STOP_IMU_STALE);
    }

    /* deadline: missed ticks */
    start(1);
    bd.missed_next = c->sup.deadline_miss_max;
    steps(1);
    CHECK(motors_off() && snap()->stop_reason == CTL_STOP_DEADLINE);
    CHECK(snap()->overruns == c->sup.deadline_miss_max);
    start(1);
    bd.missed_next = 1; /* one late tick: counted, tolerated */
    steps(1);
    CHECK(snap()->overruns == 1u && snap()->sup_state == CTL_SUP_BALANCING);
    steps(5);
    for (uint32_t i = 0; i < c->sup.deadline_miss_max; i++) {
        bd.missed_next = 1;
        steps(1);
    }
    CHECK(motors_off() && snap()->stop_reason == CTL_STOP_DEADLINE);
    start(1);
    bd.tick_status = HAL_E_IO; /* a broken tick source is a deadline failure */
    steps(1);
    bd.tick_status = HAL_OK;
    CHECK(motors_off() && snap()->stop_reason == CTL_STOP_DEADLINE);

    /* motor driver call fails */
    start(1);
    bd.motor_status = HAL_E_IO;
    steps(1);
    CHECK(!bd.enabled && snap()->stop_reason == CTL_STOP_MOTOR_FAULT);
    bd.motor_status = HAL_OK;

    /* operator commands */
    start(1);
    fw_app_command(&app, FW_CMD_OPERATOR_STOP);
    steps(1);
    CHECK(motors_off() && snap()->sup_state == CTL_SUP_STOPPED && snap()->stop_reason == CTL_STOP_OPERATOR);
    start(1);
    fw_app_command(&app, FW_CMD_DISARM);
    steps(1);
    CHECK(motors_off() && snap()->sup_state == CTL_SUP_DISARMED && snap()->stop_reason == CTL_STOP_DISARM);

    /* watchdog reset at boot: starts latched in FAULT */
    fw_config_t cfg;
    fw_config_default(&cfg);
    sim_board_init(&bd, 1);
    bd.wd_caused_reset = 1;
    CHECK(fw_app_init(&app, &cfg, &bd.board) == 0);
    CHECK(snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == CTL_STOP_WATCHDOG);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(1000);
    CHECK(motors_off() && snap()->sup_state == CTL_SUP_FAULT);
}

/* NaN/inf in any IMU channel, for a few samples: the vehicle keeps
 * balancing, and no non-finite value ever reaches a motor. */
static void test_nan_never_reaches_motor(void)
{
    start(1);
    for (int ch = 0; ch < 6; ch++) {
        for (int k = 0; k < 3; k++) {
            hal_imu_sample_t s = level();
            float *p = ch < 3 ? &s.gyr[ch] : &s.acc[ch - 3];
            *p = (k & 1) ? INFINITY : NAN;
            step_with(&s);
            CHECK(isfinite(bd.duty[0]) && isfinite(bd.duty[1]));
            CHECK(isfinite(snap()->pitch) && isfinite(snap()->pitch_rate));
        }
        steps(20);
    }
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
    CHECK(bd.nonfinite_duty == 0u && bd.set_calls > 0u);
    /* NaN in the operator inputs is ignored */
    fw_app_set_drive(&app, NAN, INFINITY);
    steps(5);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING && isfinite(bd.duty[0]));
}

static void test_eof(void)
{
    start(1);
    bd.imu_status = HAL_E_EOF;
    CHECK(fw_app_step(&app) == HAL_E_EOF);
    CHECK(motors_off() && snap()->stop_reason == CTL_STOP_EOF);
    bd.imu_status = HAL_OK;
    CHECK(fw_app_step(&app) == HAL_E_EOF); /* stays ended */
    fw_app_command(&app, FW_CMD_CLEAR_FAULT);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(600);
    CHECK(motors_off());
}

/* Mounting: an IMU turned 90 deg about z (IMU x = vehicle left). A vehicle
 * pitched forward by 3 deg must read pitch +3 deg after the rotation. */
static void test_mounting(void)
{
    fw_config_t c;
    fw_config_default(&c);
    /* v = M i with i_x = -v_y... rows: vehicle x = IMU -y, vehicle y = IMU x, z = z */
    const float m[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    memcpy(c.mount, m, sizeof m);
    sim_board_init(&bd, 1);
    t_us = 0;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    float th = 3.0f * 3.14159265f / 180.0f;
    for (int k = 0; k < 400; k++) {
        hal_imu_sample_t s = level();
        /* vehicle-frame specific force (-g sin th, 0, g cos th) seen in IMU axes:
         * IMU x = vehicle y, IMU y = -vehicle x */
        float fv[3] = {-9.80665f * sinf(th), 0.0f, 9.80665f * cosf(th)};
        s.acc[0] = fv[1] + noise(2e-2f);
        s.acc[1] = -fv[0] + noise(2e-2f);
        s.acc[2] = fv[2] + noise(2e-2f);
        step_with(&s);
    }
    CHECK_MSG(fabsf(snap()->pitch - th) < 0.2f * 3.14159265f / 180.0f, "pitch %g", (double)snap()->pitch);
    CHECK(fabsf(snap()->roll) < 0.2f * 3.14159265f / 180.0f);
}

static int hook_calls;
static uint32_t hook_last_counter;
static void hook(void *ctx, const fw_snapshot_t *s)
{
    (void)ctx;
    hook_calls++;
    hook_last_counter = s->sample_counter;
}

static void test_hook_and_counters(void)
{
    start(0);
    fw_app_set_telemetry(&app, hook, NULL);
    steps(10);
    CHECK(hook_calls == 10 && hook_last_counter == snap()->sample_counter);
    CHECK(bd.kicks == 10u);
}

static void test_params(void)
{
    start(0);
    size_t n = fw_param_count();
    CHECK(n >= 20u);
    for (size_t i = 0; i < n; i++) {
        const fw_param_info_t *p = fw_param_at(i);
        CHECK(p && p->name && p->unit && p->min <= p->max);
        CHECK(fw_param_find(p->id) == p);
        for (size_t j = i + 1; j < n; j++) CHECK(fw_param_at(j)->id != p->id);
        float v = -1.0f;
        CHECK(fw_param_get(&app, p->id, &v) == HAL_OK);
        CHECK_MSG(v >= p->min && v <= p->max, "%s default %g outside [%g, %g]", p->name, (double)v,
                  (double)p->min, (double)p->max);
        /* setting the current value back is always accepted */
        CHECK_MSG(fw_param_set(&app, p->id, v) == HAL_OK, "%s", p->name);
        CHECK(fw_param_set(&app, p->id, p->max + 1.0f + fabsf(p->max)) == HAL_E_RANGE);
        CHECK(fw_param_set(&app, p->id, NAN) == HAL_E_RANGE);
    }
    CHECK(fw_param_at(n) == NULL);
    CHECK(fw_param_set(&app, 9999u, 1.0f) == HAL_E_PARAM);
    float v;
    CHECK(fw_param_get(&app, 9999u, &v) == HAL_E_PARAM);
    /* kp changes the controller live */
    CHECK(fw_param_set(&app, 100u, 1234.0f) == HAL_OK);
    CHECK(fw_param_get(&app, 100u, &v) == HAL_OK && v == 1234.0f);
    CHECK(app.ctl.s.kp == 1234.0f);
    /* a combination the module rejects: supply max below min */
    CHECK(fw_param_set(&app, 210u, 10.0f) == HAL_E_RANGE);
    CHECK(fw_param_get(&app, 210u, &v) == HAL_OK && v == app.cfg.sup.supply_max_v && v > 10.0f);
    /* integer parameter */
    CHECK(fw_param_set(&app, 208u, 5.0f) == HAL_OK && app.sup.s.deadline_miss_max == 5u);
    /* rate: only when not running; then everything runs at the new rate */
    CHECK(fw_param_set(&app, 1u, 250.0f) == HAL_OK && app.dt == 1.0f / 250.0f);
    start(1);
    CHECK(fw_param_set(&app, 1u, 250.0f) == HAL_E_AGAIN);
    CHECK(fw_param_set(&app, 112u, 0.3f) == HAL_E_AGAIN); /* wheel radius: not live */
    CHECK(fw_param_set(&app, 101u, 100.0f) == HAL_OK);     /* kd: live */
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
}

/* ---- wheel odometry ---- */

static double odo_angle[2];

/* One step with a fresh odometry reading: both wheels at w rad/s (relative
 * to the frame), ticks following the angle (90 edges/rev). */
static void odo_put(float w)
{
    hal_odometry_sample_t o;
    memset(&o, 0, sizeof o);
    o.t_us = t_us;
    for (int i = 0; i < 2; i++) {
        odo_angle[i] += (double)w * 0.002;
        o.wheel_speed[i] = w;
        o.ticks[i] = (uint32_t)(int32_t)floor(odo_angle[i] * 90.0 / 6.283185307179586);
    }
    sim_board_put_odometry(&bd, &o);
}

static void odo_steps(int n, float w)
{
    for (int k = 0; k < n; k++) {
        odo_put(w);
        hal_imu_sample_t s = level();
        step_with(&s);
        CHECK(isfinite(bd.duty[0]) && isfinite(bd.duty[1]));
    }
}

static void start_odo(void)
{
    fw_config_t c;
    fw_config_default(&c);
    sim_board_init(&bd, 1);
    sim_board_enable_odometry(&bd, 90u);
    t_us = 0;
    odo_angle[0] = odo_angle[1] = 0.0;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    odo_steps(600, 0.0f);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
}

/* The speed loop uses a plausible reading; a failed or implausible one
 * (error code, NaN/inf, over range, tick jump, the same reading again, no
 * reading) is refused and counted, the last good one serves for
 * odo_stale_steps steps, then the model takes over (odo_fallbacks); never
 * a non-finite motor command, never a stop. */
static void test_odometry(void)
{
    fw_config_t c;
    fw_config_default(&c);
    CHECK(c.odo_stale_steps == 10u && c.odo_rate_max == 80.0f);
    const uint32_t stale = c.odo_stale_steps;
    /* configuration */
    sim_board_init(&bd, 1);
    sim_board_enable_odometry(&bd, 90u);
    fw_config_t b = c;
    b.odo_stale_steps = 0u;
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    b = c;
    b.odo_rate_max = NAN;
    CHECK(fw_app_init(&app, &b, &bd.board) < 0);
    hal_odometry_t no_read = {NULL, 90u, &bd};
    hal_board_t nb = bd.board;
    nb.odometry = &no_read;
    CHECK(fw_app_init(&app, &c, &nb) < 0);
    hal_odometry_t no_cpr = bd.odometry;
    no_cpr.counts_per_rev = 0u;
    nb.odometry = &no_cpr;
    CHECK(fw_app_init(&app, &c, &nb) < 0);
    /* without a sensor: the model, nothing counted */
    start(1);
    steps(100);
    CHECK(!snap()->odo_valid && snap()->speed_source == c.ctl.speed_model && snap()->odo_rejects == 0u);

    /* good readings: measured, speed = r * w (pitch rate ~0) */
    start_odo();
    CHECK(bd.odo_reads >= 600u);
    odo_steps(1500, 2.0f); /* 10 observer time constants */
    CHECK(snap()->odo_valid && snap()->speed_source == CTL_SPEED_WHEELS);
    CHECK_MSG(fabsf(snap()->speed_est - 2.0f * c.ctl.wheel_radius) < 0.05f, "speed %g",
              (double)snap()->speed_est);
    CHECK(snap()->wheel_rate[0] == 2.0f && snap()->odo_rejects == 0u && snap()->odo_fallbacks == 0u);

    /* each bad reading: refused and counted; the last good one serves for
     * `stale` steps, then the model; good readings bring it back */
    for (int kind = 0; kind < 6; kind++) {
        uint32_t rej0 = snap()->odo_rejects, fb0 = snap()->odo_fallbacks;
        for (uint32_t k = 0; k < stale + 5u; k++) {
            if (kind == 0) {
                odo_put(2.0f);
                bd.odo.wheel_speed[1] = NAN;
            } else if (kind == 1) {
                odo_put(2.0f);
                bd.odo.wheel_speed[0] = INFINITY;
            } else if (kind == 2) {
                odo_put(2.0f);
                bd.odo.wheel_speed[1] = -1000.0f; /* beyond odo_rate_max */
            } else if (kind == 3) {
                odo_put(2.0f);
                bd.odo.ticks[0] += 5000u * (k + 1u); /* the count jumps */
            } else if (kind == 4) {
                bd.odo_fresh = 1; /* stuck driver: the same reading again */
            } else {
                bd.odo_status = HAL_E_IO;
            }
            hal_imu_sample_t s = level();
            step_with(&s);
            CHECK(isfinite(bd.duty[0]) && isfinite(bd.duty[1]));
            if (k < stale) {
                CHECK_MSG(snap()->odo_valid, "kind %d step %u: dropped before the stale limit", kind, (unsigned)k);
            }
        }
        CHECK_MSG(!snap()->odo_valid && snap()->speed_source == c.ctl.speed_model, "kind %d: still measured",
                  kind);
        CHECK_MSG(snap()->odo_fallbacks == fb0 + 1u, "kind %d: fallbacks %u", kind, (unsigned)snap()->odo_fallbacks);
        if (kind == 4) {
            CHECK(snap()->odo_rejects == rej0); /* stale, not refused */
        } else {
            CHECK_MSG(snap()->odo_rejects == rej0 + stale + 5u, "kind %d: rejects %u", kind,
                      (unsigned)(snap()->odo_rejects - rej0));
        }
        CHECK(snap()->sup_state == CTL_SUP_BALANCING && bd.enabled);
        bd.odo_status = HAL_OK;
        odo_steps(2, 2.0f);
        CHECK_MSG(snap()->odo_valid, "kind %d: did not come back", kind);
        odo_steps(200, 2.0f);
    }
    /* no new reading for a while (HAL_E_AGAIN): stale, then the model */
    for (uint32_t k = 0; k <= stale; k++) steps(1);
    CHECK(!snap()->odo_valid);
    CHECK(bd.nonfinite_duty == 0u && snap()->sup_state == CTL_SUP_BALANCING);
    /* the odometry parameters */
    CHECK(fw_param_set(&app, 3u, 25.0f) == HAL_OK && app.cfg.odo_stale_steps == 25u);
    CHECK(fw_param_set(&app, 2u, 0.5f) == HAL_E_RANGE);
}

/* The published range of every ctl./sup. parameter (fw_params.c) is the
 * range the module itself accepts (ctl_balance.c / ctl_supervisor.c tables):
 * both ends accepted by the module's init, the next float (integer) beyond
 * each end refused. Two tables of one range must not drift apart: a
 * published range wider than the module's would make a CAN set fail, a
 * narrower one would hide a valid setting. */
static int module_accepts(const fw_config_t *c, int is_ctl)
{
    ctl_balance_t ctl;
    ctl_supervisor_t sup;
    const float dt = 1.0f / c->rate_hz;
    return is_ctl ? ctl_balance_init(&ctl, &c->ctl, dt) == CTL_OK : ctl_sup_init(&sup, &c->sup, dt) == 0;
}

static void put(fw_config_t *c, const fw_param_info_t *p, float v)
{
    unsigned char *dst = (unsigned char *)c + p->offset;
    if (p->type == FW_PARAM_U32) {
        uint32_t u = (uint32_t)v;
        memcpy(dst, &u, sizeof u);
    } else {
        memcpy(dst, &v, sizeof v);
    }
}

static void test_param_ranges_match_modules(void)
{
    const size_t ctl0 = offsetof(fw_config_t, ctl), sup0 = offsetof(fw_config_t, sup);
    const size_t ctl1 = ctl0 + sizeof(ctl_balance_settings_t), sup1 = sup0 + sizeof(ctl_sup_settings_t);
    size_t checked = 0;
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        int is_ctl = p->offset >= ctl0 && p->offset < ctl1;
        if (!is_ctl && !(p->offset >= sup0 && p->offset < sup1)) {
            continue; /* sys.*: checked by fw_param_set itself */
        }
        const int is_u32 = p->type == FW_PARAM_U32;
        const float below = is_u32 ? p->min - 1.0f : nextafterf(p->min, -INFINITY);
        const float above = is_u32 ? p->max + 1.0f : nextafterf(p->max, INFINITY);
        /* the supervisor's one cross-field rule, supply_max_v > supply_min_v:
         * the partner is moved out of the way (to its own other end) */
        const int is_smax = strcmp(p->name, "sup.supply_max_v") == 0, is_smin = strcmp(p->name, "sup.supply_min_v") == 0;
        const float ends[2] = {p->min, p->max};
        for (int e = 0; e < 2; e++) {
            fw_config_t c;
            fw_config_default(&c);
            if (is_smax) c.sup.supply_min_v = 0.0f;
            if (is_smin) c.sup.supply_max_v = 1000.0f;
            put(&c, p, ends[e]);
            int skip = (is_smax && e == 0) || (is_smin && e == 1); /* max = min is never valid */
            if (!skip) {
                CHECK_MSG(module_accepts(&c, is_ctl), "%s = %g (published end) refused by the module", p->name,
                          (double)ends[e]);
            }
        }
        const float out[2] = {below, above};
        for (int e = 0; e < 2; e++) {
            if (is_u32 && out[e] < 0.0f) continue; /* an unsigned field has no value below 0 */
            fw_config_t c;
            fw_config_default(&c);
            if (is_smax) c.sup.supply_min_v = 0.0f;
            if (is_smin) c.sup.supply_max_v = 1000.0f;
            put(&c, p, out[e]);
            CHECK_MSG(!module_accepts(&c, is_ctl), "%s = %.9g (outside the published range) accepted by the module",
                      p->name, (double)out[e]);
        }
        checked++;
    }
    /* every ctl_balance and ctl_sup settings field is published */
    CHECK_MSG(checked == sizeof(ctl_balance_settings_t) / 4u + sizeof(ctl_sup_settings_t) / 4u,
              "%zu ctl./sup. parameters published", checked);
}

int main(void)
{
    test_init();
    test_balancing_pipeline();
    test_stop_reasons();
    test_nan_never_reaches_motor();
    test_eof();
    test_mounting();
    test_hook_and_counters();
    test_params();
    test_odometry();
    test_param_ranges_match_modules();
    CHECK_DONE();
}
