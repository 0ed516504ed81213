/* SPDX-License-Identifier: Apache-2.0 */
/* ctl_balance.c — see ctl_balance.h. */
#include "ctl_balance.h"
#include "ctl_float.h"

#include <stddef.h>
#include <string.h>

#define CTL_G           9.80665f /* m/s^2 */
#define CTL_LEAN_HOLD   0.002f   /* rad: |operator lean| beyond which the position integral is held */
#define CTL_HOLD_SPEED  0.2f     /* m/s: |speed| beyond which the position integral is held */
#define CTL_ACC_EXT_MAX 3.0f     /* m/s^2: |learnt external acceleration| limit */

/* x limited to [-m, m] (m >= 0); NaN stays NaN. A result != x tells that
 * x was limited (or is NaN: then the step ends non-finite anyway). */
static float clamp_abs(float x, float m)
{
    if (!(ctl_absf(x) > m)) {
        return x; /* inside, or NaN */
    }
    return x < 0.0f ? -m : m;
}

/* Defaults (ctl_balance.h's list): linearised model of the default sim
 * vehicle (85 kg body, COM 0.92 m above the axle, r = 0.24 m): pitch'' =
 * 24.6 pitch - 0.143 tau; kp, kd place the pitch poles at ~10 rad/s, zeta
 * ~0.8. */
static const ctl_balance_settings_t k_default = {CTL_BALANCE_SETTINGS(CTL_SETTING_DEFAULT)};

/* The range of every field, from the same list. */
static const ctl_setting_range_t k_range[] = {CTL_BALANCE_SETTINGS(CTL_SETTING_RANGE)};
enum {
    CTL_BALANCE_SETTINGS(CTL_SETTING_INDEX) N_FIELDS
};
static const uint32_t k_u32_fields = 0u CTL_BALANCE_SETTINGS(CTL_SETTING_U32_BIT);
#define N_RANGE (sizeof k_range / sizeof k_range[0])
_Static_assert(N_FIELDS <= 32, "one bit of k_u32_fields per field");
_Static_assert(sizeof(ctl_balance_settings_t) == 4u * N_RANGE, "the settings: the listed 4-byte fields, in order");
_Static_assert(offsetof(ctl_balance_t, dt) == sizeof(ctl_balance_settings_t), "ctl_settings_load: settings, then dt");

hal_status_t ctl_balance_settings_check(const ctl_balance_settings_t *s, unsigned *which)
{
    if (!s || !ctl_settings_in_range(s, k_range, k_u32_fields, N_RANGE)) {
        return CTL_E_SETTINGS;
    }
#define HOLDS_(name, code, holds, why) \
    if (!(holds)) { \
        if (which) *which = code; \
        return CTL_E_CONSTRAINT; \
    }
    CTL_BALANCE_CONSTRAINTS(HOLDS_)
#undef HOLDS_
    return CTL_OK;
}

int ctl_balance_gains_stable(const ctl_balance_settings_t *s)
{
    /* the model of ctl_balance.h, th'' = a th - b tau, and the conditions
     * below multiplied by Je > 0: aj = a Je, bj = b Je */
    const float ml = s->body_ml, je = s->body_j - ml * ml / s->mass_eff;
    const float aj = ml * CTL_G, bj = 1.0f + ml / (s->mass_eff * s->wheel_radius);
    const float wn2j = bj * s->kp - aj; /* closed-loop natural frequency squared, times Je */
    const float bkdj = bj * s->kd;      /* = 2 zeta wn Je */
    /* wn >= sqrt(a), and zeta >= ZETA_MIN: (b kd)^2 >= 4 ZETA_MIN^2 wn^2; false for NaN */
    return je > 0.0f && wn2j >= aj && bkdj > 0.0f &&
           bkdj * bkdj >= 4.0f * CTL_STABLE_ZETA_MIN * CTL_STABLE_ZETA_MIN * wn2j * je;
}

void ctl_balance_settings_default(ctl_balance_settings_t *s)
{
    memcpy(s, &k_default, sizeof k_default); /* a tail call */
}

/* Init (zero = sizeof *c: the state is zeroed too) or set (zero = the
 * offset of the state, which stays): the settings and dt checked and
 * copied, the coefficients computed from them (c is not NULL: init and set
 * check it). */
