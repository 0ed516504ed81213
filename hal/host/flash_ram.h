/* SPDX-License-Identifier: Apache-2.0 */
/*
 * flash_ram.h — the host's hal_flash_t (hal_flash.h): two slots of NOR
 * flash in RAM, with the NOR rules enforced (erase to 0xFF, program whole
 * words over erased words only) and faults to inject for the tests:
 *
 *   program_budget  bytes that may still be programmed before a simulated
 *                   power loss (-1 = no limit). The program() call that
 *                   runs out writes the words that fit, then fails with
 *                   HAL_E_IO, and every later erase/program fails too
 *                   (the power is gone) until host_flash_power_on().
 *                   This is the torn write.
 *   fail_erase      1: erase() fails with HAL_E_IO and changes nothing.
 *   fail_read[s]    1: read() of slot s fails with HAL_E_IO (a bus error;
 *                   clear it to make the error transient).
 *   mem[][]         the caller may flip bits directly (bit rot).
 *
 * slot_size: a multiple of 4, 4..HOST_FLASH_SLOT_MAX bytes. No heap, no OS.
 */
#ifndef UPRIGHT_HAL_HOST_FLASH_RAM_H
#define UPRIGHT_HAL_HOST_FLASH_RAM_H

#include <stdint.h>
#include "hal_flash.h"

#define HOST_FLASH_SLOT_MAX 16384u

typedef struct host_flash {
    uint8_t mem[HAL_FLASH_SLOTS][HOST_FLASH_SLOT_MAX];
    uint32_t slot_size;
    long program_budget; /* see above; -1 = unlimited */
    uint8_t powered_off; /* set when program_budget ran out */
    uint8_t fail_erase;
    uint8_t fail_read[HAL_FLASH_SLOTS];
    uint32_t n_erase, n_program, n_sync; /* calls that succeeded */
    hal_flash_t hal;                     /* ops with ctx = this struct */
} host_flash_t;

/* All slots erased, no faults. HAL_E_PARAM for a bad slot_size. */
hal_status_t host_flash_init(host_flash_t *f, uint32_t slot_size);
/* Ends a simulated power loss (program_budget back to -1). */
void host_flash_power_on(host_flash_t *f);

#endif
