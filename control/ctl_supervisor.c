/* SPDX-License-Identifier: Apache-2.0 */
/* ctl_supervisor.c — see ctl_supervisor.h. */
#include "ctl_supervisor.h"
#include "ctl_balance.h" /* ctl_settings_load */
#include "ctl_float.h"

#include <stddef.h>
#include <string.h>

/* Defaults and ranges: ctl_supervisor.h's list. */
static const ctl_sup_settings_t k_default = {CTL_SUP_SETTINGS(CTL_SETTING_DEFAULT)};

static const ctl_setting_range_t k_range[] = {CTL_SUP_SETTINGS(CTL_SETTING_RANGE)};
enum {
    CTL_SUP_SETTINGS(CTL_SETTING_INDEX) N_FIELDS
};
static const uint32_t k_u32_fields = 0u CTL_SUP_SETTINGS(CTL_SETTING_U32_BIT);
#define N_RANGE (sizeof k_range / sizeof k_range[0])
_Static_assert(N_FIELDS <= 32, "one bit of k_u32_fields per field");
_Static_assert(sizeof(ctl_sup_settings_t) == 4u * N_RANGE, "the settings: the listed 4-byte fields, in order");
_Static_assert(offsetof(ctl_supervisor_t, dt) == sizeof(ctl_sup_settings_t), "ctl_settings_load: settings, then dt");

/* The time setting of each slot of lim[] (CTL_SUP_LIM_*); 0 for none (offset
 * 0 is tilt_pitch_limit, no time): such a condition stops at once, lim 1. */
static const uint8_t k_lim_field[CTL_SUP_NUM_LIM] = {
    [CTL_SUP_LIM_ARM] = offsetof(ctl_sup_settings_t, arm_time_s),
    [CTL_SUP_LIM_TILT] = offsetof(ctl_sup_settings_t, tilt_time_s),
    [CTL_SUP_LIM_FUSION] = offsetof(ctl_sup_settings_t, fusion_time_s),
    [CTL_SUP_LIM_STALE] = offsetof(ctl_sup_settings_t, stale_time_s),
    [CTL_SUP_LIM_SUPPLY] = offsetof(ctl_sup_settings_t, supply_time_s),
    [CTL_SUP_LIM_NONFINITE] = offsetof(ctl_sup_settings_t, stale_time_s),
    [CTL_SUP_LIM_SAT] = offsetof(ctl_sup_settings_t, sat_time_s),
    [CTL_SUP_LIM_LIFT] = offsetof(ctl_sup_settings_t, lift_time_s),
    [CTL_SUP_LIM_ARM_TIMEOUT] = offsetof(ctl_sup_settings_t, arm_timeout_s),
};
_Static_assert(offsetof(ctl_sup_settings_t, tilt_pitch_limit) == 0, "k_lim_field: 0 is no time setting");

hal_status_t ctl_sup_settings_check(const ctl_sup_settings_t *s, unsigned *which)
{
    if (!s || !ctl_settings_in_range(s, k_range, k_u32_fields, N_RANGE)) {
        return CTL_E_SETTINGS;
    }
    unsigned failed = 0; /* the code of the first joint constraint that fails */
#define FIRST_FAILED_(name, code, holds, why) \
    if (!failed && !(holds)) failed = code;
    CTL_SUP_CONSTRAINTS(FIRST_FAILED_)
#undef FIRST_FAILED_
    if (!failed) {
        return CTL_OK;
    }
    if (which) *which = failed;
    return CTL_E_CONSTRAINT;
}

void ctl_sup_settings_default(ctl_sup_settings_t *s)
{
    *s = k_default;
}

/* Init (zero = sizeof *sup: DISARMED, no reason, counters 0) or set (zero
 * = the offset of the state, which stays with the counters): the settings
 * and dt checked and copied, the step limits computed from them. */
static hal_status_t setup(ctl_supervisor_t *sup, const ctl_sup_settings_t *src, float dt, size_t zero)
{
    hal_status_t err = ctl_sup_settings_check(src, NULL);
    if (err == CTL_OK) {
        err = sup ? ctl_settings_load(sup, zero, src, sizeof sup->s, dt) : CTL_E_SETTINGS;
    }
    if (err != CTL_OK) {
        return err;
    }
    const ctl_sup_settings_t *s = &sup->s;
    /* steps needed for a condition lasting t seconds (rounded, at least 1) */
    for (unsigned i = 0; i < CTL_SUP_NUM_LIM; i++) {
        float t = 0.0f;
        if (k_lim_field[i]) {
            memcpy(&t, (const unsigned char *)s + k_lim_field[i], sizeof t);
        }
        uint32_t n = (uint32_t)(t / dt + 0.5f); /* t >= 0: rounded, no overflow */
        sup->lim[i] = n ? n : 1u;
    }
    sup->lim[CTL_SUP_LIM_DEADLINE] = s->deadline_miss_max;
    sup->k_lift = dt / (s->lift_lp_s + dt);
    sup->causes |= CTL_SUP_CAUSE_UNKNOWN; /* until the next step looks with these limits */
    return 0;
}

