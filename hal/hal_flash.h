/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_flash.h — a small non-volatile region in two slots (copies A and B of
 * the parameter store, firmware/app/fw_store.h).
 *
 * Each slot is slot_size bytes (a multiple of 4, at most 128 KiB: one
 * STM32F405 sector). NOR flash rules, which every backend enforces:
 *   erase(slot)    sets every byte of the slot to 0xFF;
 *   program(...)   writes whole 32-bit words (off and len multiples of 4,
 *                  off + len <= slot_size); it can only clear bits: a word
 *                  that is not erased (0xFFFFFFFF) before is refused with
 *                  HAL_E_PARAM and nothing is written;
 *   read(...)      any byte range inside the slot;
 *   sync(slot)     makes what was programmed durable (NULL when program is
 *                  durable by itself, as on the MCU). The Linux file
 *                  backend writes the image atomically there.
 * Errors: HAL_E_PARAM for a bad slot/range/alignment, HAL_E_IO when the
 * device reports a programming or erase error (or a file operation
 * fails), HAL_E_TIMEOUT when it stays busy beyond its bound (STM32 sector
 * erase: 4 s max, RM0090 / datasheet tERASE128KB). Calls block until done;
 * a sector erase stalls the CPU for up to seconds: only while DISARMED.
 */
#ifndef UPRIGHT_HAL_FLASH_H
#define UPRIGHT_HAL_FLASH_H

#include <stdint.h>
#include "hal_status.h"

#define HAL_FLASH_SLOTS    2u      /* A = 0, B = 1 */
#define HAL_FLASH_SLOT_MAX 131072u /* bytes */

typedef struct hal_flash {
    hal_status_t (*erase)(void *ctx, uint32_t slot);
    hal_status_t (*program)(void *ctx, uint32_t slot, uint32_t off, const void *data, uint32_t len);
    hal_status_t (*read)(void *ctx, uint32_t slot, uint32_t off, void *buf, uint32_t len);
    hal_status_t (*sync)(void *ctx, uint32_t slot); /* may be NULL */
    uint32_t slot_size;
    void *ctx;
} hal_flash_t;

#endif
