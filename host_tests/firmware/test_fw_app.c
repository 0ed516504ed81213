/* SPDX-License-Identifier: Apache-2.0 */
/* Unit tests of the firmware step (firmware/app/fw_app.h) on the in-memory
 * board (tools/sim/sim_board.h): pipeline, every stop reason through the
 * step with motors off in the step of detection, NaN never reaching a
 * motor, EOF, deadline accounting, watchdog, mounting rotation, telemetry
 * hook, parameter table and change policy. */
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

static const fw_snapshot_t *snap(void)
{
    return fw_app_snapshot(&app);
}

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
        CHECK_MSG(snap()->sup_state == CTL_SUP_BALANCING, "state %u reason %u flags 0x%x", snap()->sup_state,
                  snap()->stop_reason, snap()->fusion_flags);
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
    CHECK_MSG(snap()->sup_state == e->state && snap()->stop_reason == e->reason, "%s: state %u reason %u", e->name,
              snap()->sup_state, snap()->stop_reason);
    CHECK(!snap()->motors_enabled && snap()->cmd[0] == 0.0f);
    CHECK(bd.nonfinite_duty == 0u);
    /* never re-arms by itself; an ARM request in FAULT/STOPPED is ignored */
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(1500);
    CHECK_MSG(motors_off() && snap()->sup_state == e->state, "%s: re-armed", e->name);
}

static void c_none(hal_imu_sample_t *s, int k)
{
    (void)s;
    (void)k;
}
static void c_tilt(hal_imu_sample_t *s, int k)
{
    (void)k;
    s->gyr[1] = 2.0f;
}
static void c_nan(hal_imu_sample_t *s, int k)
{
    (void)k;
    s->gyr[0] = NAN;
}
static void c_inf(hal_imu_sample_t *s, int k)
{
    (void)k;
    s->acc[2] = INFINITY;
}
static hal_imu_sample_t stuck_sample;
static void c_clip(hal_imu_sample_t *s, int k)
{
    (void)k;
    s->flags |= HAL_IMU_GYR_OVERRANGE;
}
static void c_lift(hal_imu_sample_t *s, int k)
{
    (void)k;
    s->acc[2] += 4.0f;
}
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

/* ---- the parameter table and the change policy (fw_params.h) ---- */

/* the id block and the part of fw_config_t of each module */
static int module_of(const fw_param_info_t *p, unsigned *id0, size_t *off0, size_t *size)
{
    static const struct {
        const char *prefix;
        unsigned id0;
        size_t off, size;
    } k_mod[] = {
        {"sys.", 1u, 0u, offsetof(fw_config_t, fusion)},
        {"ctl.", 100u, offsetof(fw_config_t, ctl), sizeof(ctl_balance_settings_t)},
        {"sup.", 200u, offsetof(fw_config_t, sup), sizeof(ctl_sup_settings_t)},
        {"fusion.", 300u, offsetof(fw_config_t, fusion), sizeof(fusion_settings_t)},
        {"cal.", 400u, offsetof(fw_config_t, cal), sizeof(fusion_cal_t)},
    };
    for (int m = 0; m < 5; m++) {
        if (strncmp(p->name, k_mod[m].prefix, strlen(k_mod[m].prefix)) == 0) {
            *id0 = k_mod[m].id0;
            *off0 = k_mod[m].off;
            *size = k_mod[m].size;
            return m;
        }
    }
    return -1;
}

static size_t type_size(const fw_param_info_t *p)
{
    return p->type == FW_PARAM_U8 ? 1u : 4u;
}

/* Every row of the table, on a configuration (the boot path) and the
 * schema's promises: both ends accepted, the next value beyond each end, a
 * fraction of an integer, NaN and inf refused with nothing changed; every
 * id and name unique and in its module's block; the rows cover every byte
 * of the modules' settings structs (fusion.rate_hz aside: sys.rate_hz). */
