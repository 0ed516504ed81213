/* SPDX-License-Identifier: Apache-2.0 */
/*
 * stm32_flash_test.c — host unit test of hal/stm32f405/flash.c (the
 * parameter store's sectors) at the register level, with the register
 * blocks and the two sectors in RAM (STM32_REGS_HOST_TEST, 1 KiB each).
 *
 * A small model of the flash interface sits in stm32_wait_set (the only
 * place the driver waits): LOCK clears once KEYR holds KEY2; an erase
 * (SER + STRT) fills the sector SNB names with 0xFF; a program (PG) takes
 * the word the driver wrote; each operation ends with the error flags the
 * test injects, or never (BSY stuck). Checked against RM0090 section 3:
 * the CR value at each operation (SER, SNB 10/11, PSIZE x32, STRT; PG,
 * PSIZE x32), LOCK set again on every path, the data cache reset and ACR
 * restored, errors and timeouts reported, NOR rules and argument checks,
 * and the parameter store written and loaded back through this driver.
 */
#include <string.h>

#include "../common/tcase.h"
#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

void stm32_test_blocks_clear(void);

#define SECTOR_A ((volatile uint32_t *)stm32_test_block(STM32_FLASH_SECTOR_A_ADDR))
#define SECTOR_B ((volatile uint32_t *)stm32_test_block(STM32_FLASH_SECTOR_B_ADDR))
#define WORDS    (STM32_FLASH_SLOT_BYTES / 4u)

static uint32_t s_err;     /* SR flags the next operations end with */
static int s_stuck;        /* BSY never clears */
static int s_keys_ignored; /* LOCK stays set whatever KEYR gets */
static uint32_t s_cr_erase, s_cr_prog, s_n_erase, s_n_prog;

/* Stand-ins the HAL's other files would provide. */
uint32_t stm32_cycles(void)
{
    return 0u;
}
void stm32_delay_us(uint32_t us)
{
    (void)us;
}
uint32_t stm32_test_i2c_rd(size_t off)
{
    (void)off;
    return 0u;
}
void stm32_test_i2c_wr(size_t off, uint32_t v)
{
    (void)off;
    (void)v;
}
void stm32_test_wfi(void) {}
void stm32_test_hw_poll(void) {}

int stm32_wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want, uint32_t timeout_us)
{
    (void)timeout_us;
    if (reg == &STM32_FLASH->CR && mask == STM32_FLASH_CR_LOCK) {
        if (!s_keys_ignored && STM32_FLASH->KEYR == STM32_FLASH_KEY2) STM32_FLASH->CR &= ~STM32_FLASH_CR_LOCK;
    } else if (reg == &STM32_FLASH->SR && mask == STM32_FLASH_SR_BSY) {
        const uint32_t cr = STM32_FLASH->CR;
        if (s_stuck) {
            STM32_FLASH->SR = STM32_FLASH_SR_BSY;
        } else if ((cr & STM32_FLASH_CR_SER) && (cr & STM32_FLASH_CR_STRT)) {
            s_cr_erase = cr;
            s_n_erase++;
            const uint32_t snb = (cr & STM32_FLASH_CR_SNB_MASK) >> STM32_FLASH_CR_SNB_SHIFT;
            volatile uint32_t *sec = snb == STM32_FLASH_SECTOR_A   ? SECTOR_A
                                     : snb == STM32_FLASH_SECTOR_B ? SECTOR_B
                                                                   : 0;
            if (sec && !s_err) {
                for (uint32_t i = 0; i < WORDS; i++) sec[i] = 0xFFFFFFFFu;
            }
            STM32_FLASH->CR = cr & ~STM32_FLASH_CR_STRT; /* cleared with BSY */
            STM32_FLASH->SR = s_err | STM32_FLASH_SR_EOP;
        } else if (cr & STM32_FLASH_CR_PG) {
            s_cr_prog = cr;
            s_n_prog++;
            STM32_FLASH->SR = s_err | STM32_FLASH_SR_EOP;
        } else {
            STM32_FLASH->SR &= ~STM32_FLASH_SR_BSY; /* idle before an operation */
        }
    }
    return (*reg & mask) == want;
}

