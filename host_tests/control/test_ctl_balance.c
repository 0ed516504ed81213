/* SPDX-License-Identifier: Apache-2.0 */
/* Unit tests of the balance law (control/ctl_balance.h). */
#include <math.h>
#include <string.h>

#include "check.h"
#include "ctl_balance.h"
#include "ctl_float.h"

static const float DT = 0.002f;

static ctl_balance_input_t inp(float pitch, float rate)
{
    ctl_balance_input_t in = {pitch, rate, 0.0f, 0.0f, 0.0f, {0.0f, 0.0f}, 0u};
    return in;
}

static void test_settings(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_settings_default(&s);
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    CHECK(ctl_balance_init(&c, &s, 1.0f) == CTL_E_SETTINGS); /* dt too long */
    CHECK(ctl_balance_init(&c, &s, NAN) == CTL_E_SETTINGS);
    ctl_balance_settings_t b = s;
    b.kp = NAN;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    b = s;
    b.duty_max = 0.0f;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    b = s;
    b.torque_per_duty = -1.0f;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    b = s;
    b.speed_model = 7u;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    /* ctl_balance_set keeps the old settings on a bad value */
    b = s;
    b.kd = INFINITY;
    CHECK(ctl_balance_set(&c, &b) == CTL_E_SETTINGS);
    CHECK(c.s.kd == s.kd);
}

/* PD: sign and magnitude from kp, kd; the D term is the rate input, not a
 * differentiated pitch (a pitch step with zero rate gives kp only). */
static void test_pd(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    s.speed_kp = s.speed_ki = 0.0f;
    s.slew_per_s = 1e6f;
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);

    ctl_balance_input_t in = inp(0.01f, 0.0f);
    ctl_balance_step(&c, &in, &o);
    float expect = 0.5f * s.kp * 0.01f / s.torque_per_duty;
    CHECK_MSG(fabsf(o.duty[0] - expect) < 1e-5f && fabsf(o.duty[1] - expect) < 1e-5f, "duty %g expect %g",
              (double)o.duty[0], (double)expect);
    CHECK(o.duty[0] > 0.0f); /* leaning forward -> drive forward */

    /* pitch jumps, rate stays 0: no derivative kick */
    in = inp(0.03f, 0.0f);
    ctl_balance_step(&c, &in, &o);
    expect = 0.5f * s.kp * 0.03f / s.torque_per_duty;
    CHECK_MSG(fabsf(o.duty[0] - expect) < 1e-5f, "duty %g expect %g", (double)o.duty[0], (double)expect);

    /* rate alone: kd */
    ctl_balance_reset(&c);
    in = inp(0.0f, 0.2f);
    ctl_balance_step(&c, &in, &o);
    expect = 0.5f * s.kd * 0.2f / s.torque_per_duty;
    CHECK_MSG(fabsf(o.duty[0] - expect) < 1e-5f, "duty %g expect %g", (double)o.duty[0], (double)expect);

    /* lean set-point: tau = kp (pitch - sp) + kff sp; at pitch = sp only kff acts */
    ctl_balance_reset(&c);
    in = inp(0.05f, 0.0f);
    in.lean_cmd = 0.05f;
    ctl_balance_step(&c, &in, &o);
    expect = 0.5f * s.kff * 0.05f / s.torque_per_duty;
    CHECK_MSG(fabsf(o.duty[0] - expect) < 1e-5f, "duty %g expect %g", (double)o.duty[0], (double)expect);
    CHECK(fabsf(o.pitch_setpoint - 0.05f) < 1e-6f);
    /* lean is clamped to lean_max */
    in.lean_cmd = 1.0f;
    ctl_balance_step(&c, &in, &o);
    CHECK(fabsf(o.pitch_setpoint - s.lean_max) < 1e-6f);
}

static void test_saturation_slew(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    s.slew_per_s = 10.0f; /* 0.02 per step */
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    ctl_balance_input_t in = inp(0.5f, 0.0f); /* demand far beyond duty_max */
    float prev = 0.0f;
    int sat_seen = 0, slew_seen = 0;
    for (int k = 0; k < 200; k++) {
        uint32_t f = ctl_balance_step(&c, &in, &o);
        CHECK(o.duty[0] - prev <= 0.02f + 1e-6f);
        CHECK(fabsf(o.duty[0]) <= s.duty_max + 1e-6f && fabsf(o.duty[1]) <= s.duty_max + 1e-6f);
        sat_seen |= (f & CTL_OUT_SATURATED) != 0u;
        slew_seen |= (f & CTL_OUT_SLEW) != 0u;
        prev = o.duty[0];
    }
    CHECK(sat_seen && slew_seen);
    CHECK(fabsf(o.duty[0] - s.duty_max) < 1e-6f); /* reached the limit, not beyond */
    /* negative side */
    in = inp(-0.5f, 0.0f);
    for (int k = 0; k < 400; k++) ctl_balance_step(&c, &in, &o);
    CHECK(fabsf(o.duty[0] + s.duty_max) < 1e-6f);
}