static void test_param_table(void)
{
    const size_t n = fw_param_count();
    fw_config_t d;
    fw_config_default(&d);
    CHECK(fw_config_check(&d) == FW_PARAM_OK);
    CHECK(fw_config_check(NULL) == FW_PARAM_E_RANGE);
    size_t covered[5] = {0, 0, 0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        const fw_param_info_t *p = fw_param_at(i);
        CHECK(p && p->name && p->unit && p->desc && p->desc[0] && p->min <= p->max);
        CHECK(fw_param_find(p->id) == p && fw_param_find_name(p->name) == p);
        CHECK(fw_param_class_name(p->cls) != NULL);
        for (size_t j = i + 1; j < n; j++) {
            CHECK_MSG(fw_param_at(j)->id != p->id && strcmp(fw_param_at(j)->name, p->name) != 0 &&
                          fw_param_at(j)->offset != p->offset,
                      "%s / %s", p->name, fw_param_at(j)->name);
        }
        unsigned id0;
        size_t off0, size;
        int m = module_of(p, &id0, &off0, &size);
        CHECK_MSG(m >= 0 && p->id >= id0 && p->id <= id0 + 98u + (id0 == 1u ? 0u : 1u), "%s: id %u", p->name, p->id);
        CHECK_MSG(m >= 0 && p->offset >= off0 && p->offset + type_size(p) <= off0 + size, "%s: offset", p->name);
        if (m >= 0) covered[m] += type_size(p);
        const float def = fw_config_param_get(&d, p);
        CHECK_MSG(def >= p->min && def <= p->max, "%s default %g outside [%g, %g]", p->name, (double)def,
                  (double)p->min, (double)p->max);
        const int is_int = p->type != FW_PARAM_F32;
        const float ends[2] = {p->min, p->max};
        const float out[5] = {is_int ? p->min - 1.0f : nextafterf(p->min, -INFINITY),
                              is_int ? p->max + 1.0f : nextafterf(p->max, INFINITY), NAN, INFINITY, -INFINITY};
        for (int e = 0; e < 2; e++) {
            fw_config_t c = d;
            CHECK_MSG(fw_config_param_set(&c, p, ends[e]) == FW_PARAM_OK && fw_config_param_get(&c, p) == ends[e],
                      "%s = %g (an end of its range) refused", p->name, (double)ends[e]);
        }
        for (int e = 0; e < 5; e++) {
            fw_config_t c = d;
            CHECK_MSG(fw_config_param_set(&c, p, out[e]) == FW_PARAM_E_RANGE && memcmp(&c, &d, sizeof c) == 0,
                      "%s = %.9g (outside its range) accepted", p->name, (double)out[e]);
        }
        if (is_int) {
            fw_config_t c = d;
            CHECK_MSG(fw_config_param_set(&c, p, p->min + 0.5f) == FW_PARAM_E_RANGE, "%s: a fraction", p->name);
            if (p->min == 0.0f) { /* -0 is the whole number 0 (found by fuzz_param_store) */
                CHECK_MSG(fw_config_param_set(&c, p, -0.0f) == FW_PARAM_OK && fw_config_param_get(&c, p) == 0.0f &&
                              !signbit(fw_config_param_get(&c, p)),
                          "%s = -0", p->name);
            }
        }
    }
    CHECK(fw_param_at(n) == NULL && fw_param_find(9999u) == NULL && fw_param_find_name("ctl.nope") == NULL &&
          fw_param_find_name(NULL) == NULL);
    CHECK(covered[1] == sizeof(ctl_balance_settings_t) && covered[2] == sizeof(ctl_sup_settings_t));
    CHECK(covered[3] == sizeof(fusion_settings_t) - sizeof(float) - 1u); /* rate_hz, one padding byte */
    CHECK(covered[0] == 4u * 4u + 2u + 9u * 4u);
    CHECK(covered[4] == sizeof(fusion_cal_t)); /* every calibration element is a row */
    /* the module's own check agrees with the table at both ends (same schema) */
    fw_config_t c = d;
    CHECK(fw_config_param_set(&c, fw_param_find_name("sup.stale_time_s"), 0.05f) == FW_PARAM_OK);
    CHECK(fw_config_check(&c) == FW_PARAM_OK && ctl_sup_settings_check(&c.sup, NULL) == 0);
    c.sup.stale_time_s = nextafterf(0.05f, 1.0f);
    CHECK(fw_config_check(&c) == FW_PARAM_E_RANGE && ctl_sup_settings_check(&c.sup, NULL) == CTL_E_SETTINGS);
    /* the calibration: the table and fusion_cal_check agree on the
     * diagonal / off-diagonal ranges and the determinant constraint */
    c = d;
    CHECK(fw_config_param_set(&c, fw_param_find_name("cal.acc_m_11"), 2.0f) == FW_PARAM_OK);
    CHECK(fw_config_check(&c) == FW_PARAM_OK && fusion_cal_check(&c.cal) == FUSION_OK);
    CHECK(fw_config_param_set(&c, fw_param_find_name("cal.acc_m_11"), 0.3f) == FW_PARAM_E_RANGE);
    CHECK(fw_config_param_set(&c, fw_param_find_name("cal.acc_m_12"), 0.3f) == FW_PARAM_E_RANGE);
    CHECK(fw_config_param_set(&c, fw_param_find_name("cal.acc_m_12"), 0.2f) == FW_PARAM_OK);
    c.cal.acc_m[4] = nextafterf(2.0f, 3.0f);
    CHECK(fw_config_check(&c) == FW_PARAM_E_RANGE && fusion_cal_check(&c.cal) == FUSION_E_SETTINGS);
    c = d;
    c.cal.acc_m[0] = c.cal.acc_m[4] = c.cal.acc_m[8] = 0.7f; /* each in range, det 0.343 */
    CHECK(fw_config_check(&c) == FW_PARAM_E_JOINT + 80 && fusion_cal_check(&c.cal) == FUSION_E_CONSTRAINT);
    CHECK(strcmp(fw_param_status_name((unsigned)fw_config_check(&c)), "Joint.cal.acc_m_conditioned") == 0);
    c = d;
    c.cal.mag_soft[0] = c.cal.mag_soft[4] = c.cal.mag_soft[8] = 0.3f; /* det 0.027 */
    CHECK(fw_config_check(&c) == FW_PARAM_E_JOINT + 81 && fusion_cal_check(&c.cal) == FUSION_E_CONSTRAINT);
    c.cal.mag_soft[8] = 5.0f; /* det 0.45 */
    CHECK(fw_config_check(&c) == FW_PARAM_OK && fusion_cal_check(&c.cal) == FUSION_OK);
    CHECK(fusion_cal_check(NULL) == FUSION_E_SETTINGS);
}

