/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_gpio.h — digital lines around the motor driver and the operator.
 * Lines are logical: 1 = asserted, whatever the electrical polarity (the
 * backend knows it). Outputs: motor-driver enable, status LED. Inputs:
 * motor-driver fault, operator stop button.
 */
#ifndef UPRIGHT_HAL_GPIO_H
#define UPRIGHT_HAL_GPIO_H

#include "hal_status.h"

typedef enum hal_gpio_line {
    HAL_GPIO_MOTOR_ENABLE = 0, /* out: gate driver enable */
    HAL_GPIO_LED = 1,          /* out: status LED */
    HAL_GPIO_MOTOR_FAULT = 2,  /* in: driver fault (over-current, under-voltage) */
    HAL_GPIO_STOP_BUTTON = 3,  /* in: operator stop */
    HAL_GPIO_NUM_LINES = 4
} hal_gpio_line_t;

typedef struct hal_gpio {
    hal_status_t (*write)(void *ctx, hal_gpio_line_t line, int value);
    hal_status_t (*read)(void *ctx, hal_gpio_line_t line, int *value);
    void *ctx;
} hal_gpio_t;

#endif
