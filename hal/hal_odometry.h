/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_odometry.h — wheel odometry: the motors' hall sensors or encoders.
 *
 * What it gives, per wheel (0 = left, 1 = right, as hal_motor.h):
 *   wheel_speed  angular speed of the wheel RELATIVE TO THE FRAME (the
 *                motor's rotor against its stator), rad/s, positive when
 *                the wheel turns the way that drives the vehicle forward.
 *                Range -HAL_ODOMETRY_SPEED_MAX..+HAL_ODOMETRY_SPEED_MAX;
 *                how it is measured (edge period, counts over a window) is
 *                the backend's business, its lag should stay below ~20 ms.
 *   ticks        the hall/encoder edge count, counting up when the wheel
 *                turns forward and down backward; it is never reset and
 *                wraps modulo 2^32 (use the int32 difference of two reads).
 *                counts_per_rev edges make one wheel revolution.
 *   t_us         time of the measurement (the hal_clock microsecond clock,
 *                wrapping).
 *
 * Because the sensor sits between frame and wheel, the ground speed of the
 * wheel centre is v = r (wheel_speed + pitch_rate) (pitch positive leaning
 * forward, body pitch rate from the gyro): when the body tips forward with
 * the wheels held still on the ground, the stator turns forward round the
 * rotor and the sensor reads -pitch_rate.
 *
 * read() is non-blocking: HAL_OK with a new sample, HAL_E_AGAIN when
 * nothing is new since the last call, HAL_E_RANGE when the backend saw
 * an over-range or invalid edge pattern, other codes on I/O errors.
 * hal_board_t.odometry may be NULL: no sensor (the firmware then uses its
 * speed model, ctl_balance.h).
 */
#ifndef UPRIGHT_HAL_ODOMETRY_H
#define UPRIGHT_HAL_ODOMETRY_H

#include <stdint.h>
#include "hal_status.h"

#define HAL_ODOMETRY_SPEED_MAX 200.0f /* rad/s: the interface's range */

typedef struct hal_odometry_sample {
    uint32_t t_us;
    float wheel_speed[2]; /* rad/s relative to the frame, + = forward */
    uint32_t ticks[2];    /* edge count (wrapping), + = forward */
} hal_odometry_sample_t;

typedef struct hal_odometry {
    hal_status_t (*read)(void *ctx, hal_odometry_sample_t *out);
    uint32_t counts_per_rev; /* edges per wheel revolution, > 0 */
    void *ctx;
} hal_odometry_t;

#endif