static hal_status_t setup(ctl_balance_t *c, const ctl_balance_settings_t *src, float dt, size_t zero)
{
    hal_status_t err = ctl_balance_settings_check(src, NULL);
    if (err != CTL_OK) {
        return err;
    }
    /* the settings (src may be c's own) and dt; the coefficients zeroed
     * (and, for init, the state: ctl_balance_reset) */
    err = ctl_settings_load(c, zero, src, sizeof c->s, dt);
    if (err != CTL_OK) {
        return err;
    }
    const ctl_balance_settings_t *s = &c->s;
    c->j_over_ml = s->body_j / s->body_ml;
    c->ml_over_meff = s->body_ml / s->mass_eff;
    c->r_meff = s->wheel_radius * s->mass_eff;
    /* Set-point that holds the vehicle against an external acceleration a
     * (slope, steady push), from the steady state of the PD law and the
     * body's balance (tau = kp (p - sp) + kff sp, body_ml g p = tau, tau =
     * -mass_eff r a): sp = -k_ext a. 0 when kp <= kff (no such steady state). */
    if (s->kp > s->kff) {
        float k = s->wheel_radius * s->mass_eff * (s->kp / (s->body_ml * CTL_G) - 1.0f) / (s->kp - s->kff);
        if (k > 0.0f) {
            c->k_ext = k; /* else it stays 0 */
        }
    }
    return CTL_OK;
}

hal_status_t ctl_balance_init(ctl_balance_t *c, const ctl_balance_settings_t *s, float dt)
{
    return c ? setup(c, s, dt, sizeof *c) : CTL_E_SETTINGS;
}

hal_status_t ctl_balance_set(ctl_balance_t *c, const ctl_balance_settings_t *s)
{
    /* settings and coefficients; the state stays (nothing changes on an error) */
    return c ? setup(c, s, c->dt, offsetof(ctl_balance_t, vint)) : CTL_E_SETTINGS;
}

void ctl_balance_reset(ctl_balance_t *c)
{
    memset(&c->vint, 0, sizeof *c - offsetof(ctl_balance_t, vint));
}

/* ctl_all_finite5 for eleven values: one sum, one branch. */
static inline int all_finite11(float a, float b, float c, float d, float e, float f, float g, float h, float i, float j,
                               float k)
{
    const float z = -0.0f;
    return a * z + b * z + c * z + d * z + e * z + f * z + g * z + h * z + i * z + j * z + k * z == 0.0f;
}

/* target, or prev moved by at most step towards it (flags CTL_OUT_SLEW). */
static float slew(float target, float prev, float step, uint32_t *flags)
{
    float d = target - prev;
    if (ctl_absf(d) > step) {
        *flags |= CTL_OUT_SLEW;
        return d < 0.0f ? prev - step : prev + step;
    }
    return target;
}

/* The wheel-speed measurement of this step: 1 when valid (wheel_valid and
 * both rates finite), else 0; *ref is the measured momentum speed (the
 * wheel-centre speed, wheel relative to the frame + the frame's rotation,
 * plus the body's share that the FORCE model integrates), used only when
 * valid (not finite when a rate is not). At a
 * switch between measured and modelled speed the observer starts from the
 * measurement and the speed integral is rescaled by the ratio of the
 * integral gains (bumpless; computed here: switches are rare). */
static uint32_t speed_measure(ctl_balance_t *c, const ctl_balance_input_t *in, float *ref)
{
    const ctl_balance_settings_t *s = &c->s;
    const float pr = in->pitch_rate;
    uint32_t meas =
        (uint32_t)((in->wheel_valid == 1u) & ctl_all_finite5(in->wheel_rate[0], in->wheel_rate[1], 0.0f, 0.0f, 0.0f));
    *ref = s->wheel_radius * (0.5f * (in->wheel_rate[0] + in->wheel_rate[1]) + pr) + c->ml_over_meff * pr;
    if (meas != c->measured) {
        if (meas) {
            c->vint = *ref;
        }
        const float ki[2] = {s->speed_ki, s->wheel_speed_ki}; /* modelled, measured speed */
        c->speed_int = ki[meas] > 0.0f ? c->speed_int * (ki[!meas] / ki[meas]) : 0.0f;
        c->measured = meas;
    }
    return meas;
}

/* Outer speed loop: the pitch set-point lean + trim, trim = -(speed_kp vl +
 * ki integral) - the lean that cancels the learnt external acceleration,
 * clamped to trim_max (CTL_OUT_TRIM_LIMIT in *flags). *int_new is the
 * integral with this step counted: with measured speed it is position and
 * only counts while the vehicle is parked (no operator lean, slow); riding
 * it is held (a lean asks for motion, not for the old position). */
