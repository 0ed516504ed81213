/* SPDX-License-Identifier: Apache-2.0 */
/*
 * ctl_supervisor.h — the safety state machine around the balance law.
 *
 *   DISARMED --ARM request--> ARMING --preconditions held arm_time_s--> BALANCING
 *   ARMING --not armed within arm_timeout_s--> DISARMED (reason arm_timeout)
 *   any state --fault--> FAULT (latched)      --operator stop--> STOPPED
 *   ARMING/BALANCING --disarm--> DISARMED (reason disarm)
 *   FAULT/STOPPED --CLEAR_FAULT, only when no cause is present--> DISARMED
 *
 * Motors may be enabled only in BALANCING (ctl_sup_step() returns 1). A stop
 * takes effect in the step it is detected: ctl_sup_step() returns 0 in that
 * same call. It never re-arms by itself: leaving FAULT/STOPPED needs
 * CLEAR_FAULT and then a new ARM request, and an ARMING that expires needs a
 * new ARM request.
 *
 * Causes. Every step that does not begin in BALANCING sets one bit per
 * stop reason whose cause is present now (ctl_supervisor_t.causes,
 * CTL_SUP_CAUSE(reason)):
 *   tilt        |pitch| > tilt_pitch_limit or |roll| > tilt_roll_limit
 *   fusion      not initialised, FAULT/STUCK/re-initialising
 *   imu_stale   no valid sample this step
 *   deadline    a missed tick this step
 *   motor_fault the driver fault line, or a motor/GPIO call failed (input)
 *   supply      supply reading outside [supply_min_v, supply_max_v]
 *   watchdog    the watchdog is not running (input watchdog_fault)
 *   operator    the stop button is pressed
 *   nonfinite   NaN/inf in the sample, the estimate or the supply reading, or
 *               a run of non-finite samples not yet ended by a good one
 *   lift        |low-passed vertical acceleration| > lift_acc_th
 *   saturation  the vehicle is not upright and still (|pitch| >
 *               arm_pitch_max, |roll| > tilt_roll_limit or |pitch rate| >
 *               arm_rate_max): saturation means the law could not hold it,
 *               so its cause is gone only once it stands upright and still
 *   disarm, eof, arm_timeout: events with no lasting cause of their own (the
 *               firmware refuses CLEAR after eof itself: the source is gone)
 * After ctl_sup_init and every ctl_sup_set the causes are unknown until the
 * next step (CTL_SUP_CAUSE_UNKNOWN): CLEAR is refused then, so no
 * re-initialisation or settings change can hide a present cause. A step
 * that begins in BALANCING does not evaluate them (it would cost every
 * balancing step; nothing reads them there) and leaves them unknown: a
 * CLEAR is answered from the first step after a stop.
 *
 * Commands (ctl_sup_command) answer at once: 0 when done (or, for ARM,
 * pending for the next step), else why not: a stop reason whose cause is
 * present, or CTL_SUP_E_STATE when the command does not apply in this state.
 *   ARM      DISARMED only; refused while a blocking cause (every cause but
 *            tilt, fusion, imu_stale, deadline and saturation, which ARMING
 *            waits for) is present.
 *   DISARM   ARMING/BALANCING -> DISARMED; in DISARMED it drops a pending
 *            ARM; refused in STOPPED/FAULT (use CLEAR).
 *   STOP     always (operator stop: STOPPED, or FAULT stays FAULT).
 *   CLEAR    DISARMED/STOPPED/FAULT -> DISARMED, reason none, refused while
 *            any cause is present (saturation's posture cause counts only
 *            when the stop reason is saturation) or the causes are unknown;
 *            the answer names the stop reason itself when its own cause is
 *            present, else the first present cause.
 *
 * Pick-up: with no wheel-speed feedback, wheels in the air are detected
 * from the lift itself: the low-passed earth-vertical acceleration beyond
 * lift_acc_th for lift_time_s (a carried, tilted vehicle also trips TILT).
 *
 * Arming preconditions (all, continuously for arm_time_s, within
 * arm_timeout_s of the request): no cause at all present (see Causes: fusion
 * initialised and not faulted, a valid sample, upright and still, supply in
 * range, no lift, driver fault line and stop button released, watchdog
 * running, everything finite), and at most deadline_miss_max missed ticks
 * in the whole window (what BALANCING tolerates in a row). A hard fault
 * while ARMING latches FAULT as in BALANCING.
 *
 * arm_timeout_s (default 5 s): long enough for the start-up still period
 * (fusion init_time_s 0.5 s, or its init_timeout_s 3 s fallback) plus
 * arm_time_s, and for a person to stand the vehicle up and hold it; short
 * enough that a vehicle left lying after an ARM does not start by itself
 * when somebody stands it up later (issue 11: 120 s after the request).
 *
 * The numeric codes below are carried by telemetry: never renumber them.
 * Units: rad, rad/s, s, V.
 */
