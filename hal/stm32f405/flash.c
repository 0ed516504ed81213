/* SPDX-License-Identifier: Apache-2.0 */
/*
 * flash.c — the parameter store's two slots (hal_flash.h) in main-memory
 * sectors 10 (copy A, 0x080C 0000) and 11 (copy B, 0x080E 0000), 128 KB
 * each, of which the first STM32_FLASH_SLOT_BYTES are used. The linker
 * script ends the image below sector 10.
 *
 * RM0090 section 3 (embedded flash interface):
 *   unlock   FLASH_KEYR <- KEY1, KEY2 (3.5.1); a wrong sequence locks the
 *            interface until reset, so the keys are written only when LOCK
 *            is set, and LOCK must read 0 afterwards;
 *   erase    wait BSY = 0, clear the error flags, CR = SER | SNB | PSIZE x32,
 *            then STRT; wait BSY = 0 (bounded: 4 s, twice the datasheet's
 *            tERASE128KB max at x32), check the flags, clear SER (3.6.3);
 *   program  CR = PG | PSIZE x32, one 32-bit write per word to its address,
 *            wait BSY = 0 (bounded: 1 ms, the datasheet's tPROG is 16 us),
 *            check the flags; clear PG (3.6.4);
 *   after    LOCK again; the data cache is reset (ACR DCRST with DCEN off,
 *            3.5.2: it may hold the old contents of an erased sector).
 * Any error flag (OPERR, WRPERR, PGAERR, PGPERR, PGSERR) gives HAL_E_IO and
 * is cleared; a BSY that never clears gives HAL_E_TIMEOUT. Every path
 * locks the interface again. Programming a word that is not erased is
 * refused with HAL_E_PARAM before anything is written (hal_flash.h).
 * Reading is a plain memory read. While the bank is busy the CPU stalls on
 * instruction fetches: an erase freezes the firmware for 1-2 s
 * (fw_store_save raises the watchdog timeout around it).
 * The QEMU netduinoplus2 machine models no flash interface: reads work
 * (the QEMU test loads blocks there), writes do nothing, and the
 * store's read-back then reports the failure.
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define ERASE_TIMEOUT_US   4000000u
#define PROGRAM_TIMEOUT_US 1000u

static volatile uint32_t *slot_base(uint32_t slot)
{
    return (volatile uint32_t *)STM32_ADDR(slot == 0u ? STM32_FLASH_SECTOR_A_ADDR : STM32_FLASH_SECTOR_B_ADDR);
}

static int range_ok(uint32_t slot, uint32_t off, uint32_t len)
{
    return slot < HAL_FLASH_SLOTS && off <= STM32_FLASH_SLOT_BYTES && len <= STM32_FLASH_SLOT_BYTES - off;
}

static hal_status_t unlock(void)
{
    if (STM32_FLASH->CR & STM32_FLASH_CR_LOCK) {
        STM32_FLASH->KEYR = STM32_FLASH_KEY1;
        STM32_FLASH->KEYR = STM32_FLASH_KEY2;
        if (!stm32_wait_set(&STM32_FLASH->CR, STM32_FLASH_CR_LOCK, 0u, 10u)) {
            return HAL_E_IO;
        }
    }
    return HAL_OK;
}

static void lock(void)
{
    STM32_FLASH->CR = STM32_FLASH_CR_LOCK; /* PG/SER cleared with it */
}

/* Waits for the end of an operation: HAL_OK, HAL_E_TIMEOUT, or HAL_E_IO
 * when an error flag is set (then cleared). */
static hal_status_t finish(uint32_t timeout_us)
{
    if (!stm32_wait_set(&STM32_FLASH->SR, STM32_FLASH_SR_BSY, 0u, timeout_us)) {
        return HAL_E_TIMEOUT;
    }
    const uint32_t err = STM32_FLASH->SR & STM32_FLASH_SR_ERRORS;
    STM32_FLASH->SR = err | STM32_FLASH_SR_EOP; /* rc_w1 */
    return err ? HAL_E_IO : HAL_OK;
}

