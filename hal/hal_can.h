/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_can.h — a classic CAN 2.0 port (11- or 29-bit IDs, 0..8 data bytes).
 * send() never blocks: HAL_E_AGAIN when the transmit queue is full.
 * recv() never blocks: HAL_E_AGAIN when nothing is pending.
 * Bus state and error counters are reported by status().
 */
#ifndef UPRIGHT_HAL_CAN_H
#define UPRIGHT_HAL_CAN_H

#include <stdint.h>
#include "hal_status.h"

#define HAL_CAN_EFF (1u << 31) /* id is a 29-bit extended identifier */

typedef struct hal_can_frame {
    uint32_t id; /* 11-bit, or 29-bit with HAL_CAN_EFF */
    uint8_t len; /* 0..8 */
    uint8_t data[8];
} hal_can_frame_t;

typedef struct hal_can_status {
    uint8_t bus_off, error_passive;
    uint8_t tec, rec;      /* transmit / receive error counters */
    uint32_t rx_overflows; /* frames lost by the receiver */
    uint32_t tx_dropped;   /* frames not queued (queue full) */
    uint32_t error_frames; /* error frames seen */
} hal_can_status_t;

typedef struct hal_can {
    hal_status_t (*send)(void *ctx, const hal_can_frame_t *f);
    hal_status_t (*recv)(void *ctx, hal_can_frame_t *f);
    hal_status_t (*status)(void *ctx, hal_can_status_t *st);
    void *ctx;
} hal_can_t;

#endif
