/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_params.h — the firmware's parameter table and its change policy.
 *
 * The table is generated from the modules' settings lists: FW_SYS_SETTINGS
 * (fw_app.h, "sys.", ids 1..99), CTL_BALANCE_SETTINGS (ctl_balance.h,
 * "ctl.", 100..199), CTL_SUP_SETTINGS (ctl_supervisor.h, "sup.", 200..299),
 * FUSION_SETTINGS (fusion.h, "fusion.", 300..399) and FUSION_CAL_SETTINGS
 * (fusion_cal.h, the IMU calibration, "cal.", 400..499). One row per
 * scalar: a 3-vector is three rows name_x/_y/_z, a 3x3 matrix nine rows
 * name_00.._22, element (r, c) at id + 3r + c. A row has a numeric id (stable: the
 * CAN parameter protocol and the stored parameters use it), name, SI unit,
 * range [min, max] (both ends included), where the value lives in
 * fw_config_t, its type and its change class. Values are float on the
 * wire; an integer parameter takes whole numbers only.
 *
 * Change classes (the policy, enforced by fw_param_set in this one place):
 *   LIVE      may change at any time, also while ARMING/BALANCING: the
 *             balance gains (kp, kd only inside the stable region of
 *             ctl_balance.h) and the set-point limits.
 *   DISARMED  only while the motors are off and cannot start by themselves:
 *             supervisor state DISARMED, STOPPED or FAULT (never ARMING or
 *             BALANCING). Safety limits, arming limits, timing, output
 *             limits, the vehicle model, the estimators, the fusion and the
 *             calibration (a fusion or calibration change re-initialises
 *             the filter).
 *   BOOT      only at start-up, into a fw_config_t before fw_app_init (the
 *             stored parameters, a parameter file, a main's options):
 *             sys.rate_hz, the watchdog, the mounting, the required
 *             interfaces. Never writable over CAN.
 *   A change never rebuilds the supervisor: its state, stop reason and
 *   counters stay (ctl_sup_set).
 *
 * Joint constraints: every change, and fw_app_init, checks the whole
 * configuration (fw_config_check): the ranges, each module's constraints
 * (FUSION_CONSTRAINTS, FUSION_CAL_CONSTRAINTS, CTL_BALANCE_CONSTRAINTS,
 * CTL_SUP_CONSTRAINTS), the
 * stable region of the balance gains and the constraints across modules
 * (FW_CONSTRAINTS below). A refused change changes nothing and says why
 * (fw_param_status_t, which is UPR_ParamResp.ParamStatus on the wire).
 */
#ifndef UPRIGHT_FW_PARAMS_H
#define UPRIGHT_FW_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum fw_param_type {
    FW_PARAM_F32 = 0,
    FW_PARAM_U32 = 1,
    FW_PARAM_U8 = 2
} fw_param_type_t;

typedef enum fw_param_class {
    FW_PARAM_LIVE = 0,
    FW_PARAM_DISARMED = 1,
    FW_PARAM_BOOT = 2
} fw_param_class_t;

/* Why a change was refused: X(name, code, DBC label). The codes are
 * UPR_ParamResp.ParamStatus (tools/upright.dbc): never renumber them.
 * FW_PARAM_E_JOINT + k: joint constraint k (fw_param_constraint_name). */
#define FW_PARAM_STATUSES(X) \
    X(FW_PARAM_OK, 0, "Ok") \
    X(FW_PARAM_E_UNKNOWN, 1, "UnknownParam") \
    X(FW_PARAM_E_RANGE, 2, "OutOfRange") \
    X(FW_PARAM_E_MALFORMED, 3, "Malformed") \
    X(FW_PARAM_E_FAILED, 4, "Failed") \
    X(FW_PARAM_E_RUNNING, 5, "NotWhileBalancing") \
    X(FW_PARAM_E_BOOT, 6, "BootOnly") \
    X(FW_PARAM_E_UNSTABLE, 7, "UnstableGains") \
    X(FW_PARAM_E_JOINT, 16, "Joint")
/* NOLINTNEXTLINE(bugprone-macro-parentheses): name is the enumerator being declared */
#define FW_PARAM_STATUS_ENUM_(name, code, label) name = code,
typedef enum fw_param_status {
    FW_PARAM_STATUSES(FW_PARAM_STATUS_ENUM_)
} fw_param_status_t;
/*   UNKNOWN    no parameter has this id
 *   RANGE      not finite, outside [min, max], or not a whole number for an
 *              integer parameter
 *   MALFORMED  not a float (the telemetry answers this one)
 *   FAILED     no application behind the request (telemetry), or NULL app
 *   RUNNING    class DISARMED while ARMING or BALANCING
 *   BOOT       class BOOT after start-up
 *   UNSTABLE   kp, kd outside the stable region (ctl_balance_gains_stable)
 *   JOINT + k  joint constraint k fails */