/* The status labels (the DBC's value table) and the constraints: names
 * and codes unique, codes in their module's block, labels "Joint.<name>". */
static void test_param_status_names(void)
{
    CHECK(strcmp(fw_param_status_name(FW_PARAM_OK), "Ok") == 0);
    CHECK(strcmp(fw_param_status_name(FW_PARAM_E_RUNNING), "NotWhileBalancing") == 0);
    CHECK(strcmp(fw_param_status_name(FW_PARAM_E_BOOT), "BootOnly") == 0);
    CHECK(strcmp(fw_param_status_name(FW_PARAM_E_UNSTABLE), "UnstableGains") == 0);
    CHECK(fw_param_status_name(8u) == NULL && fw_param_status_name(255u) == NULL);
    static const struct {
        const char *prefix;
        unsigned lo;
    } k_block[] = {{"fw.", 0u}, {"ctl.", 20u}, {"sup.", 40u}, {"fusion.", 60u}, {"cal.", 80u}};
    size_t nc = fw_param_constraint_count();
    CHECK(nc >= 7u);
    for (size_t k = 0; k < nc; k++) {
        const fw_param_constraint_t *c = fw_param_constraint_at(k);
        CHECK(c && c->name && c->label && c->why && strlen(c->why) > 20u);
        CHECK(strncmp(c->label, "Joint.", 6) == 0 && strcmp(c->label + 6, c->name) == 0);
        CHECK(fw_param_status_name(c->status) == c->label);
        int in_block = 0;
        for (int b = 0; b < 5; b++) {
            unsigned code = (unsigned)c->status - FW_PARAM_E_JOINT;
            in_block |= strncmp(c->name, k_block[b].prefix, strlen(k_block[b].prefix)) == 0 && code >= k_block[b].lo &&
                        code < k_block[b].lo + 20u;
        }
        CHECK_MSG(in_block, "%s: code %u", c->name, (unsigned)c->status);
        for (size_t j = k + 1; j < nc; j++) {
            CHECK(strcmp(c->name, fw_param_constraint_at(j)->name) != 0 &&
                  c->status != fw_param_constraint_at(j)->status);
        }
    }
    CHECK(fw_param_constraint_at(nc) == NULL);
}

