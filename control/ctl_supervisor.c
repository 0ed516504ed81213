/* ctl_supervisor.c — see ctl_supervisor.h. */
#include "ctl_supervisor.h"
#include "ctl_balance.h" /* ctl_finite */

#include <stddef.h>
#include <string.h>

static float absf(float x) { return x < 0.0f ? -x : x; }

static int ok_range(float x, float lo, float hi)
{
    return ctl_finite(x) && x >= lo && x <= hi;
}

/* Steps needed for a condition lasting t seconds (at least 1). */
static uint32_t steps_for(float t, float dt)
{
    float n = t / dt + 0.5f;
    return n < 1.0f ? 1u : (uint32_t)n;
}

static const ctl_sup_settings_t k_default = {
    .tilt_pitch_limit = 0.35f, /* 20 deg */
    .tilt_roll_limit = 0.52f,  /* 30 deg */
    .tilt_time_s = 0.10f,
    .arm_pitch_max = 0.087f,   /* 5 deg */
    .arm_rate_max = 0.20f,
    .arm_time_s = 0.50f,
    .stale_time_s = 0.020f,
    .fusion_time_s = 0.0f,     /* a fusion fault stops at once */
    .deadline_miss_max = 3u,
    .supply_min_v = 30.0f,
    .supply_max_v = 60.0f,
    .supply_time_s = 0.050f,
    .sat_time_s = 0.50f,
    .lift_acc_th = 2.0f,
    .lift_time_s = 0.15f,
    .lift_lp_s = 0.05f,
};

void ctl_sup_settings_default(ctl_sup_settings_t *s)
{
    *s = k_default;
}

#define R(f, lo, hi) {(uint8_t)offsetof(ctl_sup_settings_t, f), lo, hi}
static const ctl_range_t k_ranges[] = {
    R(tilt_pitch_limit, 0.05f, 1.2f), R(tilt_roll_limit, 0.05f, 1.2f), R(tilt_time_s, 0.0f, 2.0f),
    R(arm_pitch_max, 0.0f, 0.5f),     R(arm_rate_max, 0.0f, 2.0f),     R(arm_time_s, 0.0f, 5.0f),
    R(stale_time_s, 0.001f, 1.0f),    R(fusion_time_s, 0.0f, 1.0f),    R(supply_min_v, 0.0f, 1000.0f),
    R(supply_max_v, 0.0f, 1000.0f),   R(supply_time_s, 0.0f, 2.0f),    R(sat_time_s, 0.01f, 10.0f),
    R(lift_acc_th, 0.5f, 20.0f),      R(lift_time_s, 0.01f, 2.0f),     R(lift_lp_s, 0.0f, 1.0f),
};
#undef R

int ctl_sup_init(ctl_supervisor_t *sup, const ctl_sup_settings_t *s, float dt)
{
    if (!sup || !s || !ok_range(dt, 1.0f / 4000.0f, 1.0f / 20.0f) || s->deadline_miss_max < 1u ||
        s->deadline_miss_max > 1000u) {
        return -1;
    }
    if (!ctl_ranges_ok(s, k_ranges, (unsigned)(sizeof k_ranges / sizeof k_ranges[0]))) {
        return -1;
    }
    if (s->supply_max_v <= s->supply_min_v) {
        return -1;
    }
    sup->s = *s;
    sup->dt = dt;
    sup->state = CTL_SUP_DISARMED;
    sup->reason = CTL_STOP_NONE;
    sup->arm_requested = 0;
    sup->n_tilt = sup->n_arm = sup->n_stale = sup->n_bad = 0;
    sup->n_fusion = sup->n_supply = sup->n_sat = sup->n_late = sup->n_lift = 0;
    sup->lim_tilt = steps_for(s->tilt_time_s, dt);
    sup->lim_arm = steps_for(s->arm_time_s, dt);
    sup->lim_stale = steps_for(s->stale_time_s, dt);
    sup->lim_fusion = steps_for(s->fusion_time_s, dt);
    sup->lim_supply = steps_for(s->supply_time_s, dt);
    sup->lim_sat = steps_for(s->sat_time_s, dt);
    sup->lim_lift = steps_for(s->lift_time_s, dt);
    sup->k_lift = dt / (s->lift_lp_s + dt);
    sup->vert_lp = 0.0f;
    sup->fault_present = 0;
    return 0;
}