#ifndef UPRIGHT_CTL_SUPERVISOR_H
#define UPRIGHT_CTL_SUPERVISOR_H

#include <stdint.h>

#include "ctl_settings.h"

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
    CTL_STOP_TILT = 1,         /* |pitch| or |roll| beyond limit for tilt_time_s */
    CTL_STOP_FUSION = 2,       /* fusion fault / re-initialising / stuck sensor while armed */
    CTL_STOP_IMU_STALE = 3,    /* no valid IMU sample for stale_time_s */
    CTL_STOP_DEADLINE = 4,     /* missed ticks beyond deadline_miss_max */
    CTL_STOP_MOTOR_FAULT = 5,  /* motor-driver fault line, or a motor/GPIO call failed */
    CTL_STOP_SUPPLY = 6,       /* supply voltage outside [supply_min_v, supply_max_v] for supply_time_s */
    CTL_STOP_WATCHDOG = 7,     /* the last reset was caused by the watchdog */
    CTL_STOP_OPERATOR = 8,     /* stop button or operator stop command */
    CTL_STOP_NONFINITE = 9,    /* NaN/inf in an estimate, a command, a supply reading or IMU samples */
    CTL_STOP_SATURATION = 10,  /* balance torque saturated for sat_time_s (cannot hold; lifted) */
    CTL_STOP_DISARM = 11,      /* disarm command */
    CTL_STOP_EOF = 12,         /* recorded IMU source ended */
    CTL_STOP_LIFT = 13,        /* vertical acceleration beyond lift_acc_th for lift_time_s: picked up */
    CTL_STOP_PARAMS = 14,      /* the stored parameters failed validation (firmware/app/fw_store.h) */
    CTL_STOP_ARM_TIMEOUT = 15, /* ARMING did not arm within arm_timeout_s (back to DISARMED) */
    CTL_STOP_NUM_REASONS = 16
} ctl_sup_reason_t;

/* ctl_supervisor_t.causes: one bit per reason whose cause is present. */
#define CTL_SUP_CAUSE(reason) (1u << (unsigned)(reason))
#define CTL_SUP_CAUSE_UNKNOWN CTL_SUP_CAUSE(CTL_STOP_NONE) /* no step since init/set */
/* ctl_sup_command answer: the command does not apply in this state. */
#define CTL_SUP_E_STATE       255

typedef enum ctl_sup_cmd {
    CTL_SUP_CMD_ARM = 1,
    CTL_SUP_CMD_DISARM = 2,
    CTL_SUP_CMD_OPERATOR_STOP = 3,
    CTL_SUP_CMD_CLEAR_FAULT = 4
} ctl_sup_cmd_t;

/* The settings (ctl_settings.h says what each column means). Ids
 * 200..299, all DISARMED in the firmware (fw_params.h): safety limits,
 * arming limits and timing never change while the motors may run.
 *
 * Tighter than "any value the code can run":
 *   stale_time_s, fusion_time_s <= 0.05 s. While the IMU is frozen or the
 *     fusion faulted the motors act on an estimate that no longer follows
 *     the vehicle: open loop. The upright vehicle diverges as e^(sqrt(a) t)
 *     (ctl_balance.h: sqrt(a) = 4.95 rad/s with the default vehicle), so a
 *     disturbance grows by 1.28x in 50 ms, but by 143x in 1 s (issue 11:
 *     stale_time_s = 1 drove the motors 1.2 s on a frozen IMU). 50 ms also
 *     keeps the tilt added by a 0.2 rad/s drift at 0.01 rad.
 *   arm_pitch_max <= 0.2 rad (11 deg), arm_rate_max <= 0.5 rad/s,
 *     arm_time_s >= 0.1 s: arming means "held upright and still"; 0.5 rad
 *     arms a vehicle lying at 29 deg, and arm_time_s = 0 arms in one sample
 *     while it swings through upright. */