/* code of the joint constraint with this name */
static int joint_code(const char *name)
{
    for (size_t k = 0; k < fw_param_constraint_count(); k++) {
        if (strcmp(fw_param_constraint_at(k)->name, name) == 0) return fw_param_constraint_at(k)->status;
    }
    CHECK_MSG(0, "no constraint %s", name);
    return -1;
}

static int set_name(const char *name, float v)
{
    return fw_param_set(&app, fw_param_find_name(name)->id, v);
}

/* Each joint constraint refuses at init and on a change, naming itself. */
static void test_param_joint(void)
{
    start(0);
    fw_config_t before = app.cfg;
    CHECK(set_name("sup.supply_max_v", 10.0f) == joint_code("sup.supply_window"));
    CHECK(set_name("ctl.lean_max", 0.0f) == FW_PARAM_OK && set_name("ctl.trim_max", 0.0f) == FW_PARAM_OK);
    CHECK(set_name("sup.tilt_pitch_limit", 0.08f) == joint_code("sup.arm_inside_tilt")); /* arm_pitch_max 0.087 */
    CHECK(set_name("ctl.lean_max", 0.2f) == FW_PARAM_OK && set_name("ctl.trim_max", 0.12f) == FW_PARAM_OK);
    CHECK(set_name("sup.arm_pitch_max", 0.2f) == FW_PARAM_OK && set_name("sup.arm_pitch_max", 0.087f) == FW_PARAM_OK);
    CHECK(set_name("sup.tilt_pitch_limit", 0.3f) == joint_code("fw.setpoint_inside_tilt")); /* 0.2 + 0.12 */
    CHECK(set_name("ctl.lean_max", 0.25f) == joint_code("fw.setpoint_inside_tilt"));        /* 0.37 >= 0.35 */
    CHECK(set_name("ctl.lean_max", 0.22f) == FW_PARAM_OK && set_name("ctl.lean_max", 0.2f) == FW_PARAM_OK);
    CHECK(set_name("ctl.body_j", 60.0f) == joint_code("ctl.body_inertia")); /* 78^2 / 94 = 64.7 */
    CHECK(set_name("fusion.init_time_s", 3.0f) == joint_code("fusion.init_before_timeout"));
    /* issue 11: the fusion's own range (0..0.1 s) refuses a long stuck time before the joint constraint */
    CHECK(set_name("fusion.stuck_time_s", 60.0f) == FW_PARAM_E_RANGE);
    CHECK(set_name("fusion.stuck_time_s", nextafterf(0.1f, 1.0f)) == FW_PARAM_E_RANGE);
    CHECK(memcmp(&app.cfg, &before, sizeof before) == 0);
    /* at init: BOOT values and the others, into a configuration */
    fw_config_t c;
    fw_config_default(&c);
    c.watchdog_ms = 3u; /* out of range */
    CHECK(fw_app_init(&app, &c, &bd.board) == HAL_E_RANGE && fw_config_check(&c) == FW_PARAM_E_RANGE);
    fw_config_default(&c);
    c.rate_hz = 100.0f;
    c.watchdog_ms = 19u; /* < two periods at 100 Hz */
    CHECK(fw_config_check(&c) == joint_code("fw.watchdog_period") &&
          fw_app_init(&app, &c, &bd.board) == HAL_E_CONSTRAINT);
    c.watchdog_ms = 20u;
    CHECK(fw_config_check(&c) == FW_PARAM_OK);
    fw_config_default(&c);
    c.mount[0] = -1.0f; /* a reflection */
    CHECK(fw_config_check(&c) == joint_code("fw.mount_rotation"));
    fw_config_default(&c);
    c.ctl.kp = 100.0f;
    CHECK(fw_config_check(&c) == FW_PARAM_E_UNSTABLE && fw_app_init(&app, &c, &bd.board) == HAL_E_CONSTRAINT);
}

