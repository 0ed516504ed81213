/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_snapshot.h — what the firmware step shows its taps, and the commands
 * it takes: the data contract between firmware/app (the step) and
 * firmware/telemetry (CAN frames), so telemetry needs nothing else of the
 * step. Plain data; all SI units, radians. Implemented by fw_app.c
 * (fw_app_snapshot, fw_app_command, fw_app_set_telemetry in fw_app.h).
 */
#ifndef UPRIGHT_FW_SNAPSHOT_H
#define UPRIGHT_FW_SNAPSHOT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FW_VERSION_MAJOR 0
#define FW_VERSION_MINOR 1
#define FW_VERSION_PATCH 0

/* What the telemetry tap sees after each step (all SI units, radians). */
typedef struct fw_snapshot {
    uint32_t t_us;           /* sample time */
    uint32_t sample_counter; /* steps run since start */
    float q[4];              /* fused attitude, vehicle frame */
    float roll, pitch, yaw;  /* rad */
    float pitch_rate;        /* drift-corrected, rad/s */
    float yaw_rate;          /* rad/s */
    float bias[3];           /* gyro drift estimate, rad/s */
    uint32_t fusion_flags;   /* FUSION_FLAG_* */
    float cmd[2];            /* motor duty per wheel, -1..1 (0 when disabled) */
    float pitch_setpoint;    /* rad */
    float speed_est;         /* m/s */
    uint8_t sup_state;       /* supervisor state code */
    uint8_t stop_reason;     /* supervisor stop reason code */
    uint8_t motors_enabled;
    uint32_t overruns;    /* deadline misses since start */
    uint32_t step_cycles; /* last step, hal clock cycles */
    uint32_t step_cycles_max;
    /* wheel odometry (hal_odometry.h; all 0 without a sensor) */
    float wheel_rate[2];    /* last accepted wheel speed rel. to the frame, rad/s */
    uint8_t odo_valid;      /* 1: a reading is usable this step (accepted, at most odo_stale_steps old):
                               * the speed loop uses it when balancing */
    uint8_t speed_source;   /* CTL_SPEED_* of the last control step (CTL_SPEED_WHEELS = measured) */
    uint32_t odo_rejects;   /* odometry reads refused since start: error codes, NaN/inf,
                               * over-range speed, tick jumps beyond odo_rate_max */
    uint32_t odo_fallbacks; /* times odo_valid went from 1 to 0 (speed model from then on) */
    float wheel_v;          /* the fusion's wheel speed of this step's sample: the axle's forward speed
                             * over ground, m/s (fusion_sample_t.wheel_v; 0 when wheel_v_valid is 0) */
    uint8_t wheel_v_valid;  /* 1: this step's sample gave the fusion a wheel speed */
    uint8_t store_status;   /* fw_store_result_t of the parameters in use (fw_app_set_store) */
} fw_snapshot_t;

/* Commands from outside (CAN, console, tests). What each does and when it
 * is refused: ctl_supervisor.h, "Commands". */
typedef enum fw_command {
    FW_CMD_OPERATOR_STOP = 1, /* always accepted */
    FW_CMD_ARM_REQUEST = 2,
    FW_CMD_DISARM = 3,
    FW_CMD_CLEAR_FAULT = 4 /* leaves STOPPED/FAULT for DISARMED only when no cause is present */
} fw_command_t;

typedef void (*fw_telemetry_hook_t)(void *ctx, const fw_snapshot_t *snap);

#ifdef __cplusplus
}
#endif
#endif