#define CTL_SUP_SETTINGS(X) \
    X(tilt_pitch_limit, F32, "rad", 0.35f, 0.05f, 1.2f, 200, DISARMED, \
      "|pitch| beyond this for tilt_time_s stops (TILT)") \
    X(tilt_roll_limit, F32, "rad", 0.52f, 0.05f, 1.2f, 201, DISARMED, \
      "|roll| beyond this for tilt_time_s stops; arming needs less") \
    X(tilt_time_s, F32, "s", 0.1f, 0.0f, 2.0f, 202, DISARMED, "persistence of a tilt before the stop") \
    X(arm_pitch_max, F32, "rad", 0.087f, 0.0f, 0.2f, 203, DISARMED, "arming needs |pitch| <= this") \
    X(arm_rate_max, F32, "rad/s", 0.2f, 0.0f, 0.5f, 204, DISARMED, "arming needs |pitch rate| <= this") \
    X(arm_time_s, F32, "s", 0.5f, 0.1f, 5.0f, 205, DISARMED, "the arming conditions hold this long") \
    X(stale_time_s, F32, "s", 0.02f, 0.001f, 0.05f, 206, DISARMED, "no valid IMU sample this long stops (IMU_STALE)") \
    X(fusion_time_s, F32, "s", 0.0f, 0.0f, 0.05f, 207, DISARMED, \
      "a fusion fault persisting this long stops (0: at once)") \
    X(deadline_miss_max, U32, "ticks", 3u, 1.0f, 1000.0f, 208, DISARMED, \
      "missed ticks in one wait, or late steps in a row, that stop") \
    X(supply_min_v, F32, "V", 30.0f, 0.0f, 1000.0f, 209, DISARMED, "supply below this for supply_time_s stops") \
    X(supply_max_v, F32, "V", 60.0f, 0.0f, 1000.0f, 210, DISARMED, "supply above this for supply_time_s stops") \
    X(supply_time_s, F32, "s", 0.05f, 0.0f, 2.0f, 211, DISARMED, "persistence of a supply fault") \
    X(sat_time_s, F32, "s", 0.5f, 0.01f, 10.0f, 212, DISARMED, "balance torque saturated this long stops") \
    X(lift_acc_th, F32, "m/s^2", 2.0f, 0.5f, 20.0f, 213, DISARMED, "|low-passed vertical acceleration| limit (lift)") \
    X(lift_time_s, F32, "s", 0.15f, 0.01f, 2.0f, 214, DISARMED, "persistence of a lift before the stop") \
    X(lift_lp_s, F32, "s", 0.05f, 0.0f, 1.0f, 215, DISARMED, "low-pass time constant of the vertical acceleration") \
    X(arm_timeout_s, F32, "s", 5.0f, 1.0f, 10.0f, 216, DISARMED, \
      "ARMING gives up after this long (DISARMED, arm_timeout)")

/* Joint constraints, checked by ctl_sup_init/_set after the ranges:
 * C(name, code, holds, why); code: the firmware reports a failure as
 * ParamStatus 16 + code (fw_params.h; sup: 40..59, stable). */
#define CTL_SUP_CONSTRAINTS(C) \
    C(supply_window, 40, s->supply_min_v < s->supply_max_v, "an empty supply window stops on every reading") \
    C(arm_inside_tilt, 41, s->arm_pitch_max < s->tilt_pitch_limit, \
      "arming at a pitch the tilt check stops at would start the motors into a stop, or balance beyond the limit") \
    C(arm_timeout_after_arm_time, 42, s->arm_timeout_s >= s->arm_time_s, \
      "an ARMING that expires before the arming conditions can have held never arms")

typedef struct ctl_sup_settings {
    CTL_SUP_SETTINGS(CTL_SETTING_FIELD)
} ctl_sup_settings_t;

/* What the firmware observed this step. */
typedef struct ctl_sup_input {
    uint8_t fusion_ready;          /* fusion initialised */
    uint8_t fusion_fault;          /* FAULT / STUCK / re-initialising */
    uint8_t sample_valid;          /* a new, finite sample was used this step */
    uint8_t sample_nonfinite;      /* the new sample held NaN/inf */
    uint8_t motor_fault;           /* driver fault line asserted or a motor/GPIO call failed */
    uint8_t stop_button;           /* operator stop line asserted */
    uint8_t supply_present;        /* supply_v holds a reading */
    uint8_t ctl_saturated;         /* balance output saturated */
    uint8_t estimate_nonfinite;    /* NaN/inf in the pitch/rate estimate or the command */
    uint8_t watchdog_fault;        /* the watchdog is not running (it failed to start) */
    uint32_t missed_ticks;         /* from wait_tick */
    float vert_acc;                /* earth-vertical specific force minus g at the IMU [m/s^2] (0 if unknown) */
    float pitch, roll, pitch_rate; /* rad, rad/s */
    float supply_v;                /* V */
} ctl_sup_input_t;