int ctl_sup_set(ctl_supervisor_t *sup, const ctl_sup_settings_t *s)
{
    ctl_supervisor_t tmp;
    if (!sup || ctl_sup_init(&tmp, s, sup->dt) != 0) {
        return -1;
    }
    sup->s = tmp.s;
    sup->lim_tilt = tmp.lim_tilt;
    sup->lim_arm = tmp.lim_arm;
    sup->lim_stale = tmp.lim_stale;
    sup->lim_fusion = tmp.lim_fusion;
    sup->lim_supply = tmp.lim_supply;
    sup->lim_sat = tmp.lim_sat;
    sup->lim_lift = tmp.lim_lift;
    sup->k_lift = tmp.k_lift;
    return 0;
}

void ctl_sup_force_fault(ctl_supervisor_t *sup, ctl_sup_reason_t reason)
{
    sup->state = CTL_SUP_FAULT;
    sup->reason = (uint8_t)reason;
    sup->arm_requested = 0;
}

void ctl_sup_force_stop(ctl_supervisor_t *sup, ctl_sup_reason_t reason)
{
    if (sup->state != CTL_SUP_FAULT) {
        sup->state = CTL_SUP_STOPPED;
        sup->reason = (uint8_t)reason;
    }
    sup->arm_requested = 0;
}

void ctl_sup_command(ctl_supervisor_t *sup, ctl_sup_cmd_t cmd)
{
    switch (cmd) {
    case CTL_SUP_CMD_ARM:
        if (sup->state == CTL_SUP_DISARMED) {
            sup->arm_requested = 1;
        }
        break;
    case CTL_SUP_CMD_DISARM:
        if (sup->state == CTL_SUP_ARMING || sup->state == CTL_SUP_BALANCING) {
            sup->state = CTL_SUP_DISARMED;
            sup->reason = CTL_STOP_DISARM;
        }
        sup->arm_requested = 0;
        break;
    case CTL_SUP_CMD_OPERATOR_STOP:
        ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
        break;
    case CTL_SUP_CMD_CLEAR_FAULT:
        if ((sup->state == CTL_SUP_FAULT || sup->state == CTL_SUP_STOPPED) && !sup->fault_present) {
            sup->state = CTL_SUP_DISARMED;
            sup->reason = CTL_STOP_NONE;
        }
        break;
    default:
        break;
    }
}

