/* SPDX-License-Identifier: Apache-2.0 */
/*
 * stm32_hall_test.c — host unit test of the STM32F405 hall-sensor driver
 * (hal/stm32f405/hall.c) at the register level: the driver is compiled with
 * STM32_REGS_HOST_TEST, its register blocks are RAM (stm32_test_blocks.c),
 * and the test plays the hardware: it sets TIM2->CNT (the edge time), the
 * GPIOC input pins and the EXTI pending bits, then calls the interrupt
 * handler as the NVIC would.
 *
 * Checks: pins PC6-PC8 / PC10-PC12 inputs with pull-ups and nothing else
 * touched; SYSCFG EXTICR routes exactly those six lines to port C; EXTI
 * both edges, interrupt not event, lines unmasked; NVIC priority 1 and
 * enable for EXTI9_5 (23) and EXTI15_10 (40); each handler clears only its
 * own wheel's pending bits and ignores a spurious entry; speed and ticks
 * of both wheels in both directions against the edge timing (within the
 * 1 us timestamp bound of hall_speed.h), across the TIM2 wrap; timeout to
 * 0; HAL_E_AGAIN for a read in the same microsecond; an invalid state and
 * an interrupt storm reported as HAL_E_RANGE (the storm masks only that
 * wheel's lines, the next read re-enables them); start-up state check.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../common/tcase.h"
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

void stm32_test_blocks_clear(void);

static const uint8_t fwd[6] = {1, 3, 2, 6, 4, 5};
static const uint32_t shift[2] = {10u, 6u}; /* left PC10-12, right PC6-8 */
static uint32_t state_now[2];
static long pos[2]; /* index into fwd */

static uint32_t st_at(long i)
{
    return fwd[((i % 6) + 6) % 6];
}

static void set_pins(void)
{
    uint32_t idr = STM32_GPIOC->IDR & ~((7u << 10) | (7u << 6));
    STM32_GPIOC->IDR = idr | (state_now[0] << 10) | (state_now[1] << 6);
}

/* Wheel w goes to `state` at time t: pins, pending bits of the lines that
 * changed, the handler. Returns the PR value the handler left (RAM keeps
 * what was written: the bits it cleared). */
static uint32_t edge_state(unsigned w, uint32_t t, uint32_t state, uint32_t other_pending)
{
    const uint32_t changed = ((state_now[w] ^ state) & 7u) << shift[w];
    state_now[w] = state;
    set_pins();
    STM32_TIM2->CNT = t;
    STM32_EXTI->PR = changed | other_pending;
    if (w == 0) {
        EXTI15_10_IRQHandler();
    } else {
        EXTI9_5_IRQHandler();
    }
    return STM32_EXTI->PR;
}

static void step(unsigned w, uint32_t t, int dir)
{
    pos[w] += dir;
    const uint32_t pr = edge_state(w, t, st_at(pos[w]), 0u);
    CHECK((pr & ~(7u << shift[w])) == 0u && pr != 0u);
}

static hal_status_t rd(uint32_t t, hal_odometry_sample_t *o)
{
    STM32_TIM2->CNT = t;
    memset(o, 0xA5, sizeof *o);
    return stm32_hal_odometry.read(stm32_hal_odometry.ctx, o);
}

static uint32_t field(uint32_t reg, uint32_t line)
{
    return (reg >> ((line & 3u) * 4u)) & 0xFu;
}

static void init_at(uint32_t left, uint32_t right, uint8_t *ok)
{
    stm32_test_blocks_clear();
    state_now[0] = left;
    state_now[1] = right;
    pos[0] = pos[1] = 0;
    set_pins();
    CHECK(stm32_hall_init(ok) == HAL_OK);
}