/* The persistence counters and their limits, one slot per stop reason
 * (ctl_supervisor_t.n, .lim): n[r] counts the steps in a row that the
 * condition of reason r held, and r stops once n[r] >= lim[r] (some stop at
 * once besides, as noted). The condition is r's cause (see Causes), except
 * for nonfinite (non-finite samples: a valid sample ends the run, a missing
 * one does not), saturation (saturated steps in BALANCING) and arm_timeout
 * (steps in ARMING). Slot 0 (no reason) is the arming window: steps the
 * arming preconditions held. The slots of operator, disarm, eof and params
 * count nothing. */
enum {
    CTL_SUP_LIM_ARM = CTL_STOP_NONE,                /* arm_time_s */
    CTL_SUP_LIM_TILT = CTL_STOP_TILT,               /* tilt_time_s */
    CTL_SUP_LIM_FUSION = CTL_STOP_FUSION,           /* fusion_time_s; not initialised: at once */
    CTL_SUP_LIM_STALE = CTL_STOP_IMU_STALE,         /* stale_time_s */
    CTL_SUP_LIM_DEADLINE = CTL_STOP_DEADLINE,       /* deadline_miss_max; as many missed in one wait: at once */
    CTL_SUP_LIM_SUPPLY = CTL_STOP_SUPPLY,           /* supply_time_s */
    CTL_SUP_LIM_NONFINITE = CTL_STOP_NONFINITE,     /* stale_time_s; in the estimate or supply: at once */
    CTL_SUP_LIM_SAT = CTL_STOP_SATURATION,          /* sat_time_s */
    CTL_SUP_LIM_LIFT = CTL_STOP_LIFT,               /* lift_time_s */
    CTL_SUP_LIM_ARM_TIMEOUT = CTL_STOP_ARM_TIMEOUT, /* arm_timeout_s */
    CTL_SUP_NUM_LIM = CTL_STOP_NUM_REASONS          /* the other slots: 1 (motor_fault, watchdog: at once) */
};

typedef struct ctl_supervisor {
    ctl_sup_settings_t s;
    float dt;
    /* State (state .. n, and vert_lp): zeroed by ctl_sup_init, kept by
     * ctl_sup_set. */
    uint32_t state, reason; /* ctl_sup_state_t, ctl_sup_reason_t */
    uint32_t arm_requested;
    uint32_t causes;             /* CTL_SUP_CAUSE bits present in the last step (UNKNOWN before one) */
    uint32_t n_arm_late;         /* ticks missed within the arming window (0 when it starts) */
    uint32_t n[CTL_SUP_NUM_LIM]; /* persistence counters, steps (CTL_SUP_LIM_*) */
    /* Derived from the settings (recomputed by ctl_sup_set). */
    uint32_t lim[CTL_SUP_NUM_LIM]; /* steps a condition must last, >= 1 */
    float k_lift;                  /* coefficient of the vertical-acceleration low-pass */
    float vert_lp;                 /* state: low-passed vertical acceleration, m/s^2 */
} ctl_supervisor_t;

void ctl_sup_settings_default(ctl_sup_settings_t *s);
/* The settings' range and joint check of ctl_sup_init: CTL_OK;
 * CTL_E_SETTINGS for a setting out of its range or not finite, or s NULL;
 * CTL_E_CONSTRAINT when a joint constraint fails (then *which, when not
 * NULL, is its code in CTL_SUP_CONSTRAINTS). */
hal_status_t ctl_sup_settings_check(const ctl_sup_settings_t *s, unsigned *which);
/* CTL_OK; CTL_E_SETTINGS for a bad setting or dt or a NULL pointer;
 * CTL_E_CONSTRAINT for a failed joint constraint (ctl_balance.h's codes).
 * Starts DISARMED, causes unknown. Call it once at start-up: it forgets
 * everything (ctl_sup_set changes settings and keeps the memory). */
hal_status_t ctl_sup_init(ctl_supervisor_t *sup, const ctl_sup_settings_t *s, float dt);
/* Change settings while running, keeping state, reason and counters (the
 * new limits apply from the next step; causes unknown until then): 0, or
 * the error of ctl_sup_init (then nothing changes). */
hal_status_t ctl_sup_set(ctl_supervisor_t *sup, const ctl_sup_settings_t *s);
/* Start latched in FAULT with a reason (e.g. CTL_STOP_WATCHDOG at boot). */
void ctl_sup_force_fault(ctl_supervisor_t *sup, ctl_sup_reason_t reason);
/* Orderly stop (STOPPED) with a reason, from any running state. */
void ctl_sup_force_stop(ctl_supervisor_t *sup, ctl_sup_reason_t reason);
/* 0 when done, else a ctl_sup_reason_t whose cause is present, or
 * CTL_SUP_E_STATE (see Commands above). */
int ctl_sup_command(ctl_supervisor_t *sup, ctl_sup_cmd_t cmd);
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
