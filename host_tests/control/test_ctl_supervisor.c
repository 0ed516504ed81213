/* SPDX-License-Identifier: Apache-2.0 */
/* Unit tests of the supervisor (control/ctl_supervisor.h): every stop
 * reason from its cause, motors off in the step of detection, arming
 * preconditions and expiry, no re-arming by itself, CLEAR refused while a
 * cause is present (every reason), settings changes keep the memory, fixed
 * codes. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "ctl_supervisor.h"

static const float DT = 0.002f;

static ctl_sup_input_t good(void)
{
    ctl_sup_input_t in;
    memset(&in, 0, sizeof in);
    in.fusion_ready = 1;
    in.sample_valid = 1;
    in.supply_present = 1;
    in.supply_v = 48.0f;
    return in;
}

static int run(ctl_supervisor_t *s, const ctl_sup_input_t *in, int n)
{
    int r = 0;
    for (int k = 0; k < n; k++) r = ctl_sup_step(s, in);
    return r;
}

/* A supervisor in BALANCING. */
static void balancing(ctl_supervisor_t *s)
{
    ctl_sup_settings_t st;
    ctl_sup_settings_default(&st);
    CHECK(ctl_sup_init(s, &st, DT) == 0);
    ctl_sup_input_t in = good();
    ctl_sup_command(s, CTL_SUP_CMD_ARM);
    run(s, &in, (int)(st.arm_time_s / DT) + 2);
    CHECK(ctl_sup_state(s) == CTL_SUP_BALANCING);
}

static void test_codes(void)
{
    CHECK(CTL_SUP_DISARMED == 0 && CTL_SUP_ARMING == 1 && CTL_SUP_BALANCING == 2 && CTL_SUP_STOPPED == 3 &&
          CTL_SUP_FAULT == 4);
    CHECK(CTL_STOP_NONE == 0 && CTL_STOP_TILT == 1 && CTL_STOP_FUSION == 2 && CTL_STOP_IMU_STALE == 3 &&
          CTL_STOP_DEADLINE == 4 && CTL_STOP_MOTOR_FAULT == 5 && CTL_STOP_SUPPLY == 6 && CTL_STOP_WATCHDOG == 7 &&
          CTL_STOP_OPERATOR == 8 && CTL_STOP_NONFINITE == 9 && CTL_STOP_SATURATION == 10 && CTL_STOP_DISARM == 11 &&
          CTL_STOP_EOF == 12 && CTL_STOP_LIFT == 13 && CTL_STOP_PARAMS == 14 && CTL_STOP_ARM_TIMEOUT == 15 &&
          CTL_STOP_NUM_REASONS == 16);
    for (unsigned r = 0; r < (unsigned)CTL_STOP_NUM_REASONS; r++) CHECK(strcmp(ctl_sup_reason_name(r), "?") != 0);
    CHECK(strcmp(ctl_sup_state_name(2), "BALANCING") == 0);
}

static void test_settings(void)
{
    ctl_sup_settings_t st;
    ctl_supervisor_t s;
    ctl_sup_settings_default(&st);
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    ctl_sup_settings_t b = st;
    b.supply_max_v = b.supply_min_v; /* empty range */
    CHECK(ctl_sup_init(&s, &b, DT) != 0);
    b = st;
    b.tilt_pitch_limit = NAN;
    CHECK(ctl_sup_init(&s, &b, DT) != 0);
    b = st;
    b.deadline_miss_max = 0;
    CHECK(ctl_sup_init(&s, &b, DT) != 0);
    CHECK(ctl_sup_init(&s, &st, 0.0f) != 0);
}

/* One step of a condition interrupts arming: the arm_time_s count starts
 * again (it does not arm n_arm steps after the request). */
