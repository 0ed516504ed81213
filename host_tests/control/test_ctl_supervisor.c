/* Unit tests of the supervisor (control/ctl_supervisor.h): every stop
 * reason from its cause, motors off in the step of detection, arming
 * preconditions, no re-arming by itself, fixed codes. */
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
          CTL_STOP_DEADLINE == 4 && CTL_STOP_MOTOR_FAULT == 5 && CTL_STOP_SUPPLY == 6 &&
          CTL_STOP_WATCHDOG == 7 && CTL_STOP_OPERATOR == 8 && CTL_STOP_NONFINITE == 9 &&
          CTL_STOP_SATURATION == 10 && CTL_STOP_DISARM == 11 && CTL_STOP_EOF == 12 &&
          CTL_STOP_LIFT == 13 && CTL_STOP_PARAMS == 14 && CTL_STOP_NUM_REASONS == 15);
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
    /* request, but the fusion is not initialised */
    ctl_sup_command(&s, CTL_SUP_CMD_ARM);
    ctl_sup_input_t x = in;
    x.fusion_ready = 0;
    CHECK(run(&s, &x, 2000) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    /* not upright */
    x = in;
    x.pitch = st.arm_pitch_max * 1.5f;
    CHECK(run(&s, &x, 2000) == 0);
    /* not still */
    x = in;
    x.pitch_rate = st.arm_rate_max * 2.0f;
    CHECK(run(&s, &x, 2000) == 0);
    /* a fusion fault blocks */
    x = in;
    x.fusion_fault = 1;
    CHECK(run(&s, &x, 2000) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    /* all preconditions, but only for less than arm_time_s: not yet */
    CHECK(run(&s, &in, n_arm - 1) == 0);
    x = in;
    x.pitch_rate = 1.0f; /* interrupted: the count restarts */
    CHECK(run(&s, &x, 1) == 0);
    CHECK(run(&s, &in, n_arm - 1) == 0);
    CHECK(ctl_sup_step(&s, &in) == 1);
    CHECK(ctl_sup_state(&s) == CTL_SUP_BALANCING);
    /* arm refused while a hard fault condition is present (DISARMED) */
    CHECK(ctl_sup_init(&s, &st, DT) == 0);
    x = in;
    x.motor_fault = 1;
    ctl_sup_command(&s, CTL_SUP_CMD_ARM);
    CHECK(run(&s, &x, 10) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_DISARMED);
    /* a hard fault while ARMING latches */
    ctl_sup_command(&s, CTL_SUP_CMD_ARM);
    run(&s, &in, 5);
    CHECK(ctl_sup_state(&s) == CTL_SUP_ARMING);
    CHECK(run(&s, &x, 1) == 0);
    CHECK(ctl_sup_state(&s) == CTL_SUP_FAULT && ctl_sup_reason(&s) == CTL_STOP_MOTOR_FAULT);
}

/* Cause -> reason, within the configured time, motors off in that step. */
typedef void (*mutate_fn)(ctl_sup_input_t *in);
static void m_tilt(ctl_sup_input_t *in) { in->pitch = 0.5f; }
static void m_roll(ctl_sup_input_t *in) { in->roll = -0.7f; }
static void m_fusion(ctl_sup_input_t *in) { in->fusion_fault = 1; }
static void m_reinit(ctl_sup_input_t *in) { in->fusion_ready = 0; }
static void m_stale(ctl_sup_input_t *in) { in->sample_valid = 0; }
static void m_deadline(ctl_sup_input_t *in) { in->missed_ticks = 3; }
static void m_late(ctl_sup_input_t *in) { in->missed_ticks = 1; }
static void m_motor(ctl_sup_input_t *in) { in->motor_fault = 1; }
static void m_low(ctl_sup_input_t *in) { in->supply_v = 20.0f; }
static void m_high(ctl_sup_input_t *in) { in->supply_v = 70.0f; }
static void m_supply_nan(ctl_sup_input_t *in) { in->supply_v = NAN; }
static void m_button(ctl_sup_input_t *in) { in->stop_button = 1; }
static void m_est_nan(ctl_sup_input_t *in) { in->pitch = NAN; }
static void m_est_flag(ctl_sup_input_t *in) { in->estimate_nonfinite = 1; }
static void m_rate_inf(ctl_sup_input_t *in) { in->pitch_rate = INFINITY; }
static void m_bad_samples(ctl_sup_input_t *in) { in->sample_valid = 0; in->sample_nonfinite = 1; }
static void m_sat(ctl_sup_input_t *in) { in->ctl_saturated = 1; }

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

int main(void)
{
    test_codes();
    test_settings();
    test_arming();
    test_reasons();
    test_lift();
    test_commands();
    CHECK_DONE();
}
