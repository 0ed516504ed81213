/*
 * ctl_supervisor.h — the safety state machine around the balance law.
 *
 *   DISARMED --ARM request--> ARMING --preconditions held arm_time_s--> BALANCING
 *   any state --fault--> FAULT (latched)      --operator stop/disarm--> STOPPED
 *   FAULT/STOPPED --CLEAR_FAULT, only when no fault condition is present--> DISARMED
 *
 * Motors may be enabled only in BALANCING (ctl_sup_step() returns 1). A stop
 * takes effect in the step it is detected: ctl_sup_step() returns 0 in that
 * same call. It never re-arms by itself: leaving FAULT/STOPPED needs
 * CLEAR_FAULT and then a new ARM request.
 *
 * Pick-up: with no wheel-speed feedback, wheels in the air are detected
 * from the lift itself: the low-passed earth-vertical acceleration beyond
 * lift_acc_th for lift_time_s (a carried, tilted vehicle also trips TILT).
 *
 * Arming preconditions (all, continuously for arm_time_s): fusion initialised
 * and not faulted, |pitch| <= arm_pitch_max, |roll| <= tilt_roll_limit,
 * |pitch rate| <= arm_rate_max, and no fault condition present.
 *
 * The numeric codes below are carried by telemetry: never renumber them.
 * Units: rad, rad/s, s, V.
 */
#ifndef UPRIGHT_CTL_SUPERVISOR_H
#define UPRIGHT_CTL_SUPERVISOR_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ctl_sup_state {
    CTL_SUP_DISARMED = 0,
    CTL_SUP_ARMING = 1,
    CTL_SUP_BALANCING = 2,
    CTL_SUP_STOPPED = 3, /* orderly stop: operator stop, disarm, source ended */
    CTL_SUP_FAULT = 4    /* latched fault */
} ctl_sup_state_t;

typedef enum ctl_sup_reason {
    CTL_STOP_NONE = 0,
    CTL_STOP_TILT = 1,        /* |pitch| or |roll| beyond limit for tilt_time_s */
    CTL_STOP_FUSION = 2,      /* fusion fault / re-initialising / stuck sensor while armed */
    CTL_STOP_IMU_STALE = 3,   /* no valid IMU sample for stale_time_s */
    CTL_STOP_DEADLINE = 4,    /* missed ticks beyond deadline_miss_max */
    CTL_STOP_MOTOR_FAULT = 5, /* motor-driver fault line, or a motor/GPIO call failed */
    CTL_STOP_SUPPLY = 6,      /* supply voltage outside [supply_min_v, supply_max_v] for supply_time_s */
    CTL_STOP_WATCHDOG = 7,    /* the last reset was caused by the watchdog */
    CTL_STOP_OPERATOR = 8,    /* stop button or operator stop command */
    CTL_STOP_NONFINITE = 9,   /* NaN/inf in an estimate, a command, a supply reading or IMU samples */
    CTL_STOP_SATURATION = 10, /* balance torque saturated for sat_time_s (cannot hold; lifted) */
    CTL_STOP_DISARM = 11,     /* disarm command */
    CTL_STOP_EOF = 12,        /* recorded IMU source ended */
    CTL_STOP_LIFT = 13,       /* vertical acceleration beyond lift_acc_th for lift_time_s: picked up */
    CTL_STOP_NUM_REASONS = 14
} ctl_sup_reason_t;

typedef enum ctl_sup_cmd {
    CTL_SUP_CMD_ARM = 1,
    CTL_SUP_CMD_DISARM = 2,
    CTL_SUP_CMD_OPERATOR_STOP = 3,
    CTL_SUP_CMD_CLEAR_FAULT = 4
} ctl_sup_cmd_t;

typedef struct ctl_sup_settings {
    float tilt_pitch_limit;  /* rad, 0.05..1.2 */
    float tilt_roll_limit;   /* rad, 0.05..1.2 */
    float tilt_time_s;       /* s, 0..2 */
    float arm_pitch_max;     /* rad, 0..0.5 */
    float arm_rate_max;      /* rad/s, 0..2 */
    float arm_time_s;        /* s, 0..5 */
    float stale_time_s;      /* s, 0.001..1 */
    float fusion_time_s;     /* s, fusion fault persisting this long stops, 0..1 */
    uint32_t deadline_miss_max; /* missed ticks in one wait, or consecutive late steps, 1..1000 */
    float supply_min_v;      /* V, 0..1000 */
    float supply_max_v;      /* V, > supply_min_v */
    float supply_time_s;     /* s, 0..2 */
    float sat_time_s;        /* s, 0.01..10 */
    float lift_acc_th;       /* m/s^2, |low-passed vertical acceleration| limit, 0.5..20 */
    float lift_time_s;       /* s, 0.01..2 */
    float lift_lp_s;         /* s, low-pass time constant of the vertical acceleration, 0..1 */
} ctl_sup_settings_t;