typedef void (*mutate_fn)(ctl_sup_input_t *in);
static void a_not_ready(ctl_sup_input_t *in)
{
    in->fusion_ready = 0;
}
static void a_fusion_fault(ctl_sup_input_t *in)
{
    in->fusion_fault = 1;
}
static void a_tilted(ctl_sup_input_t *in)
{
    in->pitch = 0.1f;
}
static void a_roll(ctl_sup_input_t *in)
{
    in->roll = 0.6f;
}
static void a_moving(ctl_sup_input_t *in)
{
    in->pitch_rate = 1.0f;
}
static void a_no_sample(ctl_sup_input_t *in)
{
    in->sample_valid = 0;
}
static void a_nan_sample(ctl_sup_input_t *in)
{
    in->sample_valid = 0;
    in->sample_nonfinite = 1;
}
static void a_supply(ctl_sup_input_t *in)
{
    in->supply_v = 20.0f;
}
static void a_late(ctl_sup_input_t *in)
{
    in->missed_ticks = 2;
} /* 2 + 2 > deadline_miss_max 3 */
static void a_lift(ctl_sup_input_t *in)
{
    in->vert_acc = 1000.0f;
}

static void test_arming(void)
{
    ctl_sup_settings_t st;
    ctl_supervisor_t s;
    ctl_sup_settings_default(&st);
    int n_arm = (int)(st.arm_time_s / DT + 0.5f);
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    ctl_sup_input_t in = good();
    /* no request: never arms */
    CHECK(run(&s, &in, 2000) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED);
    /* request while the fusion initialises: ARMING waits for it */
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    ctl_sup_input_t x = in;
    x.fusion_ready = 0;
    CHECK(run(&s, &x, 1000) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    /* all preconditions, but only for less than arm_time_s: not yet */
    CHECK(run(&s, &in, n_arm - 1) == 0);
    CHECK(ctl_sup_step(&s, &in) == 1);
    CHECK(ctl_sup_state(&s) == CTL_SUP_BALANCING);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == CTL_SUP_E_STATE);

    /* every condition interrupts the arming count */
    static const struct {
        const char *name;
        mutate_fn f;
    } cond[] = {
        {"fusion not ready", a_not_ready},
        {"fusion fault", a_fusion_fault},
        {"not upright", a_tilted},
        {"roll", a_roll},
        {"not still", a_moving},
        {"no sample", a_no_sample},
        {"nan sample", a_nan_sample},
        {"supply", a_supply},
        {"lift", a_lift},
    };
    for (size_t i = 0; i < sizeof cond / sizeof cond[0]; i++) {
        CHECK(ctl_sup_init(&s, &st, DT) == 0);
        run(&s, &in, 2);
        CHECK_MSG(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0, "%s", cond[i].name);
        CHECK(run(&s, &in, n_arm - 1) == 0);
        x = in;
        cond[i].f(&x);
        int k = cond[i].f == a_lift ? 5 : 1; /* the low-pass needs a few steps */
        CHECK(run(&s, &x, k) == 0);
        CHECK_MSG(ctl_sup_state(&s) == CTL_SUP_ARMING, "%s: state %d", cond[i].name, ctl_sup_state(&s));
        int m = 0;
        while (m < 3 * n_arm && ctl_sup_step(&s, &in) == 0) m++;
        /* the lift low-pass decays before the count can start again */
        CHECK_MSG(m >= n_arm - 1 && (cond[i].f == a_lift ? m < 2 * n_arm : m == n_arm - 1),
                  "%s: armed %d steps after the condition ended (arm_time %d)", cond[i].name, m + 1, n_arm);
    }

    /* late ticks: up to deadline_miss_max in the whole window, then it starts again */
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    run(&s, &in, 2);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    CHECK(ctl_sup_step(&s, &in) == 0 && ctl_sup_state(&s) == CTL_SUP_ARMING);
    x = in;
    a_late(&x);
    CHECK(ctl_sup_step(&s, &x) == 0);
    CHECK(run(&s, &in, n_arm - 3) == 0);
    CHECK(ctl_sup_step(&s, &x) == 0); /* 4 missed ticks in this window */
    CHECK(run(&s, &in, n_arm - 1) == 0 && ctl_sup_state(&s) == CTL_SUP_ARMING);
    CHECK(ctl_sup_step(&s, &in) == 1);
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    run(&s, &in, 2);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    CHECK(ctl_sup_step(&s, &in) == 0);
    x.missed_ticks = 1;
    CHECK(ctl_sup_step(&s, &x) == 0);
    CHECK(run(&s, &in, n_arm - 3) == 0);
    CHECK(ctl_sup_step(&s, &x) == 0); /* 2 in this window: tolerated */
    CHECK(ctl_sup_step(&s, &in) == 1);

    /* ARMING expires (issue 11: an ARM at 0.3 rad balanced 120 s later,
     * when the vehicle was set upright, with no new command) */
    int n_to = (int)(st.arm_timeout_s / DT + 0.5f);
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    x = in;
    x.pitch = 0.3f;
    run(&s, &x, 2);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    CHECK(run(&s, &x, n_to - 1) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    CHECK(run(&s, &x, 2) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED && ctl_sup_reason(&s) == CTL_STOP_ARM_TIMEOUT);
    CHECK(run(&s, &in, 60000) == 0); /* set upright: 120 s, no command */
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0); /* a fresh request arms */
    CHECK(run(&s, &in, n_arm + 1) == 1);
    /* the timeout must not be shorter than arm_time_s */
    ctl_sup_settings_t b = st;
    b.arm_time_s = 3.0f;
    b.arm_timeout_s = 2.0f;
    CHECK(ctl_sup_init(&s, &b, DT) != 0);
    b.arm_timeout_s = 3.0f;
    CHECK(ctl_sup_init(&s, &b, DT) == 0);

    /* ARM refused at once, naming the cause, while a blocking cause is present */
    static const struct {
        mutate_fn f;
        ctl_sup_reason_t why;
    } block[] = {
        {a_supply, CTL_STOP_SUPPLY},
        {a_nan_sample, CTL_STOP_NONFINITE},
        {a_lift, CTL_STOP_LIFT},
    };
    for (size_t i = 0; i < sizeof block / sizeof block[0]; i++) {
        CHECK(ctl_sup_init(&s, &st, DT) == 0);
        x = in;
        block[i].f(&x);
        run(&s, &x, 5);
        CHECK_MSG(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == (int)block[i].why, "block %zu", i);
        CHECK(run(&s, &in, 10) == 0 && ctl_sup_state(&s) == CTL_SUP_DISARMED);
    }
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    x = in;
    x.motor_fault = 1;
    run(&s, &x, 1);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == CTL_STOP_MOTOR_FAULT);
    x = in;
    x.watchdog_fault = 1;
    run(&s, &x, 1);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == CTL_STOP_WATCHDOG);
    x = in;
    x.stop_button = 1;
    run(&s, &x, 1);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == CTL_SUP_E_STATE); /* the button stopped it */
    /* a request accepted, the cause appearing before the next step: dropped */
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    run(&s, &in, 1);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    x = in;
    x.motor_fault = 1;
    CHECK(run(&s, &x, 10) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED);
    CHECK(run(&s, &in, 2000) == 0 && ctl_sup_state(&s) == CTL_SUP_DISARMED);
    /* a hard fault while ARMING latches */
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
    run(&s, &in, 5);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    CHECK(run(&s, &x, 1) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT && ctl_sup_reason(&s) == CTL_STOP_MOTOR_FAULT);
}