static void reset(void)
{
    stm32_test_blocks_clear();
    s_err = 0u;
    s_stuck = s_keys_ignored = 0;
    s_cr_erase = s_cr_prog = s_n_erase = s_n_prog = 0u;
    STM32_FLASH->CR = STM32_FLASH_CR_LOCK; /* reset value: locked */
    STM32_FLASH->ACR = STM32_FLASH_ACR_LATENCY_5WS | STM32_FLASH_ACR_ICEN | STM32_FLASH_ACR_DCEN;
    for (uint32_t i = 0; i < WORDS; i++) SECTOR_A[i] = SECTOR_B[i] = 0x5A5A5A5Au;
}

static const hal_flash_t *fl = &stm32_hal_flash;

static int all(volatile uint32_t *sec, uint32_t v)
{
    for (uint32_t i = 0; i < WORDS; i++) {
        if (sec[i] != v) return 0;
    }
    return 1;
}

static void test_erase(void)
{
    reset();
    CHECK_EQ(fl->slot_size, STM32_FLASH_SLOT_BYTES);
    CHECK(fl->sync == NULL);
    CHECK_EQ(fl->erase(fl->ctx, 0), HAL_OK);
    CHECK_EQ(s_cr_erase, STM32_FLASH_CR_SER | STM32_FLASH_CR_SNB(10) | STM32_FLASH_CR_PSIZE_X32 | STM32_FLASH_CR_STRT);
    CHECK(all(SECTOR_A, 0xFFFFFFFFu) && all(SECTOR_B, 0x5A5A5A5Au));
    CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
    CHECK_EQ(STM32_FLASH->ACR, STM32_FLASH_ACR_LATENCY_5WS | STM32_FLASH_ACR_ICEN | STM32_FLASH_ACR_DCEN);
    CHECK_EQ(fl->erase(fl->ctx, 1), HAL_OK);
    CHECK_EQ(s_cr_erase, STM32_FLASH_CR_SER | STM32_FLASH_CR_SNB(11) | STM32_FLASH_CR_PSIZE_X32 | STM32_FLASH_CR_STRT);
    CHECK(all(SECTOR_B, 0xFFFFFFFFu));
    CHECK_EQ(fl->erase(fl->ctx, 2), HAL_E_PARAM);
    CHECK_EQ(s_n_erase, 2u);
}

static void test_program_read(void)
{
    reset();
    CHECK_EQ(fl->erase(fl->ctx, 1), HAL_OK);
    const uint8_t data[8] = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
    CHECK_EQ(fl->program(fl->ctx, 1, 16, data, 8), HAL_OK);
    CHECK_EQ(s_cr_prog, STM32_FLASH_CR_PG | STM32_FLASH_CR_PSIZE_X32);
    CHECK_EQ(s_n_prog, 2u); /* one operation per 32-bit word */
    CHECK_EQ(SECTOR_B[4], 0x44332211u);
    CHECK_EQ(SECTOR_B[5], 0x88776655u);
    CHECK_EQ(SECTOR_B[3], 0xFFFFFFFFu);
    CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
    uint8_t back[8];
    CHECK_EQ(fl->read(fl->ctx, 1, 16, back, 8), HAL_OK);
    CHECK(memcmp(back, data, 8) == 0);
    /* NOR: over programmed words refused, nothing written */
    s_n_prog = 0u;
    CHECK_EQ(fl->program(fl->ctx, 1, 12, data, 8), HAL_E_PARAM);
    CHECK_EQ(s_n_prog, 0u);
    CHECK_EQ(SECTOR_B[3], 0xFFFFFFFFu);
    /* arguments */
    CHECK_EQ(fl->program(fl->ctx, 1, 2, data, 4), HAL_E_PARAM);
    CHECK_EQ(fl->program(fl->ctx, 1, 0, data, 6), HAL_E_PARAM);
    CHECK_EQ(fl->program(fl->ctx, 1, STM32_FLASH_SLOT_BYTES - 4u, data, 8), HAL_E_PARAM);
    CHECK_EQ(fl->program(fl->ctx, 1, 0xFFFFFFFCu, data, 8), HAL_E_PARAM);
    CHECK_EQ(fl->program(fl->ctx, 2, 0, data, 4), HAL_E_PARAM);
    CHECK_EQ(fl->program(fl->ctx, 0, 0, NULL, 4), HAL_E_PARAM);
    CHECK_EQ(fl->read(fl->ctx, 0, STM32_FLASH_SLOT_BYTES, back, 1), HAL_E_PARAM);
    CHECK_EQ(fl->read(fl->ctx, 0, STM32_FLASH_SLOT_BYTES - 1u, back, 1), HAL_OK);
    CHECK_EQ(fl->read(fl->ctx, 5, 0, back, 1), HAL_E_PARAM);
    CHECK_EQ(s_n_prog, 0u);
}

