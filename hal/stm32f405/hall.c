/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hall.c — the wheels' hall sensors (hal_odometry.h) on EXTI edges
 * timestamped by TIM2, the free-running 1 MHz counter that is also the
 * hal_clock's now_us (RM0090 9 SYSCFG, 12 EXTI).
 *
 * Pins (board.md): left wheel H1 H2 H3 on PC10 PC11 PC12 (EXTI15_10), right
 * wheel on PC6 PC7 PC8 (EXTI9_5); inputs with pull-ups (open-collector
 * sensors), both edges. One port for all six: each handler reads its
 * wheel's 3-bit state from one IDR read.
 *
 * Why EXTI and not a timer's hall-sensor mode (TIMx TI1 XOR + capture):
 * the XOR input exists once per timer, so two wheels need two timers with
 * three free channel pins each; on the 64-pin package TIM3/TIM4/TIM5/TIM8
 * collide with the gate enable (PB0), I2C1 (PB6/7), CAN1 (PB8) or the supply
 * sense (PA0), or with each other (TIM3 and TIM8 share PC6-PC8), and TIM2,
 * the only 32-bit one free of clashes, is the time base a slave-reset mode
 * would destroy. The capture would not give the direction either: the state
 * must be read from the pins in the interrupt anyway. With EXTI the edge
 * time is TIM2 at handler entry (12 cycles + the handler prologue after the
 * edge, 1 us resolution; delayed by at most a running TIM1-break handler,
 * priority 0, or a read() masking interrupts for a ~40-instruction copy),
 * in the same time base as every other timestamp, with no 16-bit counter
 * to extend. At 45 rad/s (no-load speed) and 90 edges/rev the two wheels
 * give 1300 interrupts/s.
 *
 * Handlers (priority 1: above SysTick, below the break): clear their own
 * pending bits, then take TIM2 and the pins (an edge after the clear pends
 * again), and feed hall_speed_edge. An interrupt storm (a noisy line: 8
 * handler entries in a row closer than the glitch threshold) masks that
 * wheel's lines; the next read() re-enables them and re-synchronises the
 * state (reported as HAL_E_RANGE), so a broken sensor costs at most a few
 * interrupts per step.
 * read(): interrupts off (PRIMASK) for the expiry check and a copy of
 * each wheel's estimator (one at a time, ~40 words), the speed is computed
 * from the copy with interrupts on.
 */
#include "hal_stm32f405.h"
#include "hall_speed.h"
#include "stm32f405_regs.h"

#ifdef STM32_REGS_HOST_TEST
#define IRQ_SAVE()      0u
#define IRQ_RESTORE(pm) ((void)(pm))
#else
static inline uint32_t irq_save(void)
{
    uint32_t pm;
    __asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(pm)::"memory");
    return pm;
}
#define IRQ_SAVE()      irq_save()
#define IRQ_RESTORE(pm) __asm volatile("msr primask, %0" ::"r"(pm) : "memory")
#endif

#define PIN_LEFT  10u /* PC10 PC11 PC12 */
#define PIN_RIGHT 6u  /* PC6 PC7 PC8 */
#define STORM_RUN 8u  /* handler entries in a row closer than min_edge_us */

static const uint32_t s_shift[2] = {PIN_LEFT, PIN_RIGHT};
static hall_speed_t s_hall[2];
static uint32_t s_t_irq[2];          /* handler: time of its last entry */
static uint8_t s_fast[2];            /* handler: entries in a row closer than min_edge_us */
static volatile uint8_t s_masked[2]; /* handler masked the wheel's lines (storm) */
static uint32_t s_seen[2];           /* read(): errors already reported */
static uint32_t s_last_read;
static uint8_t s_read_once, s_ready;

static uint32_t wheel_mask(unsigned w)
{
    return 7u << s_shift[w];
}

static uint32_t wheel_state(unsigned w)
{
    return (STM32_GPIOC->IDR >> s_shift[w]) & 7u;
}

static void on_edges(unsigned w)
{
    const uint32_t mask = wheel_mask(w);
    const uint32_t pr = STM32_EXTI->PR & mask;
    if (!pr) return;     /* pended before an earlier clear */
    STM32_EXTI->PR = pr; /* rc_w1: only this wheel's lines */
    const uint32_t t = STM32_TIM2->CNT;
    const uint32_t state = wheel_state(w);
    if ((uint32_t)(t - s_t_irq[w]) < s_hall[w].min_edge_us) {
        if (++s_fast[w] >= STORM_RUN) {
            STM32_EXTI->IMR &= ~mask;
            s_masked[w] = 1u;
        }
    } else {
        s_fast[w] = 0u;
    }
    s_t_irq[w] = t;
    (void)hall_speed_edge(&s_hall[w], t, state);
}

