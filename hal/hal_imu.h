/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_imu.h — a source of scaled IMU samples, whatever produces them: the
 * ICM-20948 driver on a real bus, a recorded trace (host replay, semihosting
 * on the emulated MCU) or the vehicle simulation.
 *
 * Units: gyro rad/s, accelerometer m/s^2 (specific force), magnetometer uT,
 * time microseconds (wrapping). All in the IMU's own frame: the mounting
 * rotation to the vehicle frame is configuration applied by the firmware.
 */
#ifndef UPRIGHT_HAL_IMU_H
#define UPRIGHT_HAL_IMU_H

#include <stdint.h>
#include "hal_status.h"

#define HAL_IMU_MAG_VALID     (1u << 0) /* mag[] is a new measurement */
#define HAL_IMU_GYR_OVERRANGE (1u << 1) /* a gyro axis hit full scale */
#define HAL_IMU_ACC_OVERRANGE (1u << 2)
#define HAL_IMU_MAG_OVERRANGE (1u << 3)

typedef struct hal_imu_sample {
    uint32_t t_us;
    float gyr[3];
    float acc[3];
    float mag[3];
    uint32_t flags; /* HAL_IMU_* */
} hal_imu_sample_t;

typedef struct hal_imu {
    /* Latest sample. HAL_E_AGAIN when none is new since the last call,
     * HAL_E_EOF when a recorded source ended, other codes on bus errors. */
    hal_status_t (*read)(void *ctx, hal_imu_sample_t *out);
    void *ctx;
} hal_imu_t;

#endif