/* Cause -> reason, within the configured time, motors off in that step. */
static void m_tilt(ctl_sup_input_t *in)
{
    in->pitch = 0.5f;
}
static void m_roll(ctl_sup_input_t *in)
{
    in->roll = -0.7f;
}
static void m_fusion(ctl_sup_input_t *in)
{
    in->fusion_fault = 1;
}
static void m_reinit(ctl_sup_input_t *in)
{
    in->fusion_ready = 0;
}
static void m_stale(ctl_sup_input_t *in)
{
    in->sample_valid = 0;
}
static void m_deadline(ctl_sup_input_t *in)
{
    in->missed_ticks = 3;
}
static void m_late(ctl_sup_input_t *in)
{
    in->missed_ticks = 1;
}
static void m_motor(ctl_sup_input_t *in)
{
    in->motor_fault = 1;
}
static void m_low(ctl_sup_input_t *in)
{
    in->supply_v = 20.0f;
}
static void m_high(ctl_sup_input_t *in)
{
    in->supply_v = 70.0f;
}
static void m_supply_nan(ctl_sup_input_t *in)
{
    in->supply_v = NAN;
}
static void m_button(ctl_sup_input_t *in)
{
    in->stop_button = 1;
}
static void m_est_nan(ctl_sup_input_t *in)
{
    in->pitch = NAN;
}
static void m_est_flag(ctl_sup_input_t *in)
{
    in->estimate_nonfinite = 1;
}
static void m_rate_inf(ctl_sup_input_t *in)
{
    in->pitch_rate = INFINITY;
}
static void m_bad_samples(ctl_sup_input_t *in)
{
    in->sample_valid = 0;
    in->sample_nonfinite = 1;
}
static void m_sat(ctl_sup_input_t *in)
{
    in->ctl_saturated = 1;
}

