/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal.h — everything the firmware step touches, in one struct. A backend
 * (host/, stm32f405/, linux/) fills it at start-up; the firmware never calls
 * a backend directly. A NULL member means "not present" (e.g. no CAN on a
 * replay build); the firmware treats a missing safety input as a fault only
 * where the configuration says it is required.
 */
#ifndef UPRIGHT_HAL_H
#define UPRIGHT_HAL_H

#include "hal_bus.h"
#include "hal_can.h"
#include "hal_clock.h"
#include "hal_flash.h"
#include "hal_gpio.h"
#include "hal_imu.h"
#include "hal_motor.h"
#include "hal_odometry.h"
#include "hal_power.h"
#include "hal_status.h"
#include "hal_watchdog.h"

typedef struct hal_board {
    const hal_imu_t *imu;
    const hal_motor_t *motor;
    const hal_clock_t *clock;
    const hal_watchdog_t *watchdog;
    const hal_gpio_t *gpio;
    const hal_power_t *power;       /* may be NULL */
    const hal_can_t *can;           /* may be NULL */
    const hal_odometry_t *odometry; /* wheel speed sensors; may be NULL (none) */
    const hal_flash_t *flash;       /* parameter store (firmware/app/fw_store.h); may be NULL (none) */
} hal_board_t;

#endif