static float speed_loop(const ctl_balance_t *c, float lean, float vl, uint32_t meas, float ki, float *int_new,
                        uint32_t *flags)
{
    const ctl_balance_settings_t *s = &c->s;
    int count = !meas || ((int)(ctl_absf(lean) <= CTL_LEAN_HOLD) & (int)(ctl_absf(vl) <= CTL_HOLD_SPEED));
    *int_new = count ? c->speed_int + vl * c->dt : c->speed_int;
    float trim = -(s->speed_kp * vl + ki * *int_new);
    trim -= c->k_ext * c->acc_ff;
    const float trim_l = clamp_abs(trim, s->trim_max);
    if (trim_l != trim) {
        *flags = CTL_OUT_TRIM_LIMIT;
    }
    return lean + trim_l;
}

/* Steering: the differential duty per wheel, limited to the headroom left
 * by the balance duty base (the integral is frozen while limited). */
static float steer(ctl_balance_t *c, const ctl_balance_input_t *in, float base)
{
    const ctl_balance_settings_t *s = &c->s;
    float yaw_err = clamp_abs(in->yaw_rate_cmd, s->yaw_rate_max) - in->yaw_rate;
    float yaw_int_new = c->yaw_int + yaw_err * c->dt;
    float diff = (s->yaw_kp * yaw_err + s->yaw_ki * yaw_int_new) / s->torque_per_duty;
    const float diff_l = clamp_abs(diff, s->duty_max - ctl_absf(base));
    if (diff_l == diff) {
        c->yaw_int = yaw_int_new; /* anti-windup: else the old integral stays */
    }
    return diff_l;
}

/* The speed estimator m (speed_model, or CTL_SPEED_WHEELS while measured)
 * over this step, with the duties dl, dr applied: the model acceleration
 * integrated (the FORCE model from the torque, the BODY model from the
 * pitch), corrected towards a reference speed with the error e (measured:
 * the momentum speed ref against vint; BLEND, FORCE_SLOPE: the BODY speed
 * against v, the speed of this step), learning the external acceleration
 * acc_ext (|acc_ext| <= 3 m/s^2); then the BODY integral. */
static void speed_update(ctl_balance_t *c, uint32_t m, const ctl_balance_input_t *in, float ref, float v, float dl,
                         float dr)
{
    const ctl_balance_settings_t *s = &c->s;
    const float pr = in->pitch_rate, dt = c->dt;
    const uint32_t meas = m == CTL_SPEED_WHEELS;
    const float tau_applied = (dl + dr) * s->torque_per_duty;
    const float acc_body = CTL_G * in->pitch - tau_applied / s->body_ml;
    const float body_speed = c->vint_b - c->j_over_ml * pr;
    const float acc_old = c->acc_ext;
    float acc = tau_applied / c->r_meff;              /* the FORCE model's */
    const float k_leak = 1.0f - dt / s->speed_leak_s; /* the leak per step */
    float acc_new = acc_old, ext = 0.0f, corr = 0.0f, leak = k_leak;
    /* the feed-forward follows the learnt value while measured, then fades */
    const float acc_ff = c->acc_ff * k_leak;
    switch (m) {
    case CTL_SPEED_BODY: /* the body's angular momentum, leaky */
        acc = acc_body;
        break;
    case CTL_SPEED_FORCE_SLOPE: /* FORCE + a slope learnt from BODY-FORCE beyond the deadband, leaky */
    case CTL_SPEED_BLEND:       /* FORCE corrected towards BODY */
    case CTL_SPEED_WHEELS: {    /* FORCE corrected towards the measurement */
        /* the speed error towards the reference; acc_ext learns k2 d */
        const float e = meas ? ref - c->vint : body_speed - v;
        float k2, d;
        if (m == CTL_SPEED_FORCE_SLOPE) {
            k2 = s->slope_gain;
            d = e - clamp_abs(e, s->slope_deadband);
        } else {
            /* second-order complementary filter, time constant t (gains
             * 2/t, 1/t^2); no leak */
            const float t = meas ? s->wheel_blend_s : s->blend_s;
            k2 = 1.0f / (t * t);
            d = e;
            corr = 2.0f / t * e;
            leak = 1.0f;
        }
        acc_new = clamp_abs(acc_old + k2 * d * dt, CTL_ACC_EXT_MAX);
        ext = acc_old;
        break;
    }
    default: /* FORCE, leaky; after a measured stretch the learnt external
              * acceleration fades with the leak (here and in the feed-forward) */
        ext = acc_ff;
        break;
    }
    c->acc_ff = meas ? acc_new : acc_ff;
    c->vint = c->vint * leak + (acc + ext + corr) * dt;
    c->acc_ext = acc_new;
    if (meas) {
        /* the BODY integral follows (bumpless fallback to BODY/BLEND/FORCE_SLOPE) */
        if (s->speed_model != CTL_SPEED_FORCE) {
            c->vint_b = c->vint + (c->j_over_ml - c->ml_over_meff) * pr;
        }
    } else if (s->speed_model >= CTL_SPEED_BLEND) {
        c->vint_b = c->vint_b * k_leak + acc_body * dt;
    }
}