/* Ready for an operation: unlocked, idle, no stale error flags. */
static hal_status_t begin(void)
{
    hal_status_t st = unlock();
    if (st == HAL_OK && !stm32_wait_set(&STM32_FLASH->SR, STM32_FLASH_SR_BSY, 0u, ERASE_TIMEOUT_US)) {
        st = HAL_E_TIMEOUT;
    }
    STM32_FLASH->SR = STM32_FLASH_SR_ERRORS | STM32_FLASH_SR_EOP;
    return st;
}

static void dcache_reset(void)
{
    const uint32_t acr = STM32_FLASH->ACR;
    if (acr & STM32_FLASH_ACR_DCEN) {
        STM32_FLASH->ACR = acr & ~STM32_FLASH_ACR_DCEN;
        STM32_FLASH->ACR = (acr & ~STM32_FLASH_ACR_DCEN) | STM32_FLASH_ACR_DCRST;
        STM32_FLASH->ACR = acr & ~STM32_FLASH_ACR_DCEN;
        STM32_FLASH->ACR = acr;
    }
}

static hal_status_t fl_erase(void *ctx, uint32_t slot)
{
    (void)ctx;
    if (slot >= HAL_FLASH_SLOTS) return HAL_E_PARAM;
    hal_status_t st = begin();
    if (st == HAL_OK) {
        const uint32_t snb = slot == 0u ? STM32_FLASH_SECTOR_A : STM32_FLASH_SECTOR_B;
        STM32_FLASH->CR = STM32_FLASH_CR_SER | STM32_FLASH_CR_SNB(snb) | STM32_FLASH_CR_PSIZE_X32;
        STM32_FLASH->CR = STM32_FLASH_CR_SER | STM32_FLASH_CR_SNB(snb) | STM32_FLASH_CR_PSIZE_X32 | STM32_FLASH_CR_STRT;
        st = finish(ERASE_TIMEOUT_US);
    }
    lock();
    dcache_reset();
    return st;
}

static hal_status_t fl_program(void *ctx, uint32_t slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    if (!data || !range_ok(slot, off, len) || ((off | len) & 3u) != 0u) return HAL_E_PARAM;
    volatile uint32_t *dst = slot_base(slot) + off / 4u;
    const uint8_t *src = data;
    for (uint32_t i = 0; i < len / 4u; i++) {
        if (dst[i] != 0xFFFFFFFFu) return HAL_E_PARAM; /* NOR: erased words only */
    }
    hal_status_t st = begin();
    if (st == HAL_OK) {
        STM32_FLASH->CR = STM32_FLASH_CR_PG | STM32_FLASH_CR_PSIZE_X32;
        for (uint32_t i = 0; i < len / 4u && st == HAL_OK; i++) {
            const uint32_t w = (uint32_t)src[4u * i] | (uint32_t)src[4u * i + 1u] << 8 |
                               (uint32_t)src[4u * i + 2u] << 16 | (uint32_t)src[4u * i + 3u] << 24;
            dst[i] = w;
            st = finish(PROGRAM_TIMEOUT_US);
        }
    }
    lock();
    dcache_reset();
    return st;
}

static hal_status_t fl_read(void *ctx, uint32_t slot, uint32_t off, void *buf, uint32_t len)
{
    (void)ctx;
    if (!buf || !range_ok(slot, off, len)) return HAL_E_PARAM;
    const volatile uint8_t *src = (const volatile uint8_t *)slot_base(slot) + off;
    uint8_t *out = buf;
    for (uint32_t i = 0; i < len; i++) out[i] = src[i];
    return HAL_OK;
}

const hal_flash_t stm32_hal_flash = {fl_erase, fl_program, fl_read, 0, STM32_FLASH_SLOT_BYTES, 0};