static void test_reasons(void)
{
    ctl_sup_settings_t st;
    ctl_sup_settings_default(&st);
    struct {
        const char *name;
        mutate_fn f;
        ctl_sup_reason_t reason;
        ctl_sup_state_t state;
        int steps; /* steps of the cause until the stop (1 = immediate) */
    } cases[] = {
        {"tilt", m_tilt, CTL_STOP_TILT, CTL_SUP_FAULT, (int)(st.tilt_time_s / DT + 0.5f)},
        {"roll", m_roll, CTL_STOP_TILT, CTL_SUP_FAULT, (int)(st.tilt_time_s / DT + 0.5f)},
        {"fusion", m_fusion, CTL_STOP_FUSION, CTL_SUP_FAULT, 1},
        {"reinit", m_reinit, CTL_STOP_FUSION, CTL_SUP_FAULT, 1},
        {"stale", m_stale, CTL_STOP_IMU_STALE, CTL_SUP_FAULT, (int)(st.stale_time_s / DT + 0.5f)},
        {"deadline", m_deadline, CTL_STOP_DEADLINE, CTL_SUP_FAULT, 1},
        {"late", m_late, CTL_STOP_DEADLINE, CTL_SUP_FAULT, (int)st.deadline_miss_max},
        {"motor", m_motor, CTL_STOP_MOTOR_FAULT, CTL_SUP_FAULT, 1},
        {"low", m_low, CTL_STOP_SUPPLY, CTL_SUP_FAULT, (int)(st.supply_time_s / DT + 0.5f)},
        {"high", m_high, CTL_STOP_SUPPLY, CTL_SUP_FAULT, (int)(st.supply_time_s / DT + 0.5f)},
        {"supply_nan", m_supply_nan, CTL_STOP_NONFINITE, CTL_SUP_FAULT, 1},
        {"button", m_button, CTL_STOP_OPERATOR, CTL_SUP_STOPPED, 1},
        {"est_nan", m_est_nan, CTL_STOP_NONFINITE, CTL_SUP_FAULT, 1},
        {"est_flag", m_est_flag, CTL_STOP_NONFINITE, CTL_SUP_FAULT, 1},
        {"rate_inf", m_rate_inf, CTL_STOP_NONFINITE, CTL_SUP_FAULT, 1},
        {"bad_samples", m_bad_samples, CTL_STOP_NONFINITE, CTL_SUP_FAULT, (int)(st.stale_time_s / DT + 0.5f)},
        {"saturation", m_sat, CTL_STOP_SATURATION, CTL_SUP_FAULT, (int)(st.sat_time_s / DT + 0.5f)},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ctl_supervisor_t s;
        balancing(&s);
        ctl_sup_input_t in = good();
        cases[i].f(&in);
        /* not before its time */
        for (int k = 0; k < cases[i].steps - 1; k++) {
            CHECK_MSG(ctl_sup_step(&s, &in) == 1, "%s stopped early at step %d", cases[i].name, k);
        }
        /* in the step of detection: motors off */
        CHECK_MSG(ctl_sup_step(&s, &in) == 0, "%s did not stop in time", cases[i].name);
        CHECK_MSG(ctl_sup_state(&s) == cases[i].state && ctl_sup_reason(&s) == cases[i].reason,
                  "%s: state %d reason %d", cases[i].name, ctl_sup_state(&s), ctl_sup_reason(&s));
        /* never re-arms by itself, even when everything is good again */
        ctl_sup_input_t ok = good();
        CHECK_MSG(run(&s, &ok, 3000) == 0, "%s re-armed", cases[i].name);
        CHECK(ctl_sup_state(&s) == cases[i].state);
        ctl_sup_command(&s, CTL_SUP_CMD_ARM); /* ignored outside DISARMED */
        CHECK(run(&s, &ok, 1000) == 0);
        CHECK(ctl_sup_state(&s) == cases[i].state);
    }
    /* brief glitches below the time limits do not stop */
    {
        ctl_supervisor_t s;
        balancing(&s);
        ctl_sup_input_t in = good();
        m_tilt(&in);
        run(&s, &in, 10);
        in = good();
        CHECK(run(&s, &in, 10) == 1);
        m_stale(&in);
        run(&s, &in, 5);
        in = good();
        m_low(&in);
        run(&s, &in, 10);
        in = good();
        CHECK(run(&s, &in, 100) == 1);
        CHECK(ctl_sup_state(&s) == CTL_SUP_BALANCING);
    }
}

