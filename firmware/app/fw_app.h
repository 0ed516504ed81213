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
#include "fusion.h"
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FW_VERSION_MAJOR 0
#define FW_VERSION_MINOR 1
#define FW_VERSION_PATCH 0

/* What the telemetry tap sees after each step (all SI units, radians). */
typedef struct fw_snapshot {
    uint32_t t_us;            /* sample time */
    uint32_t sample_counter;  /* steps run since start */
    float q[4];               /* fused attitude, vehicle frame */
    float roll, pitch, yaw;   /* rad */
    float pitch_rate;         /* drift-corrected, rad/s */
    float yaw_rate;           /* rad/s */
    float bias[3];            /* gyro drift estimate, rad/s */
    uint32_t fusion_flags;    /* FUSION_FLAG_* */
    float cmd[2];             /* motor duty per wheel, -1..1 (0 when disabled) */
    float pitch_setpoint;     /* rad */
    float speed_est;          /* m/s */
    uint8_t sup_state;        /* supervisor state code */
    uint8_t stop_reason;      /* supervisor stop reason code */
    uint8_t motors_enabled;
    uint32_t overruns;        /* deadline misses since start */
    uint32_t step_cycles;     /* last step, hal clock cycles */
    uint32_t step_cycles_max;
} fw_snapshot_t;

/* Commands from outside (CAN, console, tests). */
typedef enum fw_command {
    FW_CMD_OPERATOR_STOP = 1,
    FW_CMD_ARM_REQUEST = 2,
    FW_CMD_DISARM = 3,
    FW_CMD_CLEAR_FAULT = 4   /* leaves STOPPED/FAULT for DISARMED only when safe */
} fw_command_t;

typedef void (*fw_telemetry_hook_t)(void *ctx, const fw_snapshot_t *snap);

/* fw_config_t (rate, mounting rotation, fusion/control/supervisor settings)
 * and fw_app_t (all state, statically allocated by the caller) are defined
 * below by the step's implementer. The functions are the fixed contract: */
typedef struct fw_config fw_config_t;
typedef struct fw_app fw_app_t;

void fw_config_default(fw_config_t *c);
/* 0 on success, negative on bad configuration. Motors stay disabled. */
int fw_app_init(fw_app_t *app, const fw_config_t *c, const hal_board_t *hal);
/* One fixed-rate step: waits for the tick, reads the IMU, runs everything.
 * Returns HAL_OK, or HAL_E_EOF when a recorded IMU source has ended (the
 * motors are then disabled). */
hal_status_t fw_app_step(fw_app_t *app);
void fw_app_command(fw_app_t *app, fw_command_t cmd);
/* Tunable parameters by numeric id (the CAN parameter protocol and the
 * parameter block use the same ids). HAL_E_RANGE when out of range,
 * HAL_E_PARAM for an unknown id. */
hal_status_t fw_param_set(fw_app_t *app, uint16_t id, float value);
hal_status_t fw_param_get(const fw_app_t *app, uint16_t id, float *value);
const fw_snapshot_t *fw_app_snapshot(const fw_app_t *app);
void fw_app_set_telemetry(fw_app_t *app, fw_telemetry_hook_t hook, void *ctx);

#ifdef __cplusplus
}
#endif
#endif