static void test_errors(void)
{
    static const uint32_t flags[] = {STM32_FLASH_SR_WRPERR, STM32_FLASH_SR_PGAERR, STM32_FLASH_SR_PGPERR,
                                     STM32_FLASH_SR_PGSERR, STM32_FLASH_SR_OPERR};
    const uint8_t w[4] = {1, 2, 3, 4};
    for (size_t k = 0; k < sizeof flags / sizeof flags[0]; k++) {
        reset();
        s_err = flags[k];
        CHECK_EQ(fl->erase(fl->ctx, 0), HAL_E_IO);
        CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
        s_err = 0u;
        CHECK_EQ(fl->erase(fl->ctx, 0), HAL_OK);
        s_err = flags[k];
        CHECK_EQ(fl->program(fl->ctx, 0, 0, w, 4), HAL_E_IO);
        CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
    }
    /* the first failing word ends the programming */
    reset();
    CHECK_EQ(fl->erase(fl->ctx, 0), HAL_OK);
    s_err = STM32_FLASH_SR_PGSERR;
    s_n_prog = 0u;
    const uint8_t two[8] = {0};
    CHECK_EQ(fl->program(fl->ctx, 0, 0, two, 8), HAL_E_IO);
    CHECK_EQ(s_n_prog, 1u);
    /* BSY that never clears: bounded, reported, locked again */
    reset();
    s_stuck = 1;
    CHECK_EQ(fl->erase(fl->ctx, 0), HAL_E_TIMEOUT);
    CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
    CHECK(all(SECTOR_A, 0x5A5A5A5Au));
    /* an interface that stays locked */
    reset();
    s_keys_ignored = 1;
    CHECK_EQ(fl->erase(fl->ctx, 1), HAL_E_IO);
    CHECK_EQ(s_n_erase, 0u);
    CHECK(all(SECTOR_B, 0x5A5A5A5Au));
}

static void test_store_through_driver(void)
{
    reset();
    fw_config_t c, d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(fl, &d, &st), FW_STORE_INVALID); /* 0x5A garbage in both */
    CHECK_EQ(st.copy[0], FW_STORE_COPY_BAD_MAGIC);
    fw_config_default(&c);
    c.ctl.kp *= 1.5f;
    CHECK_EQ(fw_store_write(fl, &c, &st), HAL_OK);
    CHECK_EQ(st.source, 0);
    c.ctl.kd *= 1.5f;
    CHECK_EQ(fw_store_write(fl, &c, &st), HAL_OK);
    CHECK_EQ(st.source, 1);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(fl, &d, &st), FW_STORE_OK);
    CHECK(st.source == 1 && st.seq == 2u && d.ctl.kp == c.ctl.kp && d.ctl.kd == c.ctl.kd);
    CHECK_EQ(SECTOR_B[0], FW_STORE_MAGIC);
    /* a write that fails in the middle (programming error) leaves B */
    s_err = STM32_FLASH_SR_PGPERR;
    fw_config_t e = c;
    e.ctl.kp *= 1.1f;
    CHECK_EQ(fw_store_write(fl, &e, &st), HAL_E_IO);
    s_err = 0u;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(fl, &d, &st), FW_STORE_OK);
    CHECK(st.source == 1 && d.ctl.kp == c.ctl.kp);
    CHECK_EQ(STM32_FLASH->CR, STM32_FLASH_CR_LOCK);
}

static const struct tcase k_cases[] = {
    {"erase", test_erase},
    {"program_read", test_program_read},
    {"errors", test_errors},
    {"store_through_driver", test_store_through_driver},
};

int main(int argc, char **argv)
{
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