/* Lift: a sustained vertical acceleration stops (after the low-pass and
 * lift_time_s), a high-frequency vibration of the same amplitude does not. */
static void test_lift(void)
{
    ctl_sup_settings_t st;
    ctl_sup_settings_default(&st);
    ctl_supervisor_t s;
    balancing(&s);
    ctl_sup_input_t in = good();
    in.vert_acc = 2.5f * st.lift_acc_th;
    int k, lim = (int)(st.lift_time_s / DT + 0.5f);
    for (k = 0; k < 1000 && ctl_sup_step(&s, &in); k++) {
    }
    CHECK_MSG(k >= lim - 1 && k <= lim + 40, "lift stop after %d steps (lift_time %d)", k + 1, lim);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT && ctl_sup_reason(&s) == CTL_STOP_LIFT);
    balancing(&s);
    for (k = 0; k < 2000; k++) {
        in.vert_acc = (k & 1) ? 2.5f * st.lift_acc_th : -2.5f * st.lift_acc_th; /* 250 Hz vibration */
        CHECK(ctl_sup_step(&s, &in) == 1);
    }
    in.vert_acc = NAN; /* ignored (the estimate checks catch NaN elsewhere) */
    CHECK(ctl_sup_step(&s, &in) == 1);
}

static void test_commands(void)
{
    ctl_supervisor_t s;
    ctl_sup_input_t in = good();
    /* operator stop command: effective at the next step at the latest (here at once) */
    balancing(&s);
    ctl_sup_command(&s, CTL_SUP_CMD_OPERATOR_STOP);
    CHECK(ctl_sup_state(&s) == CTL_SUP_STOPPED && ctl_sup_reason(&s) == CTL_STOP_OPERATOR);
    CHECK(ctl_sup_step(&s, &in) == 0);
    /* clear -> DISARMED, needs a new ARM */
    ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED && ctl_sup_reason(&s) == CTL_STOP_NONE);
    CHECK(run(&s, &in, 2000) == 0);
    /* disarm */
    balancing(&s);
    ctl_sup_command(&s, CTL_SUP_CMD_DISARM);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED && ctl_sup_reason(&s) == CTL_STOP_DISARM);
    CHECK(ctl_sup_step(&s, &in) == 0);
    /* clear refused while the cause is present */
    balancing(&s);
    ctl_sup_input_t bad = good();
    bad.motor_fault = 1;
    CHECK(ctl_sup_step(&s, &bad) == 0);
    ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT);
    CHECK(ctl_sup_step(&s, &in) == 0); /* cause gone */
    ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED);
    /* forced fault (watchdog at boot) */
    balancing(&s);
    ctl_sup_force_fault(&s, CTL_STOP_WATCHDOG);
    CHECK(ctl_sup_step(&s, &in) == 0 && ctl_sup_reason(&s) == CTL_STOP_WATCHDOG);
    /* a forced stop does not hide a latched fault */
    ctl_sup_force_stop(&s, CTL_STOP_EOF);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT && ctl_sup_reason(&s) == CTL_STOP_WATCHDOG);
}

