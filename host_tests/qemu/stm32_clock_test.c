/* SPDX-License-Identifier: Apache-2.0 */
/*
 * stm32_clock_test.c — host unit test of hal/stm32f405/clock.c at the
 * register level (QEMU models no RCC, and the real-board clock code never
 * runs in the emulation build).
 *
 * clock.c is built with STM32_REGS_HOST_TEST: register blocks in RAM,
 * WFI and counter reads call the hooks below, which play the hardware:
 * HSERDY follows HSEON when a crystal is fitted, PLLRDY follows PLLON when
 * the PLL locks, SWS follows SW, DWT->CYCCNT advances (or stays stuck), and
 * WFI can deliver SysTick interrupts. Checks: PLL and bus prescalers for
 * 168 MHz from an 8 MHz crystal, reserved PLLCFGR bits kept, flash wait
 * states before the switch, HSI fallback, PLL failure reported, clock
 * security on; TIM2 1 MHz time base; SysTick reload and range; wait_tick
 * missed-tick counting, timeout, and every wait bounded with a stuck counter.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/tcase.h"
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

/* RAM register blocks: stm32_test_blocks.c */
void stm32_test_blocks_clear(void);

/* not used by clock.c, but declared with the hooks */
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

static int s_crystal, s_pll_locks, s_counter_stuck, s_wfi_ticks;
static uint32_t s_polls, s_wfis, s_flash_ws_at_switch = 99u;
static int s_pll_was_on; /* PLLCFGR as latched when PLLON rose */
static uint32_t s_pll_latched;

void stm32_test_hw_poll(void)
{
    s_polls++;
    if (!s_counter_stuck) STM32_DWT->CYCCNT += 5u;
    stm32_rcc_t *r = STM32_RCC;
    if ((r->CR & STM32_RCC_CR_HSEON) && s_crystal) r->CR |= STM32_RCC_CR_HSERDY;
    if (!(r->CR & STM32_RCC_CR_HSEON)) r->CR &= ~STM32_RCC_CR_HSERDY;
    /* RM0090 7.3.1: PLLON cannot be cleared while the PLL is SYSCLK;
     * 7.3.2: PLLCFGR is only taken while the PLL is off */
    if ((r->CFGR & STM32_RCC_CFGR_SWS_MASK) == STM32_RCC_CFGR_SWS_PLL) r->CR |= STM32_RCC_CR_PLLON;
    if (r->CR & STM32_RCC_CR_PLLON) {
        if (!s_pll_was_on) s_pll_latched = r->PLLCFGR;
        s_pll_was_on = 1;
        r->PLLCFGR = s_pll_latched;
    } else {
        s_pll_was_on = 0;
    }
    if ((r->CR & STM32_RCC_CR_PLLON) && s_pll_locks) r->CR |= STM32_RCC_CR_PLLRDY;
    if (!(r->CR & STM32_RCC_CR_PLLON)) r->CR &= ~STM32_RCC_CR_PLLRDY;
    const uint32_t sw = r->CFGR & 3u;
    if (sw == 0u) r->CFGR &= ~STM32_RCC_CFGR_SWS_MASK; /* HSI: always running here */
    if (sw == STM32_RCC_CFGR_SW_PLL && (r->CR & STM32_RCC_CR_PLLRDY) &&
        (r->CFGR & STM32_RCC_CFGR_SWS_MASK) != STM32_RCC_CFGR_SWS_PLL) {
        s_flash_ws_at_switch = STM32_FLASH->ACR & STM32_FLASH_ACR_LATENCY_MASK;
        r->CFGR = (r->CFGR & ~STM32_RCC_CFGR_SWS_MASK) | STM32_RCC_CFGR_SWS_PLL;
    }
}

void stm32_test_wfi(void)
{
    s_wfis++;
    STM32_DWT->CYCCNT += 1000u;
    if (s_wfi_ticks > 0) {
        s_wfi_ticks--;
        SysTick_Handler();
    }
}

static void reset(int crystal, int pll, int stuck)
{
    stm32_test_blocks_clear();
    STM32_RCC->PLLCFGR = 0x24003010u; /* RM0090 reset value (bit 29 reserved, set) */
    STM32_RCC->CR = STM32_RCC_CR_HSION | STM32_RCC_CR_HSIRDY;
    s_crystal = crystal;
    s_pll_locks = pll;
    s_counter_stuck = stuck;
    s_polls = 0u;
    s_flash_ws_at_switch = 99u;
    s_pll_was_on = 0;
}