/* The constraints across modules: C(name, code, holds, why), holds an
 * expression of the configuration c (const fw_config_t *). A failure is
 * ParamStatus FW_PARAM_E_JOINT + code; the codes are stable, in blocks:
 * fw 0..19, ctl 20..39, sup 40..59, fusion 60..79, cal 80..99. */
#define FW_CONSTRAINTS(C) \
    C(mount_rotation, 0, fw_is_rotation(c->mount), \
      "the mounting must be a proper rotation (orthonormal to 1e-3, det +1): anything else distorts every angle") \
    C(watchdog_period, 1, (float)c->watchdog_ms * c->rate_hz >= 2000.0f, \
      "the step kicks the watchdog once per period: its timeout must outlast two periods (one late step)") \
    C(setpoint_inside_tilt, 2, c->ctl.lean_max + c->ctl.trim_max < c->sup.tilt_pitch_limit, \
      "the largest set-point the operator and the speed loop command together must stay inside the tilt stop") \
    C(stuck_time_bounded, 3, c->fusion.stuck_time_s <= 0.2f, \
      "a sensor repeating bit-identical values freezes the attitude the motors act on: the fusion must call it " \
      "stuck within 0.2 s (its own range, 0..0.1 s, now ensures it)")

/* 1 when m (row-major) is a proper rotation: orthonormal to 1e-3, det > 0. */
int fw_is_rotation(const float m[9]);

typedef struct fw_param_info {
    uint16_t id;
    uint16_t offset; /* byte offset of the value in fw_config_t */
    uint8_t type;    /* fw_param_type_t */
    uint8_t cls;     /* fw_param_class_t */
    float min, max;
    const char *name; /* e.g. "ctl.kp" */
    const char *unit; /* SI unit, "" when dimensionless */
    const char *desc; /* one line; "" in the bare-metal MCU image (FW_PARAM_DOC 0) */
} fw_param_info_t;

/* Descriptions and the constraints' reasons are text for tools; the
 * bare-metal image leaves them out (flash). */
#ifndef FW_PARAM_DOC
#if defined(__arm__) && !defined(__linux__)
#define FW_PARAM_DOC 0
#else
#define FW_PARAM_DOC 1
#endif
#endif

size_t fw_param_count(void);
/* Row i (0..count-1), NULL beyond. */
const fw_param_info_t *fw_param_at(size_t i);
/* Row for an id / a full name ("sup.stale_time_s"), NULL when unknown. */
const fw_param_info_t *fw_param_find(uint16_t id);
const fw_param_info_t *fw_param_find_name(const char *name);

/* The boot path (stored parameters, a parameter file, a main's options):
 * writes one value into a configuration that fw_app_init has not taken
 * yet, for any class. FW_PARAM_OK, or FW_PARAM_E_RANGE (then c is
 * unchanged). Joint constraints are not checked here (a file sets one
 * value at a time): fw_app_init checks the result (fw_config_check). */
int fw_config_param_set(fw_config_t *c, const fw_param_info_t *p, float value);
float fw_config_param_get(const fw_config_t *c, const fw_param_info_t *p);

/* The whole configuration: FW_PARAM_OK, FW_PARAM_E_RANGE (a value outside
 * its row's range, or NULL), FW_PARAM_E_UNSTABLE, or FW_PARAM_E_JOINT + k. */
int fw_config_check(const fw_config_t *c);

/* The joint constraints: the modules' lists (fusion., cal., ctl., sup.) and
 * FW_CONSTRAINTS (fw.). */
typedef struct fw_param_constraint {
    uint8_t status;    /* ParamStatus of a failure: FW_PARAM_E_JOINT + code */
    const char *name;  /* "sup.arm_inside_tilt" */
    const char *label; /* "Joint.sup.arm_inside_tilt": the DBC value table */
    const char *why;   /* one line; "" when FW_PARAM_DOC is 0 */
} fw_param_constraint_t;
size_t fw_param_constraint_count(void);
/* Constraint i (0..count-1), NULL beyond. */
const fw_param_constraint_t *fw_param_constraint_at(size_t i);

/* Label of a status code as in the DBC's value table ("Joint.<constraint
 * name>" for the joint codes), NULL for a code that is none. */
const char *fw_param_status_name(unsigned code);
/* "LIVE", "DISARMED", "BOOT" */
const char *fw_param_class_name(unsigned cls);

#ifdef __cplusplus
}
#endif
#endif
