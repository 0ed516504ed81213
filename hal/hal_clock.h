/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_clock.h — monotonic microsecond clock, the fixed-rate tick, and a
 * cycle/instruction counter for profiling.
 *
 * now_us wraps at 2^32 us (71.6 min): compare with unsigned differences.
 * wait_tick blocks until the next tick of the fixed-rate loop (timer
 * interrupt on the MCU, data-ready edge or absolute-deadline sleep on Linux,
 * immediate on host replay) and reports how many ticks were missed.
 * cycles counts CPU cycles (DWT->CYCCNT) or, under QEMU -icount, executed
 * instructions; 0 where there is no counter.
 */
#ifndef UPRIGHT_HAL_CLOCK_H
#define UPRIGHT_HAL_CLOCK_H

#include <stdint.h>
#include "hal_status.h"

typedef struct hal_clock {
    uint32_t (*now_us)(void *ctx);
    hal_status_t (*wait_tick)(void *ctx, uint32_t *missed);
    uint32_t (*cycles)(void *ctx);
    void *ctx;
} hal_clock_t;

#endif
