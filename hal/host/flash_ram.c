/* SPDX-License-Identifier: Apache-2.0 */
/* flash_ram.c — NOR flash in RAM for the host. See flash_ram.h. */
#include "flash_ram.h"

#include <string.h>

static int range_ok(const host_flash_t *f, uint32_t slot, uint32_t off, uint32_t len)
{
    return slot < HAL_FLASH_SLOTS && off <= f->slot_size && len <= f->slot_size - off;
}

static hal_status_t ram_erase(void *ctx, uint32_t slot)
{
    host_flash_t *f = ctx;
    if (slot >= HAL_FLASH_SLOTS) {
        return HAL_E_PARAM;
    }
    if (f->fail_erase || f->powered_off) {
        return HAL_E_IO;
    }
    memset(f->mem[slot], 0xFF, f->slot_size);
    f->n_erase++;
    return HAL_OK;
}

static hal_status_t ram_program(void *ctx, uint32_t slot, uint32_t off, const void *data, uint32_t len)
{
    host_flash_t *f = ctx;
    if (!data || !range_ok(f, slot, off, len) || (off | len) % 4u != 0u) {
        return HAL_E_PARAM;
    }
    if (f->powered_off) {
        return HAL_E_IO;
    }
    uint8_t *dst = f->mem[slot] + off;
    for (uint32_t i = 0; i < len; i++) {
        if (dst[i] != 0xFFu) {
            return HAL_E_PARAM; /* NOR: only erased words can be programmed */
        }
    }
    uint32_t n = len;
    if (f->program_budget >= 0 && (long)len > f->program_budget) {
        n = (uint32_t)f->program_budget & ~3u; /* whole words that fit */
        f->powered_off = 1;
    }
    memcpy(dst, data, n);
    if (f->program_budget >= 0) {
        f->program_budget -= (long)n;
    }
    if (f->powered_off) {
        return HAL_E_IO;
    }
    f->n_program++;
    return HAL_OK;
}

static hal_status_t ram_read(void *ctx, uint32_t slot, uint32_t off, void *buf, uint32_t len)
{
    host_flash_t *f = ctx;
    if (!buf || !range_ok(f, slot, off, len)) {
        return HAL_E_PARAM;
    }
    if (f->fail_read[slot]) {
        return HAL_E_IO;
    }
    memcpy(buf, f->mem[slot] + off, len);
    return HAL_OK;
}

static hal_status_t ram_sync(void *ctx, uint32_t slot)
{
    host_flash_t *f = ctx;
    if (slot >= HAL_FLASH_SLOTS) {
        return HAL_E_PARAM;
    }
    if (f->powered_off) {
        return HAL_E_IO;
    }
    f->n_sync++;
    return HAL_OK;
}

hal_status_t host_flash_init(host_flash_t *f, uint32_t slot_size)
{
    if (!f || slot_size < 4u || slot_size > HOST_FLASH_SLOT_MAX || slot_size % 4u != 0u) {
        return HAL_E_PARAM;
    }
    memset(f, 0, sizeof *f);
    memset(f->mem, 0xFF, sizeof f->mem);
    f->slot_size = slot_size;
    f->program_budget = -1;
    f->hal.erase = ram_erase;
    f->hal.program = ram_program;
    f->hal.read = ram_read;
    f->hal.sync = ram_sync;
    f->hal.slot_size = slot_size;
    f->hal.ctx = f;
    return HAL_OK;
}

void host_flash_power_on(host_flash_t *f)
{
    f->powered_off = 0;
    f->program_budget = -1;
}