int ctl_sup_step(ctl_supervisor_t *sup, const ctl_sup_input_t *in)
{
    const ctl_sup_settings_t *s = &sup->s;
    uint8_t fault = CTL_STOP_NONE; /* hard fault detected this step */

    /* Counters of conditions that must persist. */
    int est_finite = ctl_finite(in->pitch) && ctl_finite(in->roll) && ctl_finite(in->pitch_rate);
    int tilted = est_finite && (absf(in->pitch) > s->tilt_pitch_limit || absf(in->roll) > s->tilt_roll_limit);
    sup->n_tilt = tilted ? sup->n_tilt + 1u : 0u;
    sup->n_stale = in->sample_valid ? 0u : sup->n_stale + 1u;
    if (in->sample_nonfinite) {
        sup->n_bad++;
    } else if (in->sample_valid) {
        sup->n_bad = 0;
    }
    sup->n_fusion = in->fusion_fault ? sup->n_fusion + 1u : 0u;
    sup->n_late = in->missed_ticks > 0u ? sup->n_late + 1u : 0u;
    int supply_bad = 0, supply_nonfinite = 0;
    if (in->supply_present) {
        if (!ctl_finite(in->supply_v)) {
            supply_nonfinite = 1;
        } else if (in->supply_v < s->supply_min_v || in->supply_v > s->supply_max_v) {
            supply_bad = 1;
        }
    }
    sup->n_supply = supply_bad ? sup->n_supply + 1u : 0u;
    sup->n_sat = (in->ctl_saturated && sup->state == CTL_SUP_BALANCING) ? sup->n_sat + 1u : 0u;
    if (ctl_finite(in->vert_acc)) {
        sup->vert_lp += sup->k_lift * (in->vert_acc - sup->vert_lp);
    }
    sup->n_lift = absf(sup->vert_lp) > s->lift_acc_th ? sup->n_lift + 1u : 0u;

    /* Hard faults, most specific first. */
    if (in->estimate_nonfinite || !est_finite || supply_nonfinite || sup->n_bad >= sup->lim_stale) {
        fault = CTL_STOP_NONFINITE;
    } else if (in->motor_fault) {
        fault = CTL_STOP_MOTOR_FAULT;
    } else if (in->missed_ticks >= s->deadline_miss_max || sup->n_late >= s->deadline_miss_max) {
        fault = CTL_STOP_DEADLINE;
    } else if (sup->n_stale >= sup->lim_stale) {
        fault = CTL_STOP_IMU_STALE;
    } else if (sup->n_supply >= sup->lim_supply) {
        fault = CTL_STOP_SUPPLY;
    }
    /* Conditions that only stop a running vehicle. */
    uint8_t run_fault = fault;
    if (run_fault == CTL_STOP_NONE) {
        if (sup->n_tilt >= sup->lim_tilt) {
            run_fault = CTL_STOP_TILT;
        } else if (sup->n_fusion >= sup->lim_fusion || !in->fusion_ready) {
            run_fault = CTL_STOP_FUSION;
        } else if (sup->n_sat >= sup->lim_sat) {
            run_fault = CTL_STOP_SATURATION;
        } else if (sup->n_lift >= sup->lim_lift) {
            run_fault = CTL_STOP_LIFT;
        }
    }
    sup->fault_present = (uint8_t)(fault != CTL_STOP_NONE || tilted || in->stop_button ||
                                   supply_bad || in->fusion_fault);

    switch (sup->state) {
    case CTL_SUP_DISARMED:
        if (in->stop_button) {
            ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
        } else if (sup->arm_requested) {
            sup->arm_requested = 0;
            if (fault == CTL_STOP_NONE) {
                sup->state = CTL_SUP_ARMING;
                sup->reason = CTL_STOP_NONE;
                sup->n_arm = 0;
            }
        }
        break;
    case CTL_SUP_ARMING:
        if (fault != CTL_STOP_NONE) {
            ctl_sup_force_fault(sup, (ctl_sup_reason_t)fault);
        } else if (in->stop_button) {
            ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
        } else {
            int ready = in->fusion_ready && !in->fusion_fault && in->sample_valid &&
                        absf(in->pitch) <= s->arm_pitch_max && absf(in->roll) <= s->tilt_roll_limit &&
                        absf(in->pitch_rate) <= s->arm_rate_max;
            sup->n_arm = ready ? sup->n_arm + 1u : 0u;
            if (sup->n_arm >= sup->lim_arm) {
                sup->state = CTL_SUP_BALANCING;
                sup->n_sat = 0;
            }
        }
        break;
    case CTL_SUP_BALANCING:
        if (run_fault != CTL_STOP_NONE) {
            ctl_sup_force_fault(sup, (ctl_sup_reason_t)run_fault);
        } else if (in->stop_button) {
            ctl_sup_force_stop(sup, CTL_STOP_OPERATOR);
        }
        break;
    default: /* STOPPED, FAULT: latched */
        break;
    }
    return sup->state == CTL_SUP_BALANCING;
}

ctl_sup_state_t ctl_sup_state(const ctl_supervisor_t *sup) { return (ctl_sup_state_t)sup->state; }
ctl_sup_reason_t ctl_sup_reason(const ctl_supervisor_t *sup) { return (ctl_sup_reason_t)sup->reason; }

const char *ctl_sup_state_name(unsigned code)
{
    static const char *const names[] = {"DISARMED", "ARMING", "BALANCING", "STOPPED", "FAULT"};
    return code < 5u ? names[code] : "?";
}

const char *ctl_sup_reason_name(unsigned code)
{
    static const char *const names[CTL_STOP_NUM_REASONS] = {
        "none", "tilt", "fusion", "imu_stale", "deadline", "motor_fault", "supply",
        "watchdog", "operator", "nonfinite", "saturation", "disarm", "eof", "lift"};
    return code < (unsigned)CTL_STOP_NUM_REASONS ? names[code] : "?";
}