static void test_steering(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    s.slew_per_s = 1e6f;
    s.speed_kp = s.speed_ki = 0.0f;
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    ctl_balance_input_t in = inp(0.0f, 0.0f);
    in.yaw_rate_cmd = 0.5f; /* turn left (CCW): right wheel faster */
    ctl_balance_step(&c, &in, &o);
    CHECK(o.duty[1] > 0.0f && o.duty[0] < 0.0f);
    float expect = (s.yaw_kp * 0.5f + s.yaw_ki * 0.5f * DT) / s.torque_per_duty;
    CHECK(fabsf(o.duty[1] - expect) < 1e-5f);
    /* the integral grows while the error persists */
    for (int k = 0; k < 99; k++) ctl_balance_step(&c, &in, &o);
    expect = (s.yaw_kp * 0.5f + s.yaw_ki * 0.5f * 100.0f * DT) / s.torque_per_duty;
    CHECK_MSG(fabsf(o.duty[1] - expect) < 1e-4f, "duty %g expect %g", (double)o.duty[1], (double)expect);
    ctl_balance_reset(&c);
    /* measured yaw rate equal to the command: no differential */
    in.yaw_rate = 0.5f;
    ctl_balance_step(&c, &in, &o);
    CHECK(fabsf(o.duty[1] - o.duty[0]) < 1e-6f);
    /* balance has priority: at saturation there is no room for steering */
    in = inp(0.5f, 0.0f);
    in.yaw_rate_cmd = 2.0f;
    float yi = c.yaw_int;
    ctl_balance_step(&c, &in, &o);
    CHECK(fabsf(o.duty[0] - s.duty_max) < 1e-6f && fabsf(o.duty[1] - s.duty_max) < 1e-6f);
    CHECK(c.yaw_int == yi); /* no wind-up while there is no room */
}

/* Speed loop: a sustained forward torque means forward speed; the trim
 * leans back (negative), bounded by trim_max; anti-windup freezes the
 * integral while saturated. */
static void test_speed_loop(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    ctl_balance_input_t in = inp(0.01f, 0.0f); /* forward lean held: forward torque */
    for (int k = 0; k < 500; k++) ctl_balance_step(&c, &in, &o);
    CHECK(o.speed_est > 0.05f);
    CHECK(o.pitch_setpoint < 0.0f);
    for (int k = 0; k < 20000; k++) ctl_balance_step(&c, &in, &o);
    CHECK(o.pitch_setpoint >= -s.trim_max - 1e-6f);
    CHECK(fabsf(o.speed_est) <= s.speed_max + 1e-6f);
    /* saturated output: integral frozen */
    ctl_balance_reset(&c);
    in = inp(0.6f, 0.0f);
    for (int k = 0; k < 100; k++) ctl_balance_step(&c, &in, &o);
    float i1 = c.speed_int;
    for (int k = 0; k < 100; k++) ctl_balance_step(&c, &in, &o);
    CHECK(o.flags & CTL_OUT_SATURATED);
    CHECK(c.speed_int == i1);
    /* every speed model gives the same sign */
    for (uint32_t m = 0; m <= 2u; m++) {
        s.speed_model = m;
        CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
        in = inp(0.01f, 0.0f);
        for (int k = 0; k < 500; k++) ctl_balance_step(&c, &in, &o);
        CHECK_MSG(o.speed_est != 0.0f, "model %u", (unsigned)m);
    }
}

static void test_nonfinite(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    ctl_balance_input_t in = inp(0.05f, 0.1f);
    for (int k = 0; k < 50; k++) ctl_balance_step(&c, &in, &o);
    CHECK(o.duty[0] != 0.0f);
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (int b = 0; b < 3; b++) {
        for (int field = 0; field < 5; field++) {
            ctl_balance_input_t x = inp(0.05f, 0.1f);
            float *p = field == 0   ? &x.pitch
                       : field == 1 ? &x.pitch_rate
                       : field == 2 ? &x.yaw_rate
                       : field == 3 ? &x.lean_cmd
                                    : &x.yaw_rate_cmd;
            *p = bad[b];
            uint32_t f = ctl_balance_step(&c, &x, &o);
            CHECK(f & CTL_OUT_NONFINITE);
            CHECK(o.duty[0] == 0.0f && o.duty[1] == 0.0f);
            CHECK(ctl_finite(o.speed_est) && ctl_finite(o.pitch_setpoint));
        }
    }
    /* huge-but-finite inputs never overflow into a non-finite duty */
    in = inp(3e38f, 3e38f);
    ctl_balance_step(&c, &in, &o);
    CHECK(ctl_finite(o.duty[0]) && ctl_finite(o.duty[1]));
    CHECK(!ctl_finite(NAN) && !ctl_finite(INFINITY) && ctl_finite(0.0f) && ctl_finite(-3e38f));
}

