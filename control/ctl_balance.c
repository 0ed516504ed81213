/* ctl_balance.c — see ctl_balance.h. */
#include "ctl_balance.h"

#include <stddef.h>
#include <string.h>


#define CTL_G 9.80665f /* m/s^2 */
#define CTL_LEAN_HOLD 0.002f /* rad: |operator lean| beyond which the position integral is held */
#define CTL_HOLD_SPEED 0.2f  /* m/s: |speed| beyond which the position integral is held */

static float clampf(float x, float lo, float hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* 1 when all five are finite: x - x is +0 for a finite x and NaN for
 * NaN/inf, so the sum is 0 exactly when every one is finite (one branch,
 * no libm; the build never contracts or reassociates: -ffp-contract=off,
 * no -ffast-math). */
static int all_finite5(float a, float b, float c, float d, float e)
{
    float z = ((a - a) + (b - b)) + ((c - c) + (d - d)) + (e - e);
    return z == 0.0f;
}

static int in_range(float x, float lo, float hi)
{
    return ctl_finite(x) && x >= lo && x <= hi;
}

/* Linearised model of the default sim vehicle (85 kg body, COM 0.92 m
 * above the axle, r = 0.24 m): pitch'' = 24.6 pitch - 0.143 tau.
 * kp, kd place the pitch poles at ~10 rad/s, zeta ~0.8. */
static const ctl_balance_settings_t k_default = {
    .kp = 900.0f,
    .kd = 115.0f,
    .kff = 172.0f,
    .speed_kp = 0.04f,
    .speed_ki = 0.004f,
    .trim_max = 0.12f,
    .lean_max = 0.20f,
    .yaw_kp = 20.0f,
    .yaw_ki = 40.0f,
    .yaw_rate_max = 2.0f,
    .torque_per_duty = 60.0f,
    .duty_max = 0.95f,
    .slew_per_s = 40.0f,
    .wheel_radius = 0.24f,
    .mass_eff = 94.0f,
    .body_j = 95.9f,
    .body_ml = 78.0f,
    .speed_leak_s = 10.0f,
    .speed_max = 12.0f,
    .speed_model = CTL_SPEED_FORCE,
    .blend_s = 3.0f,
    .slope_gain = 1.8f,
    .slope_deadband = 0.15f,
    .wheel_speed_ki = 0.02f,
    .wheel_blend_s = 0.3f,
};

void ctl_balance_settings_default(ctl_balance_settings_t *s)
{
    *s = k_default;
}

int ctl_ranges_ok(const void *s, const ctl_range_t *t, unsigned n)
{
    for (unsigned i = 0; i < n; i++) {
        float v;
        memcpy(&v, (const unsigned char *)s + t[i].off, sizeof v);
        if (!in_range(v, t[i].lo, t[i].hi)) {
            return 0;
        }
    }
    return 1;
}

/* Ranges of the float settings (table: smaller than a chain of checks). */
#define R(f, lo, hi) {(uint8_t)offsetof(ctl_balance_settings_t, f), lo, hi}
static const ctl_range_t k_ranges[] = {
    R(kp, 0.0f, 1e4f),          R(kd, 0.0f, 2e3f),           R(kff, 0.0f, 1e4f),
    R(speed_kp, 0.0f, 1.0f),    R(speed_ki, 0.0f, 1.0f),     R(trim_max, 0.0f, 0.35f),
    R(lean_max, 0.0f, 0.35f),   R(yaw_kp, 0.0f, 500.0f),     R(yaw_ki, 0.0f, 2000.0f),
    R(yaw_rate_max, 0.0f, 6.0f), R(torque_per_duty, 0.01f, 1e4f), R(duty_max, 0.05f, 1.0f),
    R(slew_per_s, 0.01f, 1e6f), R(wheel_radius, 0.02f, 1.0f), R(mass_eff, 0.1f, 1e4f),
    R(body_j, 0.01f, 1e4f),     R(body_ml, 0.01f, 1e4f),     R(speed_leak_s, 0.01f, 1e4f),
    R(speed_max, 0.1f, 100.0f), R(blend_s, 0.1f, 100.0f),    R(slope_gain, 0.0f, 100.0f),
    R(slope_deadband, 0.0f, 10.0f), R(wheel_speed_ki, 0.0f, 1.0f),
    R(wheel_blend_s, 0.02f, 10.0f),
};
#undef R

int ctl_balance_init(ctl_balance_t *c, const ctl_balance_settings_t *s, float dt)
{
    if (!c || !s || !in_range(dt, 1.0f / 4000.0f, 1.0f / 20.0f) || s->speed_model > 3u) {
        return CTL_E_SETTINGS;
    }
    if (!ctl_ranges_ok(s, k_ranges, (unsigned)(sizeof k_ranges / sizeof k_ranges[0]))) {
        return CTL_E_SETTINGS;
    }
    c->s = *s;
    c->dt = dt;
    c->k_leak = 1.0f - dt / s->speed_leak_s;
    c->inv_ml = 1.0f / s->body_ml;
    c->j_over_ml = s->body_j / s->body_ml;
    c->ml_over_meff = s->body_ml / s->mass_eff;
    c->inv_r_meff = 1.0f / (s->wheel_radius * s->mass_eff);
    c->k_b1 = 2.0f / s->blend_s;
    c->k_b2 = 1.0f / (s->blend_s * s->blend_s);
    c->k_w1 = 2.0f / s->wheel_blend_s;
    c->k_w2 = 1.0f / (s->wheel_blend_s * s->wheel_blend_s);
    /* Set-point that holds the vehicle against an external acceleration a
     * (slope, steady push), from the steady state of the PD law and the
     * body's balance (tau = kp (p - sp) + kff sp, body_ml g p = tau, tau =
     * -mass_eff r a): sp = -k_ext a. 0 when kp <= kff (no such steady state). */
    c->k_ext = 0.0f;
    if (s->kp > s->kff) {
        float k = s->wheel_radius * s->mass_eff * (s->kp / (s->body_ml * CTL_G) - 1.0f) / (s->kp - s->kff);
        c->k_ext = k > 0.0f ? k : 0.0f;
    }
    c->inv_tpd = 1.0f / s->torque_per_duty;
    c->slew_step = s->slew_per_s * dt;
    ctl_balance_reset(c);
    return CTL_OK;
}

int ctl_balance_set(ctl_balance_t *c, const ctl_balance_settings_t *s)
{
    ctl_balance_t tmp;
    if (!c || ctl_balance_init(&tmp, s, c->dt) != CTL_OK) {
        return CTL_E_SETTINGS;
    }
    tmp.vint = c->vint;
    tmp.vint_b = c->vint_b;
    tmp.acc_ext = c->acc_ext;
    tmp.acc_ff = c->acc_ff;
    tmp.speed_int = c->speed_int;
    tmp.yaw_int = c->yaw_int;
    tmp.duty_prev[0] = c->duty_prev[0];
    tmp.duty_prev[1] = c->duty_prev[1];
    tmp.measured = c->measured;
    *c = tmp;
    return CTL_OK;
}

void ctl_balance_reset(ctl_balance_t *c)
{
    c->vint = 0.0f;
    c->vint_b = 0.0f;
    c->acc_ext = 0.0f;
    c->acc_ff = 0.0f;
    c->speed_int = 0.0f;
    c->yaw_int = 0.0f;
    c->duty_prev[0] = 0.0f;
    c->duty_prev[1] = 0.0f;
    c->measured = 0;
}

static float slew(float target, float prev, float step, uint32_t *flags)
{
    float d = target - prev;
    if (d > step) {
        *flags |= CTL_OUT_SLEW;
        return prev + step;
    }
    if (d < -step) {
        *flags |= CTL_OUT_SLEW;
        return prev - step;
    }
    return target;
}

uint32_t ctl_balance_step(ctl_balance_t *c, const ctl_balance_input_t *in, ctl_balance_output_t *out)
{
    const ctl_balance_settings_t *s = &c->s;
    uint32_t flags = 0;

    if (!all_finite5(in->pitch, in->pitch_rate, in->yaw_rate, in->lean_cmd, in->yaw_rate_cmd)) {
        goto nonfinite;
    }

    /* Measured wheel speed when valid (a non-finite one is not valid). */
    uint32_t meas = in->wheel_valid == 1u && ctl_finite(in->wheel_rate[0]) && ctl_finite(in->wheel_rate[1]);
    float v, vl, ki;
    float e_meas = 0.0f;
    if (meas) {
        /* wheel-centre speed: wheel relative to the frame + the frame's rotation;
         * the momentum speed the FORCE model integrates */
        float vm = s->wheel_radius * (0.5f * (in->wheel_rate[0] + in->wheel_rate[1]) + in->pitch_rate);
        float vlm = vm + c->ml_over_meff * in->pitch_rate;
        if (!c->measured) {
            c->vint = vlm; /* the observer starts from the measurement */
            c->measured = 2u; /* switching in: see below */
        }
        e_meas = vlm - c->vint;
        vl = clampf(c->vint, -s->speed_max, s->speed_max);
        v = clampf(c->vint - c->ml_over_meff * in->pitch_rate, -s->speed_max, s->speed_max);
        ki = s->wheel_speed_ki;
    } else {
        /* Speed from the model (before this step's torque). */
        v = c->vint - (s->speed_model == CTL_SPEED_BODY ? c->j_over_ml : c->ml_over_meff) * in->pitch_rate;
        v = clampf(v, -s->speed_max, s->speed_max);
        /* The loop regulates the momentum speed (vint: the mass-weighted speed
         * of wheels and body, without the backward dip of the wheels when the
         * body tips forward), except for the BODY model which has none. */
        vl = s->speed_model == CTL_SPEED_BODY ? v : clampf(c->vint, -s->speed_max, s->speed_max);
        ki = s->speed_ki;
    }
    if (meas != c->measured) {
        /* bumpless switch (2: into measured): the integral term keeps its value */
        float ki_old = meas ? s->speed_ki : s->wheel_speed_ki;
        c->speed_int = ki > 0.0f ? c->speed_int * (ki_old / ki) : 0.0f;
        c->measured = meas;
    }

    /* Outer speed loop -> set-point trim, with conditional integration. */
    float lean = clampf(in->lean_cmd, -s->lean_max, s->lean_max);
    /* With measured speed the integral is position: it only counts while
     * the vehicle is parked (no operator lean, slow); riding it is held (a
     * lean asks for motion, not for the old position). */
    int count = !meas || ((ctl_absf(lean) <= CTL_LEAN_HOLD) & (ctl_absf(vl) <= CTL_HOLD_SPEED));
    float int_new = count ? c->speed_int + vl * c->dt : c->speed_int;
    float trim = -(s->speed_kp * vl + ki * int_new);
    trim -= c->k_ext * c->acc_ff; /* the lean that cancels the learnt external acceleration */
    int trim_sat = 0;
    if (trim > s->trim_max) {
        trim = s->trim_max;
        trim_sat = 1;
    } else if (trim < -s->trim_max) {
        trim = -s->trim_max;
        trim_sat = 1;
    }
    float sp = lean + trim;

    /* Inner PD on pitch, D from the gyro rate. */
    float tau = s->kp * (in->pitch - sp) + s->kd * in->pitch_rate + s->kff * sp;
    float base = 0.5f * tau * c->inv_tpd; /* duty per wheel */
    int out_sat = 0;
    if (base > s->duty_max) {
        base = s->duty_max;
        out_sat = 1;
    } else if (base < -s->duty_max) {
        base = -s->duty_max;
        out_sat = 1;
    }
    /* Anti-windup: integrate only while neither the trim nor the output is saturated. */
    if (!trim_sat && !out_sat) {
        c->speed_int = int_new;
    } else {
        flags |= trim_sat ? CTL_OUT_TRIM_LIMIT : 0u;
        flags |= out_sat ? CTL_OUT_SATURATED : 0u;
    }

    /* Steering: differential, limited to the headroom left by balance. */
    float yaw_cmd = clampf(in->yaw_rate_cmd, -s->yaw_rate_max, s->yaw_rate_max);
    float yaw_err = yaw_cmd - in->yaw_rate;
    float yaw_int_new = c->yaw_int + yaw_err * c->dt;
    float diff = (s->yaw_kp * yaw_err + s->yaw_ki * yaw_int_new) * c->inv_tpd;
    float room = s->duty_max - (base < 0.0f ? -base : base);
    if (diff > room || diff < -room) {
        diff = clampf(diff, -room, room); /* anti-windup: keep the old integral */
    } else {
        c->yaw_int = yaw_int_new;
    }

    float dl = slew(base - diff, c->duty_prev[0], c->slew_step, &flags);
    float dr = slew(base + diff, c->duty_prev[1], c->slew_step, &flags);
    dl = clampf(dl, -s->duty_max, s->duty_max);
    dr = clampf(dr, -s->duty_max, s->duty_max);

    /* Last-stage check: nothing non-finite leaves this function. */
    if (!all_finite5(dl, dr, tau, v, c->speed_int) ||
        !all_finite5(c->yaw_int, c->vint, c->vint_b, c->acc_ext, c->acc_ff)) {
        goto nonfinite;
    }

    /* Integrate the model acceleration with the applied torque (leaky). */
    float tau_applied = (dl + dr) * s->torque_per_duty;
    float acc_body = CTL_G * in->pitch - tau_applied * c->inv_ml;
    float acc_force = tau_applied * c->inv_r_meff;
    if (meas) {
        /* observer: FORCE model + external acceleration, corrected by the
         * measured momentum speed (second order, time constant wheel_blend_s) */
        flags |= CTL_OUT_MEASURED;
        c->vint = c->vint + (acc_force + c->acc_ext + c->k_w1 * e_meas) * c->dt;
        c->acc_ext = clampf(c->acc_ext + c->k_w2 * e_meas * c->dt, -3.0f, 3.0f);
        c->acc_ff = c->acc_ext;
        /* the BODY integral follows (bumpless fallback to BODY/BLEND/FORCE_SLOPE) */
        if (s->speed_model != CTL_SPEED_FORCE) {
            c->vint_b = c->vint + (c->j_over_ml - c->ml_over_meff) * in->pitch_rate;
        }
    } else {
        c->acc_ff *= c->k_leak; /* the feed-forward fades after a measured stretch */
        if (s->speed_model == CTL_SPEED_BODY) {
            c->vint = c->vint * c->k_leak + acc_body * c->dt;
        } else if (s->speed_model == CTL_SPEED_FORCE) {
            /* after a measured stretch: the learnt external acceleration fades
             * with the leak (in the model and in the feed-forward) */
            c->vint = c->vint * c->k_leak + (acc_force + c->acc_ff) * c->dt;
        } else if (s->speed_model == CTL_SPEED_FORCE_SLOPE) {
            /* FORCE + slope: the BODY/FORCE speed difference, beyond a deadband,
             * teaches a constant external acceleration. */
            float vb = c->vint_b - c->j_over_ml * in->pitch_rate;
            float d = vb - v;
            float th = s->slope_deadband;
            float dz = d > th ? d - th : (d < -th ? d + th : 0.0f);
            c->acc_ext = clampf(c->acc_ext + s->slope_gain * dz * c->dt, -3.0f, 3.0f);
            c->vint = c->vint * c->k_leak + (acc_force + c->acc_ext) * c->dt;
            c->vint_b = c->vint_b * c->k_leak + acc_body * c->dt;
        } else {
            float vb = c->vint_b - c->j_over_ml * in->pitch_rate;
            float e = vb - v;
            c->vint = c->vint + (acc_force + c->acc_ext + c->k_b1 * e) * c->dt;
            c->acc_ext = clampf(c->acc_ext + c->k_b2 * e * c->dt, -3.0f, 3.0f);
            c->vint_b = c->vint_b * c->k_leak + acc_body * c->dt;
        }
    }

    c->duty_prev[0] = dl;
    c->duty_prev[1] = dr;
    out->duty[0] = dl;
    out->duty[1] = dr;
    out->torque = tau;
    out->pitch_setpoint = sp;
    out->speed_est = v;
    out->speed_source = meas ? CTL_SPEED_WHEELS : s->speed_model;
    out->flags = flags;
    return flags;

nonfinite:
    ctl_balance_reset(c);
    out->duty[0] = 0.0f;
    out->duty[1] = 0.0f;
    out->torque = 0.0f;
    out->pitch_setpoint = 0.0f;
    out->speed_est = 0.0f;
    out->speed_source = s->speed_model;
    out->flags = CTL_OUT_NONFINITE;
    return CTL_OUT_NONFINITE;
}