static void test_init(void)
{
    hal_odometry_sample_t o;
    CHECK(stm32_hal_odometry.read(0, &o) == HAL_E_NODEV); /* before init */
    stm32_test_blocks_clear();
    /* what other drivers own: must stay */
    STM32_GPIOC->MODER = 0x5u; /* PC0, PC1 as someone set them */
    STM32_GPIOC->PUPDR = 0x5u;
    STM32_SYSCFG->EXTICR[1] = 0x11u; /* lines 4, 5 on port B */
    STM32_SYSCFG->EXTICR[2] = 0x10u; /* line 9 on port B */
    STM32_EXTI->IMR = STM32_EXTI_LINE(0) | STM32_EXTI_LINE(9);
    STM32_EXTI->RTSR = STM32_EXTI_LINE(1);
    STM32_EXTI->EMR = 0xFFFFu;
    state_now[0] = state_now[1] = 1u;
    set_pins();
    uint8_t ok = 9u;
    CHECK(stm32_hall_init(&ok) == HAL_OK);
    CHECK(ok == 1u);
    CHECK(STM32_RCC->APB2ENR & STM32_RCC_APB2ENR_SYSCFG);
    CHECK(STM32_RCC->AHB1ENR & STM32_RCC_AHB1ENR_GPIOC);
    const uint32_t lines = (7u << 10) | (7u << 6);
    int pins_ok = 1;
    for (uint32_t p = 0; p < 16u; p++) {
        const uint32_t mode = (STM32_GPIOC->MODER >> (2u * p)) & 3u, pull = (STM32_GPIOC->PUPDR >> (2u * p)) & 3u;
        if (lines & (1u << p)) {
            pins_ok &= mode == STM32_GPIO_MODE_IN && pull == STM32_GPIO_PULL_UP;
        } else {
            pins_ok &= mode == (p < 2u ? 1u : 0u) && pull == (p < 2u ? 1u : 0u);
        }
    }
    CHECK(pins_ok);
    /* EXTICR: lines 6 7 8 10 11 12 on port C (2), 4 5 9 kept on port B */
    CHECK(field(STM32_SYSCFG->EXTICR[1], 4) == 1u && field(STM32_SYSCFG->EXTICR[1], 5) == 1u);
    CHECK(field(STM32_SYSCFG->EXTICR[1], 6) == 2u && field(STM32_SYSCFG->EXTICR[1], 7) == 2u);
    CHECK(field(STM32_SYSCFG->EXTICR[2], 8) == 2u && field(STM32_SYSCFG->EXTICR[2], 9) == 1u);
    CHECK(field(STM32_SYSCFG->EXTICR[2], 10) == 2u && field(STM32_SYSCFG->EXTICR[2], 11) == 2u);
    CHECK(field(STM32_SYSCFG->EXTICR[3], 12) == 2u && (STM32_SYSCFG->EXTICR[3] & 0xFFF0u) == 0u);
    CHECK(STM32_SYSCFG->EXTICR[0] == 0u);
    CHECK(STM32_EXTI->IMR == (lines | STM32_EXTI_LINE(0) | STM32_EXTI_LINE(9)));
    CHECK(STM32_EXTI->RTSR == (lines | STM32_EXTI_LINE(1)) && STM32_EXTI->FTSR == lines);
    CHECK(STM32_EXTI->EMR == (0xFFFFu & ~lines));                      /* interrupts, not events */
    CHECK(STM32_NVIC_IPR[23] == 0x10u && STM32_NVIC_IPR[40] == 0x10u); /* priority 1 */
    CHECK(STM32_NVIC_IPR[24] == 0x00u);                                /* the break's left alone */
    CHECK(STM32_NVIC_ISER[0] == (1u << 23) && STM32_NVIC_ISER[1] == (1u << 8));
    CHECK(stm32_hal_odometry.counts_per_rev == 90u);
    CHECK(stm32_hal_odometry.read(0, 0) == HAL_E_PARAM);
    /* a sensor missing at start-up (pull-ups: 7) */
    init_at(7u, 1u, &ok);
    CHECK(ok == 0u);
    CHECK(rd(100u, &o) == HAL_E_RANGE);
    CHECK(rd(200u, &o) == HAL_E_RANGE); /* for as long as it lasts */
    init_at(1u, 0u, &ok);
    CHECK(ok == 0u);
}