/* Issue 11, "Live parameters": while BALANCING, CAN accepted kp = 0,
 * tilt_pitch_limit = 1.2, stale_time_s = 1, fusion_time_s = 1 and
 * deadline_miss_max = 1000. Now: gains only inside the stable region,
 * every DISARMED parameter refused while running, stale and fusion time
 * bounded to 50 ms even while disarmed; nothing changes on a refusal. */
static void test_param_policy_live(void)
{
    start(1);
    fw_config_t before = app.cfg;
    CHECK(set_name("ctl.kp", 0.0f) == FW_PARAM_E_UNSTABLE);
    CHECK(set_name("ctl.kp", 172.5f) == FW_PARAM_E_UNSTABLE); /* the bare stability limit: no margin */
    CHECK(set_name("ctl.kd", 0.0f) == FW_PARAM_E_UNSTABLE);
    CHECK(set_name("sup.tilt_pitch_limit", 1.2f) == FW_PARAM_E_RUNNING);
    CHECK(set_name("sup.stale_time_s", 1.0f) == FW_PARAM_E_RUNNING);
    CHECK(set_name("sup.fusion_time_s", 1.0f) == FW_PARAM_E_RUNNING);
    CHECK(set_name("sup.deadline_miss_max", 1000.0f) == FW_PARAM_E_RUNNING);
    CHECK(set_name("sup.arm_pitch_max", 0.1f) == FW_PARAM_E_RUNNING);
    CHECK(memcmp(&app.cfg, &before, sizeof before) == 0);
    /* every row: LIVE takes its own value back, DISARMED and BOOT refuse it */
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        float v;
        CHECK(fw_param_get(&app, p->id, &v) == HAL_OK);
        int want = p->cls == FW_PARAM_LIVE       ? FW_PARAM_OK
                   : p->cls == FW_PARAM_DISARMED ? FW_PARAM_E_RUNNING
                                                 : FW_PARAM_E_BOOT;
        CHECK_MSG(fw_param_set(&app, p->id, v) == want, "%s (%s) while balancing", p->name,
                  fw_param_class_name(p->cls));
    }
    CHECK(set_name("ctl.kp", 1234.0f) == FW_PARAM_OK && app.ctl.s.kp == 1234.0f);
    CHECK(set_name("ctl.kd", 100.0f) == FW_PARAM_OK && app.ctl.s.kd == 100.0f);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
    steps(50);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
    /* disarmed: the timing limits are bounded (50 ms), the arming limits too */
    fw_app_command(&app, FW_CMD_DISARM);
    steps(2);
    CHECK(snap()->sup_state == CTL_SUP_DISARMED);
    CHECK(set_name("sup.stale_time_s", 1.0f) == FW_PARAM_E_RANGE);
    CHECK(set_name("sup.fusion_time_s", 1.0f) == FW_PARAM_E_RANGE);
    CHECK(set_name("sup.arm_pitch_max", 0.5f) == FW_PARAM_E_RANGE);
    CHECK(set_name("sup.arm_time_s", 0.0f) == FW_PARAM_E_RANGE);
    CHECK(set_name("sup.stale_time_s", 0.05f) == FW_PARAM_OK && app.sup.s.stale_time_s == 0.05f);
    CHECK(set_name("sup.deadline_miss_max", 5.0f) == FW_PARAM_OK && app.sup.s.deadline_miss_max == 5u);
    CHECK(set_name("sup.deadline_miss_max", 5.5f) == FW_PARAM_E_RANGE);
    CHECK(fw_param_set(&app, 9999u, 1.0f) == FW_PARAM_E_UNKNOWN &&
          fw_param_set(NULL, 100u, 900.0f) == FW_PARAM_E_FAILED);
    float v;
    CHECK(fw_param_get(&app, 9999u, &v) == HAL_E_PARAM);
}

/* With the largest stale_time_s the table allows, a frozen IMU (no new
 * sample) stops the motors within 50 ms (issue 11: 1.2 s at stale_time_s
 * = 1 before). */