/* What the firmware observed this step. */
typedef struct ctl_sup_input {
    uint8_t fusion_ready;    /* fusion initialised */
    uint8_t fusion_fault;    /* FAULT / STUCK / re-initialising */
    uint8_t sample_valid;    /* a new, finite sample was used this step */
    uint8_t sample_nonfinite;/* the new sample held NaN/inf */
    uint8_t motor_fault;     /* driver fault line asserted or a motor/GPIO call failed */
    uint8_t stop_button;     /* operator stop line asserted */
    uint8_t supply_present;  /* supply_v holds a reading */
    uint8_t ctl_saturated;   /* balance output saturated */
    uint8_t estimate_nonfinite; /* NaN/inf in the pitch/rate estimate or the command */
    uint32_t missed_ticks;   /* from wait_tick */
    float vert_acc;          /* earth-vertical specific force minus g at the IMU [m/s^2] (0 if unknown) */
    float pitch, roll, pitch_rate; /* rad, rad/s */
    float supply_v;          /* V */
} ctl_sup_input_t;

/* Persistence limits in steps (from the *_time_s settings, in field order). */
enum {
    CTL_SUP_LIM_TILT,   /* tilt_time_s */
    CTL_SUP_LIM_ARM,    /* arm_time_s */
    CTL_SUP_LIM_STALE,  /* stale_time_s */
    CTL_SUP_LIM_FUSION, /* fusion_time_s */
    CTL_SUP_LIM_SUPPLY, /* supply_time_s */
    CTL_SUP_LIM_SAT,    /* sat_time_s */
    CTL_SUP_LIM_LIFT,   /* lift_time_s */
    CTL_SUP_NUM_LIM
};

typedef struct ctl_supervisor {
    ctl_sup_settings_t s;
    float dt;
    /* State (state .. n_lift, and vert_lp): zeroed by ctl_sup_init, kept by
     * ctl_sup_set. Integer words within 124 bytes of the object's start:
     * 2-byte loads and stores on Thumb-2 (floats load with 4-byte
     * instructions at any offset, so vert_lp comes last). */
    uint32_t state, reason;        /* ctl_sup_state_t, ctl_sup_reason_t */
    uint32_t arm_requested;
    uint32_t fault_present;        /* a fault condition was present in the last step */
    uint32_t n_tilt, n_arm, n_stale, n_bad, n_fusion, n_supply, n_sat, n_late, n_lift; /* persistence counters */
    /* Derived from the settings (recomputed by ctl_sup_set). */
    uint32_t lim[CTL_SUP_NUM_LIM]; /* steps a condition must last, >= 1 */
    float k_lift;                  /* coefficient of the vertical-acceleration low-pass */
    float vert_lp;                 /* state: low-passed vertical acceleration, m/s^2 */
} ctl_supervisor_t;

void ctl_sup_settings_default(ctl_sup_settings_t *s);
/* 0, or -1 for a bad setting or dt. Starts DISARMED. */
int ctl_sup_init(ctl_supervisor_t *sup, const ctl_sup_settings_t *s, float dt);
/* Change settings while running, keeping state and counters: 0 or -1. */
int ctl_sup_set(ctl_supervisor_t *sup, const ctl_sup_settings_t *s);
/* Start latched in FAULT with a reason (e.g. CTL_STOP_WATCHDOG at boot). */
void ctl_sup_force_fault(ctl_supervisor_t *sup, ctl_sup_reason_t reason);
/* Orderly stop (STOPPED) with a reason, from any running state. */
void ctl_sup_force_stop(ctl_supervisor_t *sup, ctl_sup_reason_t reason);
void ctl_sup_command(ctl_supervisor_t *sup, ctl_sup_cmd_t cmd);
/* One step. Returns 1 when the motors may be driven this step, else 0. */
int ctl_sup_step(ctl_supervisor_t *sup, const ctl_sup_input_t *in);
ctl_sup_state_t ctl_sup_state(const ctl_supervisor_t *sup);
ctl_sup_reason_t ctl_sup_reason(const ctl_supervisor_t *sup);
const char *ctl_sup_state_name(unsigned code);
const char *ctl_sup_reason_name(unsigned code);

#ifdef __cplusplus
}
#endif
#endif