/* CLEAR over every stop reason: entered from its cause; while the cause is
 * present CLEAR is refused, naming it, and nothing changes; once it is gone
 * CLEAR is accepted (DISARMED, reason none). Reasons without a lasting cause
 * of their own (disarm, eof at this level, arm_timeout, an operator stop
 * command) are held by another present cause, which CLEAR names. */
static void c_tilt(ctl_sup_input_t *in)
{
    in->pitch = 0.5f;
} /* issue 11: lying at 0.5 rad */
static void c_fusion(ctl_sup_input_t *in)
{
    in->fusion_fault = 1;
}
static void c_not_ready(ctl_sup_input_t *in)
{
    in->fusion_ready = 0;
}
static void c_stale(ctl_sup_input_t *in)
{
    in->sample_valid = 0;
}
static void c_deadline(ctl_sup_input_t *in)
{
    in->missed_ticks = 3;
}
static void c_late(ctl_sup_input_t *in)
{
    in->missed_ticks = 1;
}
static void c_motor(ctl_sup_input_t *in)
{
    in->motor_fault = 1;
}
static void c_supply(ctl_sup_input_t *in)
{
    in->supply_v = 20.0f;
}
static void c_watchdog(ctl_sup_input_t *in)
{
    in->watchdog_fault = 1;
}
static void c_button(ctl_sup_input_t *in)
{
    in->stop_button = 1;
}
static void c_nan(ctl_sup_input_t *in)
{
    in->pitch = NAN;
}
static void c_sat(ctl_sup_input_t *in)
{
    in->ctl_saturated = 1;
}
static void c_leaning(ctl_sup_input_t *in)
{
    in->pitch = 0.2f;
} /* below the tilt limit, not upright */
static void c_lift(ctl_sup_input_t *in)
{
    in->vert_acc = 10.0f;
}
static void c_none(ctl_sup_input_t *in)
{
    (void)in;
}

typedef enum {
    ENTER_CAUSE,
    ENTER_DISARM,
    ENTER_STOP_CMD,
    ENTER_FORCE,
    ENTER_ARM_TIMEOUT
} enter_t;