static void test_param_stale_bound(void)
{
    fw_config_t c;
    fw_config_default(&c);
    const fw_param_info_t *p = fw_param_find_name("sup.stale_time_s");
    CHECK(p->max <= 0.05f && fw_config_param_set(&c, p, p->max) == FW_PARAM_OK);
    sim_board_init(&bd, 1);
    t_us = 0;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(600);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING && bd.enabled);
    int k;
    for (k = 0; k < 1000 && bd.enabled; k++) {
        bd.imu_fresh = 0;
        fw_app_step(&app);
    }
    CHECK_MSG(k <= (int)(0.05f * c.rate_hz) + 1, "frozen IMU drove the motors %d steps", k);
    CHECK(snap()->stop_reason == CTL_STOP_IMU_STALE && motors_off());
}

/* Issue 11, "sys.rate_hz can be changed over CAN": it is BOOT now. No
 * value is taken at run time, in any state, and a refused (or any other)
 * change leaves the supervisor's state, stop reason and counters as they
 * were: a FAULT stays latched with its reason. */
static void test_param_rate_boot(void)
{
    start(0);
    const uint16_t rate = fw_param_find_name("sys.rate_hz")->id;
    CHECK(fw_param_set(&app, rate, 500.0f) == FW_PARAM_E_BOOT);
    CHECK(fw_param_set(&app, rate, 50.0f) == FW_PARAM_E_BOOT);
    CHECK(app.dt == 1.0f / 500.0f && app.fusion.s.rate_hz == 500.0f && app.cfg.rate_hz == 500.0f);
    /* a latched fault: the motor-driver line */
    start(1);
    bd.gpio[HAL_GPIO_MOTOR_FAULT] = 1;
    steps(2);
    CHECK(snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == CTL_STOP_MOTOR_FAULT);
    ctl_supervisor_t sup = app.sup;
    CHECK(fw_param_set(&app, rate, 500.0f) == FW_PARAM_E_BOOT);
    CHECK(memcmp(&app.sup, &sup, sizeof sup) == 0);
    /* a change that is taken (DISARMED class, in FAULT) keeps the supervisor too */
    CHECK(set_name("sup.tilt_time_s", 0.2f) == FW_PARAM_OK && app.sup.s.tilt_time_s == 0.2f);
    CHECK(app.sup.state == sup.state && app.sup.reason == sup.reason &&
          app.sup.n[CTL_SUP_LIM_TILT] == sup.n[CTL_SUP_LIM_TILT] && app.sup.arm_requested == sup.arm_requested);
    CHECK(set_name("fusion.acc_sigma", 2.0f) == FW_PARAM_OK && app.fusion.s.acc_sigma == 2.0f);
    CHECK(fusion_flags(&app.fusion) & FUSION_FLAG_INITIALISING); /* a fusion change starts it again */
    CHECK(app.fusion.s.rate_hz == 500.0f && app.cfg.fusion.acc_sigma == 2.0f);
    CHECK(app.sup.state == CTL_SUP_FAULT && app.sup.reason == CTL_STOP_MOTOR_FAULT);
    fw_app_command(&app, FW_CMD_CLEAR_FAULT); /* the fault line is still asserted */
    steps(5);
    CHECK(snap()->sup_state == CTL_SUP_FAULT && motors_off());
    bd.gpio[HAL_GPIO_MOTOR_FAULT] = 0;
}

/* ---- commands: the faults fw_app forces itself, and parameter writes ---- */

static hal_status_t wd_start_fails(void *ctx, uint32_t ms)
{
    (void)ctx;
    (void)ms;
    return HAL_E_IO;
}
static void wd_kick_nop(void *ctx)
{
    (void)ctx;
}
static float pitch_override;
static int pitch_src(void *ctx, const fusion_sample_t *x, float fp, float fr, float *p, float *pr)
{
    (void)ctx;
    (void)x;
    *p = fp + pitch_override;
    *pr = fr;
    return 0;
}