static void test_speed(void)
{
    uint8_t ok;
    init_at(1u, 1u, &ok);
    hal_odometry_sample_t o;
    CHECK(rd(5u, &o) == HAL_OK);
    CHECK(o.t_us == 5u && o.wheel_speed[0] == 0.0f && o.wheel_speed[1] == 0.0f && o.ticks[0] == 0u && o.ticks[1] == 0u);
    CHECK(rd(5u, &o) == HAL_E_AGAIN); /* same microsecond: nothing new */
    /* left forward at 2000 us per edge (34.9 rad/s), right backward at
     * 9000 us (7.76 rad/s), interleaved in time */
    const double step_rad = 6.283185307179586 / 90.0;
    uint32_t tl = 1000u, tr = 1500u;
    int worst_ok = 1;
    for (int k = 0; k < 300; k++) {
        if (tl <= tr) {
            step(0, tl, +1);
            tl += 2000u;
        } else {
            step(1, tr, -1);
            tr += 9000u;
        }
        const uint32_t tn = (tl < tr ? tl : tr) - 1u; /* just before the next edge */
        if (k < 60) continue;
        CHECK(rd(tn, &o) == HAL_OK);
        const double el = fabs((double)o.wheel_speed[0] - step_rad / 2e-3) / (step_rad / 2e-3);
        const double er = fabs((double)o.wheel_speed[1] + step_rad / 9e-3) / (step_rad / 9e-3);
        worst_ok &= el < 1e-5 && er < 1e-5;
        worst_ok &= o.t_us == tn && o.ticks[0] == (uint32_t)pos[0] && o.ticks[1] == (uint32_t)(int32_t)pos[1];
    }
    CHECK(worst_ok);
    CHECK((int32_t)o.ticks[1] < 0 && (int32_t)o.ticks[0] > 200);
    /* the left wheel stops: 2 pi / 90 / age once late, 0 after 250 ms */
    const uint32_t tlast = tl - 2000u;
    CHECK(rd(tlast + 100000u, &o) == HAL_OK);
    CHECK(fabs((double)o.wheel_speed[0] - step_rad / 0.1) < 1e-4);
    CHECK(rd(tlast + 250000u, &o) == HAL_OK && o.wheel_speed[0] == 0.0f && o.wheel_speed[1] == 0.0f);
    /* a handler entered with nothing pending (NVIC pended before a clear): no sample */
    const uint32_t ticks0 = o.ticks[0];
    state_now[0] = st_at(pos[0] + 1);
    set_pins();
    STM32_EXTI->PR = 0u;
    EXTI15_10_IRQHandler();
    CHECK(rd(tlast + 260000u, &o) == HAL_OK && o.ticks[0] == ticks0);
    state_now[0] = st_at(pos[0]);
    set_pins();
    /* each handler clears only its own lines */
    const uint32_t other = 1u << 7; /* a right-wheel line is pending too */
    pos[0]++;
    const uint32_t pr = edge_state(0, tlast + 270000u, st_at(pos[0]), other);
    CHECK(pr == (((st_at(pos[0]) ^ st_at(pos[0] - 1)) & 7u) << 10));
    pos[1]--;
    const uint32_t pr2 = edge_state(1, tlast + 271000u, st_at(pos[1]), 1u << 11);
    CHECK(pr2 == (((st_at(pos[1]) ^ st_at(pos[1] + 1)) & 7u) << 6));
}

static void test_wrap(void)
{
    uint8_t ok;
    init_at(1u, 1u, &ok);
    hal_odometry_sample_t o;
    uint32_t t = 0xFFFFFFFFu - 20000u;
    const double w = 6.283185307179586 / 90.0 / 1.5e-3;
    int good = 1;
    for (int k = 0; k < 30; k++, t += 1500u) {
        step(0, t, +1);
        step(1, t + 700u, +1);
        if (k < 8) continue;
        good &= rd(t + 1400u, &o) == HAL_OK;
        good &= fabs((double)o.wheel_speed[0] - w) < 1e-5 * w && fabs((double)o.wheel_speed[1] - w) < 1e-5 * w;
    }
    CHECK(good);
    CHECK(t < 30000u); /* the run did cross the wrap */
    CHECK(o.ticks[0] == 30u && o.ticks[1] == 30u);
}