static void test_clear_table(void)
{
    ctl_sup_settings_t st;
    ctl_sup_settings_default(&st);
    static const struct {
        const char *name;
        ctl_sup_reason_t reason;
        enter_t how;
        mutate_fn enter;        /* the cause that stops it (ENTER_CAUSE) */
        mutate_fn present;      /* the cause present at CLEAR */
        ctl_sup_reason_t named; /* what the refusal names */
    } t[] = {
        {"tilt", CTL_STOP_TILT, ENTER_CAUSE, c_tilt, c_tilt, CTL_STOP_TILT},
        {"fusion", CTL_STOP_FUSION, ENTER_CAUSE, c_fusion, c_fusion, CTL_STOP_FUSION},
        {"fusion not ready", CTL_STOP_FUSION, ENTER_CAUSE, c_not_ready, c_not_ready, CTL_STOP_FUSION},
        {"imu_stale", CTL_STOP_IMU_STALE, ENTER_CAUSE, c_stale, c_stale, CTL_STOP_IMU_STALE},
        {"deadline", CTL_STOP_DEADLINE, ENTER_CAUSE, c_deadline, c_late, CTL_STOP_DEADLINE},
        {"motor_fault", CTL_STOP_MOTOR_FAULT, ENTER_CAUSE, c_motor, c_motor, CTL_STOP_MOTOR_FAULT},
        {"supply", CTL_STOP_SUPPLY, ENTER_CAUSE, c_supply, c_supply, CTL_STOP_SUPPLY},
        {"watchdog", CTL_STOP_WATCHDOG, ENTER_CAUSE, c_watchdog, c_watchdog, CTL_STOP_WATCHDOG},
        {"watchdog at boot", CTL_STOP_WATCHDOG, ENTER_FORCE, c_none, c_watchdog, CTL_STOP_WATCHDOG},
        {"operator button", CTL_STOP_OPERATOR, ENTER_CAUSE, c_button, c_button, CTL_STOP_OPERATOR},
        {"operator command", CTL_STOP_OPERATOR, ENTER_STOP_CMD, c_none, c_motor, CTL_STOP_MOTOR_FAULT},
        {"nonfinite", CTL_STOP_NONFINITE, ENTER_CAUSE, c_nan, c_nan, CTL_STOP_NONFINITE},
        {"saturation", CTL_STOP_SATURATION, ENTER_CAUSE, c_sat, c_leaning, CTL_STOP_SATURATION},
        {"disarm", CTL_STOP_DISARM, ENTER_DISARM, c_none, c_tilt, CTL_STOP_TILT},
        {"eof", CTL_STOP_EOF, ENTER_FORCE, c_none, c_supply, CTL_STOP_SUPPLY},
        {"lift", CTL_STOP_LIFT, ENTER_CAUSE, c_lift, c_lift, CTL_STOP_LIFT},
        {"arm_timeout", CTL_STOP_ARM_TIMEOUT, ENTER_ARM_TIMEOUT, c_tilt, c_tilt, CTL_STOP_TILT},
        /* forced by fw_app for a store that failed validation; its own CLEAR gate is fw_app's (test_store) */
        {"params", CTL_STOP_PARAMS, ENTER_FORCE, c_none, c_supply, CTL_STOP_SUPPLY},
    };
    unsigned seen = 0;
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        ctl_supervisor_t s;
        ctl_sup_input_t in = good(), bad = good();
        t[i].present(&bad);
        if (t[i].how == ENTER_ARM_TIMEOUT) {
            CHECK(ctl_sup_init(&s, &st, DT) == 0);
            ctl_sup_input_t x = good();
            t[i].enter(&x);
            run(&s, &x, 1);
            CHECK(ctl_sup_command(&s, CTL_SUP_CMD_ARM) == 0);
            run(&s, &x, (int)(st.arm_timeout_s / DT) + 2);
        } else {
            balancing(&s);
            if (t[i].how == ENTER_CAUSE) {
                ctl_sup_input_t x = good();
                t[i].enter(&x);
                for (int k = 0; k < 1000 && ctl_sup_step(&s, &x); k++) {
                }
            } else if (t[i].how == ENTER_DISARM) {
                CHECK(ctl_sup_command(&s, CTL_SUP_CMD_DISARM) == 0);
            } else if (t[i].how == ENTER_STOP_CMD) {
                CHECK(ctl_sup_command(&s, CTL_SUP_CMD_OPERATOR_STOP) == 0);
            } else if (t[i].reason == CTL_STOP_EOF) {
                ctl_sup_force_stop(&s, CTL_STOP_EOF);
            } else {
                ctl_sup_force_fault(&s, t[i].reason);
            }
        }
        CHECK_MSG(ctl_sup_reason(&s) == t[i].reason, "%s: reason %d", t[i].name, ctl_sup_reason(&s));
        seen |= 1u << t[i].reason;
        const ctl_sup_state_t entered = ctl_sup_state(&s);
        /* cause present: refused, naming it, for as long as it lasts */
        for (int k = 0; k < 3; k++) {
            CHECK(ctl_sup_step(&s, &bad) == 0);
            int r = ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT);
            CHECK_MSG(r == (int)t[i].named, "%s: CLEAR with the cause present answered %d", t[i].name, r);
            CHECK(ctl_sup_state(&s) == entered && ctl_sup_reason(&s) == t[i].reason);
        }
        /* cause gone (the lift low-pass decays first): accepted */
        int r = -1;
        for (int k = 0; k < 200 && r != 0; k++) {
            CHECK(ctl_sup_step(&s, &in) == 0);
            r = ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT);
        }
        CHECK_MSG(r == 0 && ctl_sup_state(&s) == CTL_SUP_DISARMED && ctl_sup_reason(&s) == CTL_STOP_NONE,
                  "%s: CLEAR with the cause gone answered %d, state %d", t[i].name, r, ctl_sup_state(&s));
        CHECK_MSG(run(&s, &in, 1000) == 0, "%s: re-armed after CLEAR", t[i].name); /* needs ARM */
    }
    CHECK(seen == ((1u << CTL_STOP_NUM_REASONS) - 2u)); /* every reason but none */
    /* CLEAR does not apply while running */
    ctl_supervisor_t s;
    balancing(&s);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT) == CTL_SUP_E_STATE && ctl_sup_state(&s) == CTL_SUP_BALANCING);
}