static void test_clock(void)
{
    reset(1, 1, 0);
    CHECK(stm32_clock_init() == 1);
    const uint32_t p = STM32_RCC->PLLCFGR;
    const uint32_t m = p & 0x3Fu, n = (p >> 6) & 0x1FFu, pp = 2u * (((p >> 16) & 3u) + 1u), q = (p >> 24) & 0xFu;
    CHECK(m == 8u && n == 336u && pp == 2u && q == 7u);
    CHECK(8000000u / m * n / pp == 168000000u); /* SYSCLK */
    CHECK(8000000u / m * n / q == 48000000u);   /* USB / SDIO */
    CHECK(p & STM32_RCC_PLLCFGR_SRC_HSE);
    CHECK(p & (1u << 29)); /* reserved bit kept */
    CHECK((STM32_FLASH->ACR & STM32_FLASH_ACR_LATENCY_MASK) == 5u);
    CHECK(s_flash_ws_at_switch == 5u); /* wait states set before the switch */
    CHECK((STM32_FLASH->ACR & (STM32_FLASH_ACR_PRFTEN | STM32_FLASH_ACR_ICEN | STM32_FLASH_ACR_DCEN)) ==
          (STM32_FLASH_ACR_PRFTEN | STM32_FLASH_ACR_ICEN | STM32_FLASH_ACR_DCEN));
    const uint32_t cfgr = STM32_RCC->CFGR;
    CHECK((cfgr & 3u) == STM32_RCC_CFGR_SW_PLL);
    CHECK(((cfgr >> 4) & 0xFu) == 0u); /* AHB /1 = 168 MHz */
    CHECK(((cfgr >> 10) & 7u) == 5u);  /* APB1 /4 = 42 MHz */
    CHECK(((cfgr >> 13) & 7u) == 4u);  /* APB2 /2 = 84 MHz */
    CHECK(STM32_RCC->CR & STM32_RCC_CR_CSSON);
    CHECK(STM32_PWR->CR & STM32_PWR_CR_VOS);
    CHECK(STM32_TIM2->PSC == 83u && STM32_TIM2->ARR == 0xFFFFFFFFu && (STM32_TIM2->CR1 & STM32_TIM_CR1_CEN));
    CHECK(STM32_COREDEBUG_DEMCR & STM32_DEMCR_TRCENA);
    CHECK(STM32_DWT->CTRL & STM32_DWT_CTRL_CYCCNTENA);

    reset(0, 1, 0); /* no crystal: HSI 16 MHz PLL */
    CHECK(stm32_clock_init() == 0);
    const uint32_t p2 = STM32_RCC->PLLCFGR;
    CHECK((p2 & 0x3Fu) == 16u && !(p2 & STM32_RCC_PLLCFGR_SRC_HSE) && ((p2 >> 6) & 0x1FFu) == 336u);
    CHECK(!(STM32_RCC->CR & STM32_RCC_CR_HSEON) && !(STM32_RCC->CR & STM32_RCC_CR_CSSON));
    CHECK((STM32_RCC->CFGR & 3u) == STM32_RCC_CFGR_SW_PLL);

    reset(1, 0, 0); /* PLL never locks */
    CHECK(stm32_clock_init() == -1);
    CHECK((STM32_RCC->CFGR & 3u) != STM32_RCC_CFGR_SW_PLL);

    /* started with the PLL already driving SYSCLK at another setting (DFU
     * boot loader's :leave: HSE 8 MHz, M 8, N 240, P 4 = 60 MHz, APB /1):
     * it must end at 168 MHz, not keep the old PLL */
    reset(1, 1, 0);
    STM32_RCC->PLLCFGR = 0x24000000u | STM32_RCC_PLLCFGR_SRC_HSE | (5u << 24) | (1u << 16) | (240u << 6) | 8u;
    STM32_RCC->CR |= STM32_RCC_CR_HSEON | STM32_RCC_CR_HSERDY | STM32_RCC_CR_PLLON | STM32_RCC_CR_PLLRDY;
    STM32_RCC->CFGR = STM32_RCC_CFGR_SW_PLL | STM32_RCC_CFGR_SWS_PLL;
    s_pll_was_on = 1;
    s_pll_latched = STM32_RCC->PLLCFGR;
    CHECK(stm32_clock_init() == 1);
    const uint32_t p3 = STM32_RCC->PLLCFGR;
    CHECK((p3 & 0x3Fu) == 8u && ((p3 >> 6) & 0x1FFu) == 336u && ((p3 >> 16) & 3u) == 0u && ((p3 >> 24) & 0xFu) == 7u);
    CHECK((STM32_RCC->CFGR & STM32_RCC_CFGR_SWS_MASK) == STM32_RCC_CFGR_SWS_PLL && s_flash_ws_at_switch == 5u);

    reset(0, 0, 1);                  /* nothing answers and the counter is stuck */
    CHECK(stm32_clock_init() == -1); /* ...and it still returns */
    CHECK(s_polls < 3000000u);
}