static void test_invalid(void)
{
    uint8_t ok;
    init_at(1u, 1u, &ok);
    hal_odometry_sample_t o;
    uint32_t t = 1000u;
    for (int k = 0; k < 10; k++, t += 3000u) step(0, t, +1);
    CHECK(rd(t, &o) == HAL_OK && o.ticks[0] == 10u);
    /* H1..H3 all high: unplugged connector with pull-ups */
    edge_state(0, t + 100u, 7u, 0u);
    CHECK(rd(t + 200u, &o) == HAL_E_RANGE && o.wheel_speed[0] == 0.0f && o.ticks[0] == 10u);
    CHECK(rd(t + 300u, &o) == HAL_E_RANGE);
    edge_state(0, t + 400u, st_at(pos[0]), 0u); /* plugged back */
    CHECK(rd(t + 500u, &o) == HAL_OK && o.ticks[0] == 10u);
    /* illegal jump: reported once */
    pos[0] += 2;
    edge_state(0, t + 10000u, st_at(pos[0]), 0u);
    CHECK(rd(t + 10100u, &o) == HAL_E_RANGE && o.ticks[0] == 10u);
    CHECK(rd(t + 10200u, &o) == HAL_OK);
    CHECK(o.wheel_speed[1] == 0.0f && o.ticks[1] == 0u); /* the other wheel unaffected */
}

static void test_storm(void)
{
    uint8_t ok;
    init_at(1u, 1u, &ok);
    hal_odometry_sample_t o;
    const uint32_t left = 7u << 10, right = 7u << 6;
    uint32_t t = 1000u;
    /* a noisy H1 line: 20 toggles 5 us apart */
    for (int k = 0; k < 20; k++, t += 5u) {
        if (STM32_EXTI->IMR & left) edge_state(0, t, (k & 1) ? 1u : 3u, 0u);
    }
    CHECK((STM32_EXTI->IMR & left) == 0u);     /* masked after 8 in a row */
    CHECK((STM32_EXTI->IMR & right) == right); /* the other wheel keeps its lines */
    STM32_EXTI->PR = 0u;
    CHECK(rd(t + 1000u, &o) == HAL_E_RANGE);
    CHECK((STM32_EXTI->IMR & left) == left); /* read() turned them back on */
    CHECK(STM32_EXTI->PR == left);           /* after clearing what was pending */
    CHECK(rd(t + 2000u, &o) == HAL_OK);
    /* counting again from the state read at the re-enable */
    CHECK(state_now[0] == 3u); /* where the storm left the pins */
    pos[0] = 1;
    for (int k = 0; k < 10; k++) step(0, t + 3000u + (uint32_t)k * 3000u, +1);
    CHECK(rd(t + 31000u, &o) == HAL_OK);
    const double w = 6.283185307179586 / 90.0 / 3e-3;
    CHECK(fabs((double)o.wheel_speed[0] - w) < 1e-5 * w);
    /* slow legitimate edges never mask: a duplicate entry right after each edge */
    init_at(1u, 1u, &ok);
    t = 1000u;
    for (int k = 0; k < 20; k++, t += 3000u) {
        step(0, t, +1);
        STM32_EXTI->PR = 1u << 10; /* the same edge seen twice */
        STM32_TIM2->CNT = t + 2u;
        EXTI15_10_IRQHandler();
    }
    CHECK((STM32_EXTI->IMR & left) == left);
    CHECK(rd(t, &o) == HAL_OK && o.ticks[0] == 20u);
}

int main(int argc, char **argv)
{
    static const struct tcase cases[] = {
        {"init", test_init},       {"speed", test_speed}, {"wrap", test_wrap},
        {"invalid", test_invalid}, {"storm", test_storm},
    };
    return tcase_main(cases, sizeof cases / sizeof cases[0], argc, argv);
}