/* CLEAR is refused while the cause of a fault fw_app forced is present, and
 * accepted once it is gone (issue 11: "CLEAR is accepted while its cause
 * persists ... for the faults that fw_app forces itself"). */
static void test_forced_fault_clear(void)
{
    fw_config_t c;
    fw_config_default(&c);
    /* the watchdog does not start: FAULT for good */
    sim_board_init(&bd, 1);
    hal_watchdog_t wd = {wd_start_fails, wd_kick_nop, NULL, NULL};
    hal_board_t b = bd.board;
    b.watchdog = &wd;
    CHECK(fw_app_init(&app, &c, &b) == 0);
    CHECK(snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == CTL_STOP_WATCHDOG);
    for (int k = 0; k < 3; k++) {
        steps(100);
        CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_WATCHDOG && snap()->sup_state == CTL_SUP_FAULT);
    }
    /* a watchdog reset at boot, the watchdog running now: refused before the
     * first step (nothing observed yet), and while the fusion initialises;
     * accepted after that */
    sim_board_init(&bd, 1);
    t_us = 0;
    bd.wd_caused_reset = 1;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_WATCHDOG);
    steps(1);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_FUSION);
    steps(300);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == 0 && snap()->sup_state == CTL_SUP_DISARMED);

    /* the motor driver refuses: while it still refuses the off calls, CLEAR
     * is refused; once they succeed, accepted */
    start(1);
    bd.motor_status = HAL_E_IO;
    steps(1);
    CHECK(!bd.enabled && snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == CTL_STOP_MOTOR_FAULT);
    steps(5);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_MOTOR_FAULT && snap()->sup_state == CTL_SUP_FAULT);
    CHECK(fw_app_command(&app, FW_CMD_ARM_REQUEST) == CTL_SUP_E_STATE);
    bd.motor_status = HAL_OK;
    steps(2);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == 0 && snap()->sup_state == CTL_SUP_DISARMED);

    /* a non-finite command from finite (huge) estimates: the control stage
     * forces NONFINITE; CLEAR is refused while the estimate stays out of
     * bounds (tilt), accepted once it is back */
    fw_config_default(&c);
    c.pitch_source = pitch_src;
    sim_board_init(&bd, 1);
    t_us = 0;
    pitch_override = 0.0f;
    CHECK(fw_app_init(&app, &c, &bd.board) == 0);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    steps(600);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);
    pitch_override = 3e38f;
    steps(1);
    CHECK(motors_off() && snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == CTL_STOP_NONFINITE);
    CHECK(bd.nonfinite_duty == 0u);
    /* in the step that stopped the causes are not known yet: refused */
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_NONFINITE);
    steps(1);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_TILT);
    pitch_override = 0.0f;
    steps(2);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == 0);
    CHECK(fw_app_command(&app, FW_CMD_ARM_REQUEST) == 0);
    steps(300);
    CHECK(snap()->sup_state == CTL_SUP_BALANCING);

    /* end of the recorded data: CLEAR and ARM refused for good */
    start(1);
    bd.imu_status = HAL_E_EOF;
    CHECK(fw_app_step(&app) == HAL_E_EOF);
    CHECK(fw_app_command(&app, FW_CMD_CLEAR_FAULT) == CTL_STOP_EOF);
    CHECK(fw_app_command(&app, FW_CMD_ARM_REQUEST) == CTL_STOP_EOF);
    CHECK(snap()->sup_state == CTL_SUP_STOPPED && snap()->stop_reason == CTL_STOP_EOF);
    /* commands on an app that is not initialised */
    fw_app_t none;
    memset(&none, 0, sizeof none);
    CHECK(fw_app_command(&none, FW_CMD_OPERATOR_STOP) == CTL_SUP_E_STATE);
    CHECK(fw_app_command(NULL, FW_CMD_CLEAR_FAULT) == CTL_SUP_E_STATE);
    CHECK(fw_app_command(&app, (fw_command_t)99) == CTL_SUP_E_STATE);
}

/* No parameter write loses the supervisor's memory (issue 11: a rate set,
 * even to the current value, rebuilt the supervisor, and a CLEAR in the
 * same step left FAULT while the driver fault line was asserted or the
 * vehicle lay at 0.5 rad). Every parameter is written with its current
 * value in FAULT with a cause present, then CLEAR in the same step. */
