/* SPDX-License-Identifier: Apache-2.0 */
/*
 * clock.c — STM32F405 clock tree (168 MHz), time base and fixed-rate tick.
 * See hal_stm32f405.h. RM0090 sections 6 (RCC), 3.5 (flash wait states).
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

/* Core instructions; the host unit test (STM32_REGS_HOST_TEST) replaces
 * them with hooks that play the hardware (tick interrupts, RCC flags). */
#ifdef STM32_REGS_HOST_TEST
#define IRQ_OFF()    ((void)0)
#define IRQ_ON()     ((void)0)
#define WFI()        stm32_test_wfi()
#define IRQ_WINDOW() ((void)0)
#define HW_POLL()    stm32_test_hw_poll()
#else
#define IRQ_OFF()    __asm volatile("cpsid i" ::: "memory")
#define IRQ_ON()     __asm volatile("cpsie i" ::: "memory")
#define WFI()        __asm volatile("wfi" ::: "memory")
#define IRQ_WINDOW() __asm volatile("cpsie i\n\tisb\n\tcpsid i" ::: "memory") /* let the ISR run */
#define HW_POLL()    ((void)0)
#endif

static volatile uint32_t s_ticks; /* SysTick interrupts since start */
static uint32_t s_ticks_seen;     /* last tick consumed by wait_tick */
static uint32_t s_tick_period_cyc;

#if UPRIGHT_EMU
/* QEMU's stm32f2xx timer counts at 1 GHz of virtual time; with
 * -icount shift=0 one instruction is 1 ns: TIM2 counts instructions. */
#define CYC_PER_US 1000u
#else
#define CYC_PER_US (STM32_SYSCLK_HZ / 1000000u)
#endif

uint32_t stm32_cycles(void)
{
    HW_POLL();
#if UPRIGHT_EMU
    return STM32_TIM2->CNT;
#else
    return STM32_DWT->CYCCNT;
#endif
}

/* Second bound, independent of the counter: a poll takes at least 4 cycles,
 * so this many iterations exceed the time bound even if the counter were
 * stuck (e.g. DWT not running). */
static uint32_t max_polls(uint32_t us)
{
    return us * (CYC_PER_US / 4u) + 16u;
}

void stm32_delay_us(uint32_t us)
{
    if (us > 1000000u) us = 1000000u;
    const uint32_t t0 = stm32_cycles();
    const uint32_t n = us * CYC_PER_US;
    for (uint32_t k = max_polls(us); k > 0u && (uint32_t)(stm32_cycles() - t0) < n; k--) {
    }
}

int stm32_wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want, uint32_t timeout_us)
{
    if (timeout_us > 1000000u) timeout_us = 1000000u;
    const uint32_t t0 = stm32_cycles();
    const uint32_t n = timeout_us * CYC_PER_US;
    for (uint32_t k = max_polls(timeout_us); k > 0u; k--) {
        if ((*reg & mask) == want) return 1;
        if ((uint32_t)(stm32_cycles() - t0) >= n) break;
    }
    return (*reg & mask) == want;
}

/* Cycle counter first: every bounded wait below depends on it. */
static void time_base_init(void)
{
#if !UPRIGHT_EMU
    STM32_COREDEBUG_DEMCR |= STM32_DEMCR_TRCENA;
    STM32_DWT->CYCCNT = 0u;
    STM32_DWT->CTRL |= STM32_DWT_CTRL_CYCCNTENA;
#endif
    STM32_RCC->APB1ENR |= STM32_RCC_APB1ENR_TIM2;
    (void)STM32_RCC->APB1ENR;
    STM32_TIM2->CR1 = 0u;
#if UPRIGHT_EMU
    STM32_TIM2->PSC = 0u; /* one count per instruction */
#else
    STM32_TIM2->PSC = (2u * STM32_APB1_HZ) / 1000000u - 1u; /* 84 MHz -> 1 MHz */
#endif
    STM32_TIM2->ARR = 0xFFFFFFFFu;
    STM32_TIM2->EGR = STM32_TIM_EGR_UG;
    STM32_TIM2->CR1 = STM32_TIM_CR1_CEN;
}