static void test_tick(void)
{
    reset(1, 1, 0);
    CHECK(stm32_clock_init() == 1);
    CHECK(stm32_tick_init(5u) == HAL_E_PARAM);
    CHECK(stm32_tick_init(9000u) == HAL_E_PARAM);
    CHECK(stm32_tick_init(500u) == HAL_OK);
    CHECK(STM32_SYSTICK->LOAD == 335999u); /* 168 MHz / 500 Hz - 1 */
    CHECK(STM32_SYSTICK->CTRL ==
          (STM32_SYSTICK_CTRL_ENABLE | STM32_SYSTICK_CTRL_TICKINT | STM32_SYSTICK_CTRL_CLKSOURCE));
    CHECK((STM32_SCB_SHPR3 >> 24) == 0x40u);
    CHECK(stm32_tick_init(10u) == HAL_E_PARAM); /* 16.8 M cycles: beyond the 24-bit reload */
    CHECK(stm32_tick_init(11u) == HAL_OK && STM32_SYSTICK->LOAD == 15272726u && STM32_SYSTICK->LOAD < (1u << 24));
    CHECK(stm32_tick_init(1000u) == HAL_OK);

    const hal_clock_t *c = &stm32_hal_clock;
    uint32_t missed = 99u;
    s_wfi_ticks = 1; /* the next tick arrives while sleeping */
    CHECK(c->wait_tick(c->ctx, &missed) == HAL_OK && missed == 0u);
    SysTick_Handler(); /* three ticks while the step ran */
    SysTick_Handler();
    SysTick_Handler();
    s_wfi_ticks = 0;
    CHECK(c->wait_tick(c->ctx, &missed) == HAL_OK && missed == 2u);
    const uint32_t w0 = s_wfis;
    CHECK(c->wait_tick(c->ctx, &missed) == HAL_E_TIMEOUT); /* tick source dead: bounded */
    CHECK(s_wfis - w0 <= 66u);
    SysTick_Handler();
    SysTick_Handler();
    stm32_tick_sync(); /* start-up time is not a deadline miss */
    s_wfi_ticks = 1;
    CHECK(c->wait_tick(c->ctx, &missed) == HAL_OK && missed == 0u);

    STM32_TIM2->CNT = 123456u;
    CHECK(c->now_us(c->ctx) == 123456u);
    const uint32_t a = c->cycles(c->ctx), b = c->cycles(c->ctx);
    CHECK(b != a); /* DWT->CYCCNT */

    s_counter_stuck = 1;
    const uint32_t polls = s_polls;
    stm32_delay_us(1000u); /* stuck counter: ends by the poll cap */
    CHECK(s_polls - polls <= 1000u * 42u + 20u);
    volatile uint32_t never = 0u;
    CHECK(stm32_wait_set(&never, 1u, 1u, 500u) == 0);
    s_counter_stuck = 0;
    CHECK(stm32_wait_set(&never, 1u, 0u, 500u) == 1);
}

int main(void)
{
    test_clock();
    test_tick();
    if (g_fail) {
        printf("stm32_clock_test: %d check(s) failed\n", g_fail);
        return 1;
    }
    printf("stm32_clock_test: all clock checks passed\n");
    return 0;
}