static void test_param_write_keeps_fault(void)
{
    for (int cause = 0; cause < 2; cause++) {
        size_t n = fw_param_count();
        for (size_t i = 0; i < n; i++) {
            const fw_param_info_t *p = fw_param_at(i);
            start(1);
            if (cause == 0) {
                bd.gpio[HAL_GPIO_MOTOR_FAULT] = 1;
                steps(2);
            } else {
                for (int k = 0; k < 400 && snap()->sup_state == CTL_SUP_BALANCING; k++) {
                    hal_imu_sample_t s = level();
                    c_tilt(&s, k);
                    step_with(&s);
                }
                /* lying at about 0.5 rad and still */
                for (int k = 0; k < 10; k++) {
                    hal_imu_sample_t s = level();
                    step_with(&s);
                }
                CHECK(fabsf(snap()->pitch) > app.cfg.sup.tilt_pitch_limit);
            }
            const uint8_t reason = snap()->stop_reason;
            CHECK(snap()->sup_state == CTL_SUP_FAULT);
            float v;
            CHECK(fw_param_get(&app, p->id, &v) == HAL_OK);
            (void)fw_param_set(&app, p->id, v);
            int r = fw_app_command(&app, FW_CMD_CLEAR_FAULT);
            CHECK_MSG(r != 0 && snap()->sup_state == CTL_SUP_FAULT && snap()->stop_reason == reason,
                      "%s: a write then CLEAR left FAULT (answer %d, state %u)", p->name, r, snap()->sup_state);
            steps(1);
            CHECK_MSG(fw_app_command(&app, FW_CMD_CLEAR_FAULT) != 0 && snap()->sup_state == CTL_SUP_FAULT,
                      "%s: CLEAR accepted with the cause present", p->name);
            fw_app_command(&app, FW_CMD_ARM_REQUEST);
            steps(10);
            CHECK(motors_off());
        }
    }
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
    CHECK(!snap()->odo_valid && snap()->speed_source == c.ctl.speed_model && snap()->odo_rejects == 0u &&
          !snap()->wheel_v_valid);

    /* good readings: measured, speed = r * w (pitch rate ~0) */
    start_odo();
    CHECK(bd.odo_reads >= 600u);
    odo_steps(1500, 2.0f); /* 10 observer time constants */
    CHECK(snap()->odo_valid && snap()->speed_source == CTL_SPEED_WHEELS);
    CHECK_MSG(fabsf(snap()->speed_est - 2.0f * c.ctl.wheel_radius) < 0.05f, "speed %g", (double)snap()->speed_est);
    CHECK(snap()->wheel_rate[0] == 2.0f && snap()->odo_rejects == 0u && snap()->odo_fallbacks == 0u);
    /* the fusion's wheel speed, as the telemetry sends it: r (w + pitch rate) */
    CHECK_MSG(snap()->wheel_v_valid && fabsf(snap()->wheel_v - 2.0f * c.ctl.wheel_radius) < 0.05f, "wheel_v %g",
              (double)snap()->wheel_v);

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
        CHECK_MSG(!snap()->odo_valid && snap()->speed_source == c.ctl.speed_model, "kind %d: still measured", kind);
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
    /* the odometry parameters: DISARMED (plausibility limits of a safety input) */
    CHECK(fw_param_set(&app, 3u, 25.0f) == FW_PARAM_E_RUNNING && app.cfg.odo_stale_steps == 10u);
    fw_app_command(&app, FW_CMD_DISARM);
    steps(2);
    CHECK(fw_param_set(&app, 3u, 25.0f) == FW_PARAM_OK && app.cfg.odo_stale_steps == 25u);
    CHECK(fw_param_set(&app, 2u, 0.5f) == FW_PARAM_E_RANGE);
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
    test_param_table();
    test_param_status_names();
    test_param_joint();
    test_param_policy_live();
    test_param_stale_bound();
    test_param_rate_boot();
    test_odometry();
    test_forced_fault_clear();
    test_param_write_keeps_fault();
    CHECK_DONE();
}
