/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_power.h — supply voltage monitoring (battery / motor bus).
 */
#ifndef UPRIGHT_HAL_POWER_H
#define UPRIGHT_HAL_POWER_H

#include "hal_status.h"

typedef struct hal_power {
    hal_status_t (*supply_v)(void *ctx, float *volts);
    void *ctx;
} hal_power_t;

#endif
