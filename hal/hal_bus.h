/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_bus.h — register access to one device on an I2C or SPI bus.
 *
 * A bus backend fills hal_bus_t with callbacks (Bosch Sensortec style). Each
 * call transfers len bytes starting at register reg and returns within
 * timeout_us microseconds with HAL_OK, HAL_E_NACK, HAL_E_BUS or
 * HAL_E_TIMEOUT. A backend never retries endlessly; bus recovery (9 clock
 * pulses, peripheral reset) is the backend's job after a timeout.
 */
#ifndef UPRIGHT_HAL_BUS_H
#define UPRIGHT_HAL_BUS_H

#include <stddef.h>
#include <stdint.h>
#include "hal_status.h"

typedef struct hal_bus {
    hal_status_t (*read)(void *ctx, uint8_t reg, uint8_t *data, size_t len, uint32_t timeout_us);
    hal_status_t (*write)(void *ctx, uint8_t reg, const uint8_t *data, size_t len, uint32_t timeout_us);
    void (*delay_us)(void *ctx, uint32_t us); /* bounded busy wait, for start-up sequences only */
    void *ctx;
} hal_bus_t;

#endif