hal_status_t ctl_sup_init(ctl_supervisor_t *sup, const ctl_sup_settings_t *s, float dt)
{
    return setup(sup, s, dt, sizeof *sup);
}

hal_status_t ctl_sup_set(ctl_supervisor_t *sup, const ctl_sup_settings_t *s)
{
    /* settings and limits (lim, k_lift: all rewritten); state and counters
     * stay; nothing changes on an error */
    return sup ? setup(sup, s, sup->dt, offsetof(ctl_supervisor_t, state)) : CTL_E_SETTINGS;
}

void ctl_sup_force_fault(ctl_supervisor_t *sup, ctl_sup_reason_t reason)
{
    sup->state = CTL_SUP_FAULT;
    sup->reason = (uint32_t)reason;
    sup->arm_requested = 0;
}

void ctl_sup_force_stop(ctl_supervisor_t *sup, ctl_sup_reason_t reason)
{
    if (sup->state != CTL_SUP_FAULT) {
        sup->state = CTL_SUP_STOPPED;
        sup->reason = (uint32_t)reason;
    }
    sup->arm_requested = 0;
}

/* The lowest stop reason whose cause bit is set in c (bit 0, UNKNOWN, is
 * none; causes only ever hold bits below CTL_STOP_NUM_REASONS), 0 if none. */
static int first_cause(uint32_t c)
{
    c &= ~CTL_SUP_CAUSE_UNKNOWN;
    return c ? __builtin_ctz(c) : 0;
}

/* Why CLEAR is refused now (0: it is not): the stop reason itself while its
 * own cause is present or the causes are unknown, else the first cause. */
static int clear_refusal(const ctl_supervisor_t *sup)
{
    uint32_t c = sup->causes;
    if (sup->reason != CTL_STOP_SATURATION) {
        c &= ~CTL_SUP_CAUSE(CTL_STOP_SATURATION); /* the posture cause counts for saturation only */
    }
    if (c & (CTL_SUP_CAUSE(sup->reason) | CTL_SUP_CAUSE_UNKNOWN)) {
        return sup->reason != CTL_STOP_NONE ? (int)sup->reason : CTL_SUP_E_STATE;
    }
    return first_cause(c);
}

/* The causes ARMING waits for (the vehicle being stood up, the fusion
 * initialising, the first samples, a late tick); every other one refuses
 * ARM. */
#define ARM_WAITS \
    (CTL_SUP_CAUSE(CTL_STOP_TILT) | CTL_SUP_CAUSE(CTL_STOP_FUSION) | CTL_SUP_CAUSE(CTL_STOP_IMU_STALE) | \
     CTL_SUP_CAUSE(CTL_STOP_SATURATION) | CTL_SUP_CAUSE(CTL_STOP_DEADLINE) | CTL_SUP_CAUSE_UNKNOWN)

int ctl_sup_command(ctl_supervisor_t *sup, ctl_sup_cmd_t cmd)
{
    const uint32_t st = sup->state;
    int r = 0;
    switch (cmd) {
    case CTL_SUP_CMD_ARM:
        if (st != CTL_SUP_DISARMED) {
            r = CTL_SUP_E_STATE;
        } else {
            r = first_cause(sup->causes & ~ARM_WAITS);
            sup->arm_requested = r == 0;
        }
        break;
    case CTL_SUP_CMD_DISARM:
        if (st > CTL_SUP_BALANCING) {
            r = CTL_SUP_E_STATE; /* STOPPED, FAULT: CLEAR */
        } else if (st != CTL_SUP_DISARMED) {
            sup->state = CTL_SUP_DISARMED;
            sup->reason = CTL_STOP_DISARM;
        }
        sup->arm_requested = 0;
        break;
    case CTL_SUP_CMD_OPERATOR_STOP:
        ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
        break;
    case CTL_SUP_CMD_CLEAR_FAULT:
        if (st == CTL_SUP_ARMING || st == CTL_SUP_BALANCING) {
            r = CTL_SUP_E_STATE;
        } else {
            r = clear_refusal(sup);
            if (r == 0) {
                sup->state = CTL_SUP_DISARMED;
                sup->reason = CTL_STOP_NONE;
            }
        }
        break;
    default:
        r = CTL_SUP_E_STATE;
        break;
    }
    return r;
}