int stm32_clock_init(void)
{
#if UPRIGHT_EMU
    /* QEMU models no RCC: the core runs at its fixed emulated rate. */
    time_base_init();
    return 1;
#else
    STM32_COREDEBUG_DEMCR |= STM32_DEMCR_TRCENA;
    STM32_DWT->CYCCNT = 0u;
    STM32_DWT->CTRL |= STM32_DWT_CTRL_CYCCNTENA;
    /* At reset the core runs on HSI 16 MHz: bounded waits below run at
     * 16 cycles/us, so the "168 cycles/us" timeouts are ~10x longer (fine). */
    STM32_RCC->APB1ENR |= STM32_RCC_APB1ENR_PWR;
    (void)STM32_RCC->APB1ENR;
    STM32_PWR->CR |= STM32_PWR_CR_VOS;

    STM32_RCC->CR |= STM32_RCC_CR_HSEON;
    int hse = stm32_wait_set(&STM32_RCC->CR, STM32_RCC_CR_HSERDY, STM32_RCC_CR_HSERDY, 5000u);
    uint32_t pllm, src;
    if (hse) {
        pllm = 8u; /* 8 MHz HSE / 8 = 1 MHz VCO input */
        src = STM32_RCC_PLLCFGR_SRC_HSE;
    } else {
        STM32_RCC->CR &= ~STM32_RCC_CR_HSEON;
        pllm = 16u; /* 16 MHz HSI / 16 */
        src = 0u;
    }
    /* VCO 336 MHz, PLLP /2 = 168 MHz SYSCLK, PLLQ /7 = 48 MHz (USB/SDIO).
     * SYSCLK on HSI first: while the PLL drives SYSCLK, PLLON cannot be
     * cleared and PLLCFGR writes are ignored (RM0090 7.3.1, 7.3.2), e.g.
     * when started by the DFU boot loader's :leave; the PLL kept its old
     * setting and every rate (PWM, tick, 1 MHz time base) was wrong. */
    STM32_RCC->CFGR &= ~3u; /* SW = HSI */
    if (!stm32_wait_set(&STM32_RCC->CFGR, STM32_RCC_CFGR_SWS_MASK, 0u, 1000u)) return -1;
    STM32_RCC->CR &= ~STM32_RCC_CR_PLLON;
    if (!stm32_wait_set(&STM32_RCC->CR, STM32_RCC_CR_PLLRDY, 0u, 1000u)) return -1;
    /* fields PLLM[5:0] PLLN[14:6] PLLP[17:16] PLLSRC[22] PLLQ[27:24]; reserved bits kept */
    STM32_RCC->PLLCFGR = (STM32_RCC->PLLCFGR & ~0x0F437FFFu) | pllm | (336u << 6) | (0u << 16) | src | (7u << 24);
    STM32_RCC->CR |= STM32_RCC_CR_PLLON;
    if (!stm32_wait_set(&STM32_RCC->CR, STM32_RCC_CR_PLLRDY, STM32_RCC_CR_PLLRDY, 5000u)) {
        return -1; /* stay on HSI 16 MHz: caller reports it */
    }
    STM32_FLASH->ACR =
        STM32_FLASH_ACR_LATENCY_5WS | STM32_FLASH_ACR_PRFTEN | STM32_FLASH_ACR_ICEN | STM32_FLASH_ACR_DCEN;
    (void)STM32_FLASH->ACR;
    if ((STM32_FLASH->ACR & STM32_FLASH_ACR_LATENCY_MASK) != STM32_FLASH_ACR_LATENCY_5WS) return -1;
    /* bus prescalers first (AHB /1, APB1 /4 = 42 MHz, APB2 /2 = 84 MHz), then the switch */
    STM32_RCC->CFGR = STM32_RCC_CFGR_PPRE1_DIV4 | STM32_RCC_CFGR_PPRE2_DIV2;
    STM32_RCC->CFGR = STM32_RCC_CFGR_PPRE1_DIV4 | STM32_RCC_CFGR_PPRE2_DIV2 | STM32_RCC_CFGR_SW_PLL;
    if (!stm32_wait_set(&STM32_RCC->CFGR, STM32_RCC_CFGR_SWS_MASK, STM32_RCC_CFGR_SWS_PLL, 5000u)) {
        return -1;
    }
    if (hse) STM32_RCC->CR |= STM32_RCC_CR_CSSON; /* HSE failure -> NMI -> motors off */
    time_base_init();
    return hse ? 1 : 0;
#endif
}

void SysTick_Handler(void)
{
    s_ticks++;
}

hal_status_t stm32_tick_init(uint32_t tick_hz)
{
    /* SysTick reload is 24 bits: 168 MHz / 2^24 = 10.01 Hz is the slowest */
    if (tick_hz < 11u || tick_hz > 8000u) return HAL_E_PARAM;
    s_tick_period_cyc = STM32_SYSCLK_HZ / tick_hz; /* <= 15.3 M < 2^24 */
    STM32_SYSTICK->CTRL = 0u;
    STM32_SYSTICK->LOAD = s_tick_period_cyc - 1u;
    STM32_SYSTICK->VAL = 0u;
    STM32_SCB_SHPR3 = (STM32_SCB_SHPR3 & 0x00FFFFFFu) | (0x40u << 24); /* SysTick priority 4 */
    s_ticks = 0u;
    s_ticks_seen = 0u;
    STM32_SYSTICK->CTRL = STM32_SYSTICK_CTRL_ENABLE | STM32_SYSTICK_CTRL_TICKINT | STM32_SYSTICK_CTRL_CLKSOURCE;
    return HAL_OK;
}

void stm32_tick_sync(void)
{
    s_ticks_seen = s_ticks;
}

static uint32_t clk_now_us(void *ctx)
{
    (void)ctx;
#if UPRIGHT_EMU
    return STM32_TIM2->CNT / CYC_PER_US;
#else
    return STM32_TIM2->CNT;
#endif
}

/* Sleeps (WFI) until the next SysTick; bounded by two tick periods.
 * Emulation: the recorded IMU source sets the pace, no wait (as host replay). */
static hal_status_t clk_wait_tick(void *ctx, uint32_t *missed)
{
    (void)ctx;
#if UPRIGHT_EMU
    if (missed) *missed = 0u;
    return HAL_OK;
#else
    const uint32_t t0 = stm32_cycles();
    /* Interrupts masked around the check: a tick arriving between the check
     * and WFI still wakes the core (pending), so no tick is slept through. */
    IRQ_OFF();
    for (uint32_t k = 0u; s_ticks == s_ticks_seen; k++) {
        WFI();
        IRQ_WINDOW();
        if ((uint32_t)(stm32_cycles() - t0) > 2u * s_tick_period_cyc || k > 64u) {
            IRQ_ON();
            if (missed) *missed = 0u;
            return HAL_E_TIMEOUT;
        }
    }
    const uint32_t now = s_ticks;
    IRQ_ON();
    if (missed) *missed = now - s_ticks_seen - 1u;
    s_ticks_seen = now;
    return HAL_OK;
#endif
}

static uint32_t clk_cycles(void *ctx)
{
    (void)ctx;
    return stm32_cycles();
}

const hal_clock_t stm32_hal_clock = {clk_now_us, clk_wait_tick, clk_cycles, 0};
