/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_app.h — the firmware application: one fixed-rate step.
 *
 * fw_app_step() is called once per tick (default 500 Hz) by every target's
 * main (MCU timer interrupt loop, Linux real-time loop, host replay and
 * simulation). Data flows one way:
 *   IMU sample -> mounting rotation -> fusion -> supervisor -> control ->
 *   motors, then the telemetry hook (a tap), then the watchdog kick.
 * No heap, no blocking calls. Every fault ends with the motors disabled.
 *
 * THIS HEADER IS THE CONTRACT between the targets' mains, telemetry and the
 * step. Implementation: firmware/app/fw_app.c.
 */
#ifndef UPRIGHT_FW_APP_H
#define UPRIGHT_FW_APP_H

#include <stdint.h>
#include "fw_snapshot.h" /* fw_snapshot_t, fw_command_t, the telemetry hook */
#include "fusion.h"
#include "fusion_cal.h"
#include "hal.h"
#include "ctl_balance.h"
#include "ctl_supervisor.h"
#include "fw_store.h"

#ifdef __cplusplus
extern "C" {
#endif

/* fw_config_t (rate, mounting rotation, fusion/control/supervisor settings)
 * and fw_app_t (all state, statically allocated by the caller) are defined
 * below by the step's implementer. The functions are the fixed contract: */
typedef struct fw_config fw_config_t;
typedef struct fw_app fw_app_t;

/* Vehicle frame (what the fusion and the controller see, after the mounting
 * rotation): x forward, y left along the wheel axle, z up. Pitch = rotation
 * about y, positive when the vehicle leans forward; yaw rate positive
 * counter-clockwise seen from above. */

/* Pitch source. NULL (the default and the only setting for a vehicle) = the
 * fusion's pitch and drift-corrected rate. A non-NULL function replaces
 * pitch and pitch rate fed to supervisor and controller: the simulation uses
 * it to put the true pitch or the paper's baselines (gyro-only,
 * accelerometer-only) in the loop. It gets the vehicle-frame sample and the
 * fusion's estimate and returns 0, or non-zero for "no estimate" (treated as
 * a non-finite estimate: the supervisor stops). */
typedef int (*fw_pitch_source_fn)(void *ctx, const fusion_sample_t *x, float fused_pitch, float fused_rate,
                                  float *pitch, float *pitch_rate);

/* The system settings, one line each (the columns are those of
 * control/ctl_settings.h; kinds F32, U32, U8 and M33 = float[9], a 3x3
 * matrix row-major, parameters _00.._22 with ids id..id+8). Ids 1..99
 * "sys."; the classes are the change policy of fw_params.h.
 *
 *   rate_hz  BOOT: the loop rate is boot configuration. A target's main
 *            programs the tick, the IMU's data rate and the telemetry from
 *            it at start-up; changing it later would change the firmware's
 *            dt and the fusion's period but none of those (issue 11: 50 Hz
 *            on a 500 Hz board turned 5.7 deg of pitch into 52.5 deg
 *            fused), so it is not writable at run time.
 *   odo_*    wheel odometry (hal_board_t.odometry; ignored when NULL). Read
 *            every step; a reading is accepted when finite, |wheel_speed| <=
 *            odo_rate_max and the ticks moved by no more than odo_rate_max
 *            allows (+2 counts) since the last accepted one (a counter that
 *            jumps stays refused until that bound, growing with the time
 *            since, covers the jump). The speed loop uses it while the last
 *            accepted reading is at most odo_stale_steps steps old (a
 *            backend that returns HAL_E_AGAIN or repeats the same t_us does
 *            not refresh it), else the ctl.speed_model estimate (counted in
 *            odo_fallbacks). */
#define FW_SYS_SETTINGS(X) \
    X(rate_hz, F32, "Hz", 500.0f, 50.0f, 2000.0f, 1, BOOT, "loop rate: tick, IMU data rate and telemetry") \
    X(odo_rate_max, F32, "rad/s", 80.0f, 1.0f, HAL_ODOMETRY_SPEED_MAX, 2, DISARMED, \
      "|wheel speed| above this: reading refused") \
    X(odo_stale_steps, U32, "steps", 10u, 1.0f, 1000.0f, 3, DISARMED, \
      "a wheel reading is used this many steps at most") \
    X(watchdog_ms, U32, "ms", 50u, 5.0f, 10000.0f, 4, BOOT, "watchdog timeout") \
    X(require_power, U8, "", 0u, 0.0f, 1.0f, 5, BOOT, "1: a missing or failed supply reading is a fault") \
    X(require_fault_line, U8, "", 1u, 0.0f, 1.0f, 6, BOOT, "1: a failed MOTOR_FAULT/STOP_BUTTON read is a fault") \
    X(mount, M33, "", fw_mount_identity, -1.0f, 1.0f, 10, BOOT, "IMU-to-vehicle rotation, row-major")

extern const float fw_mount_identity[9];

#define FW_SETTING_TYPE_F32 float
#define FW_SETTING_TYPE_U32 uint32_t
#define FW_SETTING_TYPE_U8  uint8_t
#define FW_SETTING_TYPE_M33 float
#define FW_SETTING_DIM_F32
#define FW_SETTING_DIM_U32
#define FW_SETTING_DIM_U8
#define FW_SETTING_DIM_M33 [9]
#define FW_SETTING_FIELD_(name, kind, unit, def, lo, hi, id, cls, desc) \
    FW_SETTING_TYPE_##kind name FW_SETTING_DIM_##kind;

/* Configuration. fw_config_default() gives the defaults of the lists (this
 * one, fusion.h's, ctl_balance.h's, ctl_supervisor.h's) but the fusion
 * tuned for a balancing vehicle (accelerometer weighted low, in-motion rest
 * detection off; see fw_app.c). Every setting is in the parameter table
 * (fw_params.h), which checks a whole configuration: fw_config_check. */
struct fw_config {
    FW_SYS_SETTINGS(FW_SETTING_FIELD_)
    fusion_settings_t fusion; /* rate_hz is overwritten with rate_hz above */
    ctl_balance_settings_t ctl;
    ctl_sup_settings_t sup;
    fw_pitch_source_fn pitch_source; /* NULL = fused (see above) */
    void *pitch_source_ctx;
    /* IMU calibration (fusion_cal.h, the table's cal.* rows), applied to
     * every raw sample before the mounting rotation; identity default
     * (then skipped: same bits). */
    fusion_cal_t cal;
};

struct fw_app {
    fw_config_t cfg;
    const hal_board_t *hal;
    fusion_t fusion;
    ctl_balance_t ctl;
    ctl_supervisor_t sup;
    fw_snapshot_t snap;
    fw_telemetry_hook_t hook;
    void *hook_ctx;
    float lean_cmd, yaw_rate_cmd;            /* operator inputs (fw_app_set_drive) */
    float pitch, roll, pitch_rate, yaw_rate; /* last estimate fed to the controller */
    float vert_acc;                          /* earth-vertical specific force - g [m/s^2] (lift detector) */
    float dt;
    uint32_t ctl_flags;        /* CTL_OUT_* of the last control step */
    hal_odometry_sample_t odo; /* last accepted odometry reading */
    uint32_t odo_age;          /* steps since odo was accepted */
    uint8_t odo_have;          /* odo holds an accepted reading */
    uint32_t odo_tick_lim;     /* edges per step at odo_rate_max; 0 = to compute */
    uint8_t mount_identity, motors_on, initialised, eof;
    uint8_t cal_identity;    /* cfg.cal is the identity: not applied */
    uint8_t raw_identity;    /* cal_identity and mount_identity: the sample goes to the fusion as read */
    uint8_t params_invalid;  /* the store failed validation: CLEAR refused (fw_app_set_store) */
    uint8_t store_paused;    /* fw_store_save blocked the loop: the next tick's misses are not a fault */
    fw_store_status_t store; /* the parameter store's state (fw_store_save) */
    uint8_t wd_fail;         /* the watchdog did not start: a WATCHDOG cause for good */
    uint8_t motor_io_fail;   /* the last motors-off calls failed: a MOTOR_FAULT cause */
};

/* Operator drive inputs: lean added to the pitch set-point [rad] (clamped to
 * ctl.lean_max) and yaw-rate command [rad/s] (clamped to ctl.yaw_rate_max).
 * Non-finite values are ignored (the previous values stay). */
void fw_app_set_drive(fw_app_t *app, float lean_rad, float yaw_rate_cmd);

void fw_config_default(fw_config_t *c);
/* HAL_OK; HAL_E_PARAM for a missing argument or HAL interface (also
 * require_power without a power interface, an odometry interface without
 * read or counts_per_rev); HAL_E_RANGE for a setting (the calibration's
 * included) out of its range, or
 * HAL_E_CONSTRAINT for a failed joint constraint or unstable gains
 * (fw_config_check says which). Motors stay disabled. */
hal_status_t fw_app_init(fw_app_t *app, const fw_config_t *c, const hal_board_t *hal);
/* One fixed-rate step: waits for the tick, reads the IMU, runs everything.
 * Returns HAL_OK, or HAL_E_EOF when a recorded IMU source has ended (the
 * motors are then disabled). */
hal_status_t fw_app_step(fw_app_t *app);
/* The parameter store's verdict on the parameters fw_app_init got
 * (fw_store_load; st NULL = no store). FW_STORE_INVALID (no copy passed
 * validation: running on defaults) latches FAULT with CTL_STOP_PARAMS, and
 * CLEAR is refused until fw_store_save has stored a valid set. Call after
 * fw_app_init, before the first step. */
void fw_app_set_store(fw_app_t *app, const fw_store_status_t *st);
/* Call from the step's own context (between steps), not from an interrupt
 * that can preempt fw_app_step(). An operator stop takes effect at the
 * latest in the next step. Returns 0 when done (ARM: pending for the next
 * step), else why not: the ctl_sup_reason_t of a cause that is present
 * (CTL_STOP_EOF once a recorded source has ended), or CTL_SUP_E_STATE when
 * the command does not apply in this state (or app is not initialised). */
int fw_app_command(fw_app_t *app, fw_command_t cmd);
/* Tunable parameters by numeric id (the CAN parameter protocol and the
 * parameter block use the same ids). fw_param_set enforces the change
 * policy and returns FW_PARAM_OK or why it refused (fw_param_status_t,
 * fw_params.h); fw_param_get: HAL_OK, or HAL_E_PARAM for an unknown id. */
int fw_param_set(fw_app_t *app, uint16_t id, float value);
hal_status_t fw_param_get(const fw_app_t *app, uint16_t id, float *value);
const fw_snapshot_t *fw_app_snapshot(const fw_app_t *app);
void fw_app_set_telemetry(fw_app_t *app, fw_telemetry_hook_t hook, void *ctx);

#ifdef __cplusplus
}
#endif
#endif