/* CTL_SUP_CAUSE(reason) when cond holds, else 0. */
#define BIT(reason, cond) ((cond) ? CTL_SUP_CAUSE(reason) : 0u)

/* The reasons whose counters count something other than their cause (see
 * CTL_SUP_LIM_*): sup_conditions finds those causes on their own. */
#define COUNTED_NOT_CAUSE (CTL_SUP_CAUSE(CTL_STOP_NONFINITE) | CTL_SUP_CAUSE(CTL_STOP_SATURATION))

/* The faults, each a counted condition, in the order they win when several
 * are due in one step: the hard faults (they also stop ARMING), then those
 * that only stop a running vehicle. */
static const uint8_t k_faults[] = {
    /* hard */
    CTL_STOP_NONFINITE,
    CTL_STOP_MOTOR_FAULT,
    CTL_STOP_DEADLINE,
    CTL_STOP_IMU_STALE,
    CTL_STOP_SUPPLY,
    CTL_STOP_WATCHDOG,
    /* a running vehicle only */
    CTL_STOP_TILT,
    CTL_STOP_FUSION,
    CTL_STOP_SATURATION,
    CTL_STOP_LIFT,
};
#define N_HARD_FAULTS 6u

/* One pass over this step's conditions, one bit per stop reason: the
 * vertical low-pass and the counters of k_faults updated, the causes
 * present stored (ctl_supervisor.h, Causes). Returns the first of the first
 * n_faults of k_faults that is due (its counter at its limit, or a
 * condition that stops at once), else CTL_STOP_NONE. */
static uint32_t sup_conditions(ctl_supervisor_t *sup, const ctl_sup_input_t *in, unsigned n_faults)
{
    const ctl_sup_settings_t *s = &sup->s;
    const uint32_t st = sup->state;
    const int est_finite = ctl_all_finite5(in->pitch, in->roll, in->pitch_rate, 0.0f, 0.0f);
    int supply_bad = 0, supply_nonfinite = 0;
    if (in->supply_present) {
        supply_nonfinite = !ctl_finite(in->supply_v);
        supply_bad = !supply_nonfinite && (in->supply_v < s->supply_min_v || in->supply_v > s->supply_max_v);
    }
    if (ctl_finite(in->vert_acc)) {
        sup->vert_lp += sup->k_lift * (in->vert_acc - sup->vert_lp);
    }
    const int hard_nonfinite = (in->estimate_nonfinite != 0) | (!est_finite) | supply_nonfinite;
    const int rolled = ctl_absf(in->roll) > s->tilt_roll_limit;
    /* what each counter counts (CTL_SUP_LIM_*) */
    const uint32_t counted =
        BIT(CTL_STOP_TILT, est_finite && (ctl_absf(in->pitch) > s->tilt_pitch_limit || rolled)) |
        BIT(CTL_STOP_FUSION, in->fusion_fault || !in->fusion_ready) | BIT(CTL_STOP_IMU_STALE, !in->sample_valid) |
        BIT(CTL_STOP_DEADLINE, in->missed_ticks > 0u) | BIT(CTL_STOP_MOTOR_FAULT, in->motor_fault) |
        BIT(CTL_STOP_SUPPLY, supply_bad) | BIT(CTL_STOP_WATCHDOG, in->watchdog_fault) |
        BIT(CTL_STOP_OPERATOR, in->stop_button) | BIT(CTL_STOP_NONFINITE, in->sample_nonfinite) |
        BIT(CTL_STOP_SATURATION, in->ctl_saturated && st == CTL_SUP_BALANCING) |
        BIT(CTL_STOP_LIFT, ctl_absf(sup->vert_lp) > s->lift_acc_th);
    /* a counter not held starts again; a missing sample holds the count of
     * non-finite ones, a valid one ends it */
    const uint32_t held = counted | BIT(CTL_STOP_NONFINITE, !in->sample_valid);
    /* due whatever their counters */
    const uint32_t at_once = BIT(CTL_STOP_NONFINITE, hard_nonfinite) |
                             BIT(CTL_STOP_DEADLINE, in->missed_ticks >= s->deadline_miss_max) |
                             BIT(CTL_STOP_FUSION, !in->fusion_ready);
    uint32_t fault = CTL_STOP_NONE;
    for (unsigned k = 0; k < sizeof k_faults; k++) { /* from the last: the first due is the one left */
        const unsigned i = sizeof k_faults - 1u - k;
        const unsigned r = k_faults[i];
        const uint32_t n = (held >> r) & 1u ? sup->n[r] + ((counted >> r) & 1u) : 0u;
        sup->n[r] = n;
        if ((n >= sup->lim[r] || ((at_once >> r) & 1u)) && i < n_faults) {
            fault = r;
        }
    }
    /* not evaluated while balancing (ARM and CLEAR do not apply): unknown
     * until a step in another state looks, so a CLEAR right after the step
     * that stopped is refused */
    uint32_t causes = CTL_SUP_CAUSE_UNKNOWN;
    if (st != CTL_SUP_BALANCING) {
        /* saturation's cause: not upright and still */
        const int posture = (!est_finite) | (ctl_absf(in->pitch) > s->arm_pitch_max) | rolled |
                            (ctl_absf(in->pitch_rate) > s->arm_rate_max);
        const int nonfinite = hard_nonfinite | (sup->n[CTL_STOP_NONFINITE] != 0u);
        causes =
            (counted & ~COUNTED_NOT_CAUSE) | BIT(CTL_STOP_NONFINITE, nonfinite) | BIT(CTL_STOP_SATURATION, posture);
    }
    sup->causes = causes;
    return fault;
}