/* No re-initialisation or settings change hides a present cause (issue 11:
 * "rebuilds the supervisor and clears its fault memory ... a rate set
 * followed by CLEAR in the same step leaves FAULT while the motor-driver
 * fault line is still asserted"), and a settings change keeps the state,
 * the reason and the persistence counters while applying the new limits. */
static void test_memory_kept(void)
{
    ctl_sup_settings_t st;
    ctl_sup_settings_default(&st);
    ctl_supervisor_t s;
    ctl_sup_input_t in = good(), bad = good();
    bad.motor_fault = 1;
    balancing(&s);
    CHECK(ctl_sup_step(&s, &bad) == 0 && ctl_sup_state(&s) == CTL_SUP_FAULT);
    /* right after the step that stopped (begun in BALANCING): causes unknown */
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT) == CTL_STOP_MOTOR_FAULT);
    CHECK(ctl_sup_step(&s, &bad) == 0);
    /* the same settings set again, then CLEAR in the same step */
    CHECK(ctl_sup_set(&s, &st) == 0);
    CHECK(ctl_sup_command(&s, CTL_SUP_CMD_CLEAR_FAULT) == CTL_STOP_MOTOR_FAULT);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT && ctl_sup_reason(&s) == CTL_STOP_MOTOR_FAULT);
    /* a supervisor built afresh with the old state copied in (what a rate
     * change used to do) knows no causes either: refused until a step */
    ctl_supervisor_t n;
    CHECK(ctl_sup_init(&n, &st, DT) == 0);
    n.state = s.state;
    n.reason = s.reason;
    CHECK(ctl_sup_command(&n, CTL_SUP_CMD_CLEAR_FAULT) == CTL_STOP_MOTOR_FAULT && n.state == CTL_SUP_FAULT);
    CHECK(ctl_sup_step(&n, &bad) == 0);
    CHECK(ctl_sup_command(&n, CTL_SUP_CMD_CLEAR_FAULT) == CTL_STOP_MOTOR_FAULT);
    CHECK(ctl_sup_step(&n, &in) == 0 && ctl_sup_command(&n, CTL_SUP_CMD_CLEAR_FAULT) == 0);
    /* a fresh supervisor: ARM is pending until a step has looked */
    CHECK(ctl_sup_init(&n, &st, DT) == 0);
    CHECK(ctl_sup_command(&n, CTL_SUP_CMD_CLEAR_FAULT) == CTL_SUP_E_STATE);

    /* settings change while BALANCING: counters kept, new limits applied */
    int lim = (int)(st.tilt_time_s / DT + 0.5f);
    balancing(&s);
    ctl_sup_input_t x = good();
    x.pitch = 0.4f;
    CHECK(run(&s, &x, lim / 2) == 1);
    ctl_sup_settings_t b = st;
    b.arm_rate_max = 0.1f; /* any change */
    CHECK(ctl_sup_set(&s, &b) == 0 && ctl_sup_state(&s) == CTL_SUP_BALANCING);
    CHECK(run(&s, &x, lim - lim / 2 - 1) == 1);
    CHECK(ctl_sup_step(&s, &x) == 0 && ctl_sup_reason(&s) == CTL_STOP_TILT); /* on time, not late */
    balancing(&s);
    x.pitch = 0.3f; /* within the default 0.35 */
    CHECK(run(&s, &x, 3 * lim) == 1);
    b = st;
    b.tilt_pitch_limit = 0.25f;
    CHECK(ctl_sup_set(&s, &b) == 0);
    CHECK(run(&s, &x, lim - 1) == 1);
    CHECK(ctl_sup_step(&s, &x) == 0 && ctl_sup_reason(&s) == CTL_STOP_TILT);
    /* a refused change changes nothing */
    b.supply_max_v = 0.0f;
    ctl_supervisor_t before = s;
    CHECK(ctl_sup_set(&s, &b) != 0 && memcmp(&before, &s, sizeof s) == 0);
}

int main(void)
{
    test_codes();
    test_settings();
    test_arming();
    test_reasons();
    test_lift();
    test_commands();
    test_clear_table();
    test_memory_kept();
    CHECK_DONE();
}