/* Measured input for a wheel-centre speed v [m/s] (pitch rate pr). */
static ctl_balance_input_t meas_in(const ctl_balance_settings_t *s, float pitch, float pr, float v)
{
    ctl_balance_input_t in = inp(pitch, pr);
    float w = v / s->wheel_radius - pr; /* the sensor sees the wheel relative to the frame */
    in.wheel_rate[0] = w;
    in.wheel_rate[1] = w;
    in.wheel_valid = 1u;
    return in;
}

/* Measured wheel speed (CTL_SPEED_WHEELS): formula and sign, observer,
 * learnt external acceleration and its feed-forward, parked-only position
 * hold, fallback to the model (bumpless), non-finite wheel rates. */
static void test_wheel_speed(void)
{
    ctl_balance_settings_t s;
    ctl_balance_t c;
    ctl_balance_output_t o;
    ctl_balance_settings_default(&s);
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);

    /* v = r (mean wheel rate + pitch rate); the wheels differ (a turn) */
    ctl_balance_input_t in = inp(0.0f, 0.3f);
    in.wheel_rate[0] = 1.0f;
    in.wheel_rate[1] = 3.0f;
    in.wheel_valid = 1u;
    uint32_t f = ctl_balance_step(&c, &in, &o);
    float v = s.wheel_radius * (2.0f + 0.3f);
    CHECK_MSG(fabsf(o.speed_est - v) < 1e-5f, "speed %g expect %g", (double)o.speed_est, (double)v);
    CHECK((f & CTL_OUT_MEASURED) && o.speed_source == CTL_SPEED_WHEELS);
    /* first step: trim from the measured momentum speed, no feed-forward yet,
     * no position integral (faster than parked) */
    float vl = v + s.body_ml / s.mass_eff * 0.3f;
    float sp = -(s.speed_kp * vl);
    CHECK(c.speed_int == 0.0f);
    CHECK_MSG(fabsf(o.pitch_setpoint - sp) < 1e-6f, "sp %g expect %g", (double)o.pitch_setpoint, (double)sp);
    /* body tips forward, wheels still on the ground: the sensor reads -pitch_rate, speed 0 */
    ctl_balance_reset(&c);
    in = inp(0.0f, 0.5f);
    in.wheel_rate[0] = in.wheel_rate[1] = -0.5f;
    in.wheel_valid = 1u;
    ctl_balance_step(&c, &in, &o);
    CHECK(fabsf(o.speed_est) < 1e-6f);

    /* observer: a steady measured 0.5 m/s is followed whatever torque the law applies */
    ctl_balance_reset(&c);
    for (int k = 0; k < 2000; k++) {
        in = meas_in(&s, 0.0f, 0.0f, 0.5f);
        ctl_balance_step(&c, &in, &o);
    }
    CHECK_MSG(fabsf(o.speed_est - 0.5f) < 0.01f, "observer %g", (double)o.speed_est);

    /* external acceleration: no torque (all gains 0), measured speed ramps at -0.6 m/s^2 */
    ctl_balance_settings_t z = s;
    z.kp = z.kd = z.kff = z.speed_kp = z.speed_ki = z.wheel_speed_ki = 0.0f;
    CHECK(ctl_balance_init(&c, &z, DT) == CTL_OK);
    for (int k = 0; k < 2000; k++) {
        in = meas_in(&z, 0.0f, 0.0f, -0.6f * (float)k * DT);
        ctl_balance_step(&c, &in, &o);
    }
    CHECK_MSG(fabsf(c.acc_ext + 0.6f) < 0.02f, "acc_ext %g", (double)c.acc_ext);
    CHECK_MSG(fabsf(o.speed_est + 0.6f * 1999.0f * DT) < 0.02f, "ramp speed %g", (double)o.speed_est);
    /* the feed-forward leans into it: a backward external acceleration gives a forward set-point */
    z = s;
    z.speed_kp = z.speed_ki = z.wheel_speed_ki = 0.0f;
    CHECK(ctl_balance_init(&c, &z, DT) == CTL_OK);
    CHECK(c.k_ext > 0.0f);
    float k_ext = s.wheel_radius * s.mass_eff * (s.kp / (s.body_ml * 9.80665f) - 1.0f) / (s.kp - s.kff);
    CHECK(fabsf(c.k_ext - k_ext) < 1e-6f);
    in = meas_in(&z, 0.0f, 0.0f, 0.0f);
    ctl_balance_step(&c, &in, &o); /* starts the observer */
    c.acc_ext = c.acc_ff = -0.8f;
    ctl_balance_step(&c, &in, &o);
    CHECK_MSG(fabsf(o.pitch_setpoint - 0.8f * c.k_ext) < 1e-3f * c.k_ext, "sp %g", (double)o.pitch_setpoint);

    /* position hold counts only while parked */
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    in = meas_in(&s, 0.0f, 0.0f, 0.1f);
    for (int k = 0; k < 500; k++) ctl_balance_step(&c, &in, &o);
    CHECK(c.speed_int > 0.05f * 0.1f); /* 1 s at ~0.1 m/s: most of 0.1 m */
    float i1 = c.speed_int;
    in.lean_cmd = 0.05f; /* riding */
    for (int k = 0; k < 100; k++) ctl_balance_step(&c, &in, &o);
    CHECK(c.speed_int == i1);
    in = meas_in(&s, 0.0f, 0.0f, 1.0f); /* fast (once the observer has got there) */
    for (int k = 0; k < 500; k++) ctl_balance_step(&c, &in, &o);
    i1 = c.speed_int;
    for (int k = 0; k < 500; k++) ctl_balance_step(&c, &in, &o);
    CHECK(c.speed_int == i1);

    /* fallback: the model continues from the measured speed, the set-point does not jump */
    CHECK(ctl_balance_init(&c, &s, DT) == CTL_OK);
    for (int k = 0; k < 1500; k++) {
        in = meas_in(&s, 0.0f, 0.0f, 0.1f);
        ctl_balance_step(&c, &in, &o);
    }
    float v1 = o.speed_est, sp1 = o.pitch_setpoint;
    CHECK(c.speed_int != 0.0f);
    in = inp(0.0f, 0.0f); /* wheel_valid 0 */
    f = ctl_balance_step(&c, &in, &o);
    CHECK(!(f & CTL_OUT_MEASURED) && o.speed_source == s.speed_model);
    CHECK_MSG(fabsf(o.speed_est - v1) < 0.01f, "fallback speed %g vs %g", (double)o.speed_est, (double)v1);
    CHECK_MSG(fabsf(o.pitch_setpoint - sp1) < 1e-3f, "fallback sp %g vs %g", (double)o.pitch_setpoint, (double)sp1);
    /* and back */
    in = meas_in(&s, 0.0f, 0.0f, 0.1f);
    sp1 = o.pitch_setpoint;
    f = ctl_balance_step(&c, &in, &o);
    CHECK(f & CTL_OUT_MEASURED);
    CHECK_MSG(fabsf(o.pitch_setpoint - sp1) < 2e-3f, "back sp %g vs %g", (double)o.pitch_setpoint, (double)sp1);

    /* a non-finite wheel rate marked valid: the model is used, the output stays finite */
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (int b = 0; b < 3; b++) {
        in = meas_in(&s, 0.01f, 0.0f, 0.1f);
        in.wheel_rate[b % 2] = bad[b];
        f = ctl_balance_step(&c, &in, &o);
        CHECK(!(f & (CTL_OUT_MEASURED | CTL_OUT_NONFINITE)));
        CHECK(ctl_finite(o.duty[0]) && ctl_finite(o.duty[1]) && o.duty[0] != 0.0f);
        CHECK(ctl_finite(o.speed_est) && ctl_finite(c.vint) && ctl_finite(c.acc_ext));
    }
    /* the new settings are range-checked */
    ctl_balance_settings_t b = s;
    b.wheel_blend_s = 0.0f;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    b = s;
    b.wheel_speed_ki = NAN;
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
    b = s;
    b.speed_model = CTL_SPEED_WHEELS; /* an output code, not a model to choose */
    CHECK(ctl_balance_init(&c, &b, DT) == CTL_E_SETTINGS);
}

int main(void)
{
    test_settings();
    test_pd();
    test_saturation_slew();
    test_steering();
    test_speed_loop();
    test_nonfinite();
    test_wheel_speed();
    CHECK_DONE();
}
