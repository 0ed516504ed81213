/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_watchdog.h — the independent watchdog. Once started it cannot be
 * stopped; if kick() is not called within timeout_ms the MCU resets (and the
 * motor outputs fall back to their disabled reset state).
 */
#ifndef UPRIGHT_HAL_WATCHDOG_H
#define UPRIGHT_HAL_WATCHDOG_H

#include <stdint.h>
#include "hal_status.h"

typedef struct hal_watchdog {
    hal_status_t (*start)(void *ctx, uint32_t timeout_ms);
    void (*kick)(void *ctx);
    int (*caused_reset)(void *ctx); /* 1 when the last reset came from the watchdog */
    void *ctx;
} hal_watchdog_t;

#endif