void EXTI15_10_IRQHandler(void)
{
    on_edges(0u);
}

void EXTI9_5_IRQHandler(void)
{
    on_edges(1u);
}

hal_status_t stm32_hall_init(uint8_t *states_ok)
{
    hall_speed_config_t c;
    hall_speed_config_default(&c);
    c.counts_per_rev = STM32_HALL_CPR;
    s_ready = 0u;
    for (unsigned w = 0; w < 2u; w++) {
        c.reverse = (uint8_t)((STM32_HALL_REVERSE >> w) & 1u);
        if (hall_speed_init(&s_hall[w], &c) != HAL_OK) return HAL_E_PARAM;
        s_fast[w] = 0u;
        s_masked[w] = 0u;
        s_seen[w] = 0u;
    }
    s_read_once = 0u;
    STM32_RCC->AHB1ENR |= STM32_RCC_AHB1ENR_GPIOC;
    STM32_RCC->APB2ENR |= STM32_RCC_APB2ENR_SYSCFG;
    (void)STM32_RCC->APB2ENR;
    const uint32_t lines = wheel_mask(0u) | wheel_mask(1u);
    STM32_EXTI->IMR &= ~lines;
    for (unsigned w = 0; w < 2u; w++) {
        for (uint32_t k = 0; k < 3u; k++) {
            const uint32_t pin = s_shift[w] + k;
            stm32_pin_config(STM32_GPIOC, pin, STM32_GPIO_MODE_IN, STM32_GPIO_PULL_UP, 0u);
            volatile uint32_t *cr = &STM32_SYSCFG->EXTICR[pin >> 2];
            *cr = (*cr & ~STM32_SYSCFG_EXTICR_LINE(pin)) |
                  STM32_FIELD_PREP(STM32_SYSCFG_EXTICR_LINE(pin), STM32_SYSCFG_EXTICR_PC);
        }
    }
    STM32_EXTI->EMR &= ~lines;
    STM32_EXTI->RTSR |= lines;
    STM32_EXTI->FTSR |= lines;
    STM32_EXTI->PR = lines;
    STM32_NVIC_IPR[STM32_IRQ_EXTI15_10] = STM32_NVIC_PRIO(1u);
    STM32_NVIC_IPR[STM32_IRQ_EXTI9_5] = STM32_NVIC_PRIO(1u);
    STM32_NVIC_ISER[STM32_IRQ_EXTI15_10 >> 5] = 1u << (STM32_IRQ_EXTI15_10 & 31u);
    STM32_NVIC_ISER[STM32_IRQ_EXTI9_5 >> 5] = 1u << (STM32_IRQ_EXTI9_5 & 31u);
    /* lines on first, then the starting state: an edge from here on runs
     * the handler after the restore and sees the newer state */
    const uint32_t pm = IRQ_SAVE();
    STM32_EXTI->IMR |= lines;
    const uint32_t t = STM32_TIM2->CNT;
    uint8_t ok = 1u;
    for (unsigned w = 0; w < 2u; w++) {
        ok &= (uint8_t)(hall_speed_edge(&s_hall[w], t, wheel_state(w)) == HALL_SPEED_SYNC);
        s_t_irq[w] = t - s_hall[w].min_edge_us;
    }
    s_ready = 1u;
    IRQ_RESTORE(pm);
    if (states_ok) *states_ok = ok;
    return HAL_OK;
}

static hal_status_t hall_read(void *ctx, hal_odometry_sample_t *out)
{
    (void)ctx;
    if (!out) return HAL_E_PARAM;
    if (!s_ready) return HAL_E_NODEV;
    const uint32_t now = STM32_TIM2->CNT;
    if (s_read_once && now == s_last_read) return HAL_E_AGAIN;
    s_read_once = 1u;
    s_last_read = now;
    out->t_us = now;
    hal_status_t st = HAL_OK;
    for (unsigned w = 0; w < 2u; w++) {
        hall_speed_t copy;
        const uint32_t pm = IRQ_SAVE();
        if (s_masked[w]) {
            /* storm: lines back on, the state read afresh (an error) */
            const uint32_t mask = wheel_mask(w);
            STM32_EXTI->PR = mask;
            STM32_EXTI->IMR |= mask;
            s_masked[w] = 0u;
            s_fast[w] = 0u;
            hall_speed_resync(&s_hall[w], wheel_state(w));
        }
        hall_speed_expire(&s_hall[w], now);
        copy = s_hall[w];
        IRQ_RESTORE(pm);
        const hal_status_t sw = hall_speed_eval(&copy, now, &s_seen[w], &out->wheel_speed[w], &out->ticks[w]);
        if (sw != HAL_OK) st = sw;
    }
    return st;
}

const hal_odometry_t stm32_hal_odometry = {hall_read, STM32_HALL_CPR, 0};
