/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_motor.h — the two wheel motor outputs (PWM duty, direction, enable).
 *
 * duty is signed, -1..+1 per wheel (0 = left, 1 = right); positive drives the
 * vehicle forward. The sign gives the direction pin / complementary channel.
 * Outputs start disabled. enable(0) must remove drive in hardware (gate
 * driver enable low, PWM outputs forced inactive), not only zero the duty.
 */
#ifndef UPRIGHT_HAL_MOTOR_H
#define UPRIGHT_HAL_MOTOR_H

#include <stdint.h>
#include "hal_status.h"

#define HAL_MOTOR_LEFT  0
#define HAL_MOTOR_RIGHT 1

typedef struct hal_motor {
    hal_status_t (*set)(void *ctx, const float duty[2]); /* values outside -1..1 are clamped */
    hal_status_t (*enable)(void *ctx, int on);
    void *ctx;
} hal_motor_t;

#endif