/* Per wheel (left, right): slew limit, then duty_max. Written to the
 * output and duty_prev at once: a non-finite result zeroes both later. */
static void wheel_duties(ctl_balance_t *c, float base, float diff, ctl_balance_output_t *out, uint32_t *flags)
{
    for (unsigned i = 0; i < 2u; i++) {
        diff = -diff; /* left base - diff, right base + diff */
        c->duty_prev[i] = out->duty[i] =
            clamp_abs(slew(base + diff, c->duty_prev[i], c->s.slew_per_s * c->dt, flags), c->s.duty_max);
    }
}

/* A non-finite value was seen: the state reset, a zero output. */
static uint32_t nonfinite(ctl_balance_t *c, ctl_balance_output_t *out)
{
    ctl_balance_reset(c);
    memset(out, 0, sizeof *out);
    out->speed_source = c->s.speed_model;
    out->flags = CTL_OUT_NONFINITE;
    return CTL_OUT_NONFINITE;
}

uint32_t ctl_balance_step(ctl_balance_t *c, const ctl_balance_input_t *in, ctl_balance_output_t *out)
{
    const ctl_balance_settings_t *s = &c->s;
    const float pr = in->pitch_rate;
    uint32_t flags = 0;
    float ref; /* measured momentum speed */
    const uint32_t meas = speed_measure(c, in, &ref);
    const uint32_t m = meas ? CTL_SPEED_WHEELS : s->speed_model; /* the speed estimator */
    const float ki = meas ? s->wheel_speed_ki : s->speed_ki;     /* the speed loop's integral gain */
    /* Speed (before this step's torque). The loop regulates the momentum
     * speed (vint: the mass-weighted speed of wheels and body, without the
     * backward dip of the wheels when the body tips forward), except for the
     * BODY model which has none. */
    const uint32_t body = m == CTL_SPEED_BODY;
    float v = clamp_abs(c->vint - (body ? c->j_over_ml : c->ml_over_meff) * pr, s->speed_max);
    float vl = clamp_abs(body ? v : c->vint, s->speed_max);
    float int_new;
    const float sp = speed_loop(c, clamp_abs(in->lean_cmd, s->lean_max), vl, meas, ki, &int_new, &flags);

    /* Inner PD on pitch, D from the gyro rate. */
    float tau = s->kp * (in->pitch - sp) + s->kd * pr + s->kff * sp;
    const float base_d = 0.5f * tau / s->torque_per_duty; /* duty per wheel */
    const float base = clamp_abs(base_d, s->duty_max);
    if (base != base_d) {
        flags |= CTL_OUT_SATURATED;
    }
    /* Anti-windup: integrate only while neither the trim nor the output is saturated. */
    if (!flags) {
        c->speed_int = int_new;
    }
    wheel_duties(c, base, steer(c, in, base), out, &flags);
    const float dl = out->duty[0], dr = out->duty[1];

    /* Last-stage check: nothing non-finite leaves this function; the state
     * written before it is reset. The commands and the yaw rate are checked
     * as they came in (the limits above turn +-inf into finite values); a
     * non-finite pitch or pitch rate makes tau non-finite (kp, kd >= 0: +-inf
     * or NaN). v is finite when vint is (the clamp limits +-inf, the
     * pitch-rate term cannot be NaN); yaw_int is always finite (stored only
     * when diff is not limited, i.e. finite, which needs a finite
     * yaw_int_new). */
    if (!all_finite11(c->vint, c->vint_b, c->acc_ext, c->acc_ff, c->speed_int, tau, dl, dr, in->yaw_rate, in->lean_cmd,
                      in->yaw_rate_cmd)) {
        return nonfinite(c, out);
    }
    speed_update(c, m, in, ref, v, dl, dr);
    flags |= meas ? CTL_OUT_MEASURED : 0u;
    out->torque = tau;
    out->pitch_setpoint = sp;
    out->speed_est = v;
    out->speed_source = m;
    out->flags = flags;
    return flags;
}