int ctl_sup_step(ctl_supervisor_t *sup, const ctl_sup_input_t *in)
{
    const uint32_t st = sup->state;
    /* the faults that stop: DISARMED none, ARMING the hard ones, BALANCING all */
    const unsigned n_faults = st == CTL_SUP_ARMING      ? N_HARD_FAULTS
                              : st == CTL_SUP_BALANCING ? (unsigned)sizeof k_faults
                                                        : 0u;
    const uint32_t fault = sup_conditions(sup, in, n_faults);
    if (st > CTL_SUP_BALANCING) {
        return 0; /* STOPPED, FAULT are latched */
    }
    if (fault != CTL_STOP_NONE) {
        ctl_sup_force_fault(sup, (ctl_sup_reason_t)fault);
    } else if (in->stop_button) {
        ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
    } else if (st == CTL_SUP_DISARMED) {
        if (sup->arm_requested) {
            sup->arm_requested = 0;
            if ((sup->causes & ~ARM_WAITS) == 0u) {
                sup->state = CTL_SUP_ARMING;
                sup->reason = CTL_STOP_NONE;
                sup->n[CTL_SUP_LIM_ARM] = 0;
                sup->n[CTL_SUP_LIM_ARM_TIMEOUT] = 0;
                sup->n_arm_late = 0;
            }
        }
    } else if (st == CTL_SUP_ARMING) {
        /* every cause counts (ARM_WAITS included): fusion ready and not
         * faulted, a valid sample, upright and still, no fault line,
         * supply, lift or stop button; late ticks: at most
         * deadline_miss_max in the whole window (what BALANCING
         * tolerates in a row), else the window starts again */
        const uint32_t late = sup->n_arm_late + in->missed_ticks;
        const int ok = (sup->causes & ~CTL_SUP_CAUSE(CTL_STOP_DEADLINE)) == 0u && late <= sup->s.deadline_miss_max;
        const uint32_t n_arm = ok ? sup->n[CTL_SUP_LIM_ARM] + 1u : 0u;
        sup->n[CTL_SUP_LIM_ARM] = n_arm;
        sup->n_arm_late = ok ? late : 0u;
        if (n_arm >= sup->lim[CTL_SUP_LIM_ARM]) {
            sup->state = CTL_SUP_BALANCING; /* n[SAT] is 0: it only counts while BALANCING */
        } else if (++sup->n[CTL_SUP_LIM_ARM_TIMEOUT] >= sup->lim[CTL_SUP_LIM_ARM_TIMEOUT]) {
            sup->state = CTL_SUP_DISARMED; /* expired: a fresh ARM request is needed */
            sup->reason = CTL_STOP_ARM_TIMEOUT;
        }
    }
    return sup->state == CTL_SUP_BALANCING;
}

ctl_sup_state_t ctl_sup_state(const ctl_supervisor_t *sup)
{
    return (ctl_sup_state_t)sup->state;
}
ctl_sup_reason_t ctl_sup_reason(const ctl_supervisor_t *sup)
{
    return (ctl_sup_reason_t)sup->reason;
}

const char *ctl_sup_state_name(unsigned code)
{
    static const char *const names[] = {"DISARMED", "ARMING", "BALANCING", "STOPPED", "FAULT"};
    return code < 5u ? names[code] : "?";
}

const char *ctl_sup_reason_name(unsigned code)
{
    static const char *const names[CTL_STOP_NUM_REASONS] = {
        "none",     "tilt",      "fusion",     "imu_stale", "deadline", "motor_fault", "supply", "watchdog",
        "operator", "nonfinite", "saturation", "disarm",    "eof",      "lift",        "params", "arm_timeout"};
    return code < (unsigned)CTL_STOP_NUM_REASONS ? names[code] : "?";
}
