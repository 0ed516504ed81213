/* SPDX-License-Identifier: Apache-2.0 */
/*
 * motor.c — TIM1 complementary PWM for the two wheel H-bridges (RM0090 17).
 *
 * Locked anti-phase: wheel 0 = CH1 (PA8) / CH1N (PB13), wheel 1 = CH2 (PA9)
 * / CH2N (PB14); each pair drives both legs of its H-bridge in opposition,
 * so compare = (1 + duty) / 2 of the period and 50 % is zero torque.
 * Centre-aligned 20 kHz, dead time 500 ns on every edge (DTG), break input
 * BKIN (PB12, active low: driver nFAULT / emergency-stop chain) clears MOE
 * in hardware within one timer clock, and AOE is off so only software can
 * re-enable. With MOE = 0 and OSSI = 1 all outputs sit at their idle level
 * (OISx = OISxN = 0: low = every gate off). The gate-driver enable PB0 is
 * dropped with it. Motors start disabled.
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define PWM_ARR (STM32_SYSCLK_HZ / (2u * STM32_PWM_HZ)) /* TIM1 at 168 MHz, centre-aligned */
#define PWM_MID (PWM_ARR / 2u)
#define PWM_DTG ((STM32_DEADTIME_NS * (STM32_SYSCLK_HZ / 1000000u)) / 1000u)
_Static_assert(PWM_ARR == 4200u && PWM_ARR <= 0xFFFFu, "TIM1 period");
_Static_assert(PWM_DTG >= 1u && PWM_DTG <= 127u, "dead time must fit DTG[6:0] (DT = DTG x tDTS)");

static volatile uint8_t s_enabled; /* volatile: written and read by the break interrupt too */
static volatile uint8_t s_tripped; /* a break removed the drive while enabled */

void stm32_motor_kill(void)
{
    STM32_TIM1->BDTR &= ~STM32_TIM_BDTR_MOE;
    STM32_GPIOB->BSRR = 1u << (0u + 16u); /* gate-driver enable low */
    s_enabled = 0u;
#if UPRIGHT_EMU
    stm32_emu_motor_off();
#endif
}

/* Break input fired (hardware already cleared MOE): record it, drop enable.
 * BIF cannot be cleared while BKIN is still active (RM0090 17.4.5), so the
 * interrupt is masked here (BIE off, back on in enable(1)); otherwise it
 * would re-enter for as long as the stop chain is open and starve the step
 * until the watchdog resets the MCU. */
void TIM1_BRK_TIM9_IRQHandler(void)
{
    s_tripped = (uint8_t)(s_tripped | s_enabled);
    stm32_motor_kill();
    STM32_TIM1->DIER &= ~STM32_TIM_DIER_BIE;
    STM32_TIM1->SR = ~STM32_TIM_SR_BIF;
}

hal_status_t stm32_motor_init(void)
{
    STM32_RCC->APB2ENR |= STM32_RCC_APB2ENR_TIM1;
    (void)STM32_RCC->APB2ENR;
    /* not stm32_motor_kill(): its BDTR write would freeze LOCK at 0 (LOCK
     * is taken from the first BDTR write after reset, RM0090 17.4.18);
     * MOE is 0 from reset anyway */
    STM32_GPIOB->BSRR = 1u << (0u + 16u); /* gate-driver enable low (s_enabled is 0 from reset) */
#if !UPRIGHT_EMU
    /* A debugger halt stops the step and freezes the IWDG (iwdg.c): without
     * this the PWM would go on at the last duty for as long as the core is
     * halted. With it the outputs are disabled as if MOE were 0 (RM0090
     * 38.16.2) and, OSSI = 1, driven to their idle level. */
    STM32_DBGMCU->APB2_FZ |= STM32_DBGMCU_APB2_FZ_TIM1;
#endif
    STM32_TIM1->CR1 = STM32_TIM_CR1_CMS_CENTER1 | STM32_TIM_CR1_ARPE;
    STM32_TIM1->PSC = 0u;
    STM32_TIM1->ARR = PWM_ARR;
    STM32_TIM1->RCR = 1u; /* update once per PWM period */
    STM32_TIM1->CCMR1 =
        STM32_TIM_CCMR_OC1M_PWM1 | STM32_TIM_CCMR_OC1PE | STM32_TIM_CCMR_OC2M_PWM1 | STM32_TIM_CCMR_OC2PE;
    STM32_TIM1->CCR1 = PWM_MID;
    STM32_TIM1->CCR2 = PWM_MID;
    STM32_TIM1->CCER = STM32_TIM_CCER_CC1E | STM32_TIM_CCER_CC1NE | STM32_TIM_CCER_CC2E | STM32_TIM_CCER_CC2NE;
    /* dead time: tDTS = 1/168 MHz = 5.95 ns; DTG[7] = 0 -> DT = DTG * tDTS.
     * LOCK level 3 in the same (first) write: until the next reset no stray
     * write can change the dead time, break enable/polarity, AOE, idle
     * levels, OSSI/OSSR, output polarity or PWM mode; MOE stays writable. */
    STM32_TIM1->BDTR = (PWM_DTG & STM32_TIM_BDTR_DTG_MASK) /* 84 x 5.95 ns = 500 ns */ | STM32_TIM_BDTR_OSSI |
                       STM32_TIM_BDTR_OSSR | STM32_TIM_BDTR_BKE | /* BKP = 0: break active low; MOE = 0 */
                       STM32_TIM_BDTR_LOCK3;
    STM32_TIM1->EGR = STM32_TIM_EGR_UG;
    STM32_TIM1->SR = 0u;
    STM32_TIM1->DIER = STM32_TIM_DIER_BIE;
    STM32_NVIC_IPR[STM32_IRQ_TIM1_BRK_TIM9] = 0x00u; /* highest priority */
    STM32_NVIC_ISER[STM32_IRQ_TIM1_BRK_TIM9 >> 5] = 1u << (STM32_IRQ_TIM1_BRK_TIM9 & 31u);
    /* pins: AF1 = TIM1. Before this they are inputs (board pull-downs keep gates off). */
    stm32_pin_config(STM32_GPIOA, 8u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_DOWN, 1u);
    stm32_pin_config(STM32_GPIOA, 9u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_DOWN, 1u);
    stm32_pin_config(STM32_GPIOB, 13u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_DOWN, 1u);
    stm32_pin_config(STM32_GPIOB, 14u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_DOWN, 1u);
    stm32_pin_config(STM32_GPIOB, 12u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_UP, 1u); /* BKIN */
    STM32_TIM1->CR1 |= STM32_TIM_CR1_CEN;
    return HAL_OK;
}

static uint32_t duty_to_ccr(float d)
{
    if (d > 1.0f) d = 1.0f;
    if (d < -1.0f) d = -1.0f;
    /* NOLINTNEXTLINE(bugprone-integer-division): PWM_ARR is the timer's integer reload count by design */
    return (uint32_t)((1.0f + d) * 0.5f * (float)PWM_ARR + 0.5f);
}

static hal_status_t motor_set(void *ctx, const float duty[2])
{
    (void)ctx;
    if (!duty) return HAL_E_PARAM;
    if (duty[0] != duty[0] || duty[1] != duty[1]) { /* NaN: never reaches a gate */
        stm32_motor_kill();
        STM32_TIM1->CCR1 = PWM_MID;
        STM32_TIM1->CCR2 = PWM_MID;
        return HAL_E_PARAM;
    }
    STM32_TIM1->CCR1 = s_enabled ? duty_to_ccr(duty[0]) : PWM_MID;
    STM32_TIM1->CCR2 = s_enabled ? duty_to_ccr(duty[1]) : PWM_MID;
    /* the break removed the drive behind the caller's back: say so */
    return s_tripped ? HAL_E_BUS : HAL_OK;
}

static hal_status_t motor_enable(void *ctx, int on)
{
    (void)ctx;
    if (!on) {
        s_tripped = 0u;
        stm32_motor_kill();
        STM32_TIM1->CCR1 = PWM_MID;
        STM32_TIM1->CCR2 = PWM_MID;
        return HAL_OK;
    }
#if !UPRIGHT_EMU
    /* break input still asserted: hardware would clear MOE again */
    if (!(STM32_GPIOB->IDR & (1u << 12))) {
        stm32_motor_kill();
        return HAL_E_BUS;
    }
#endif
    STM32_TIM1->CCR1 = PWM_MID;
    STM32_TIM1->CCR2 = PWM_MID;
    s_tripped = 0u;
    s_enabled = 1u; /* before MOE: a break from here on is recorded */
    STM32_TIM1->SR = ~STM32_TIM_SR_BIF;
    STM32_TIM1->DIER |= STM32_TIM_DIER_BIE;
    STM32_TIM1->BDTR |= STM32_TIM_BDTR_MOE;
    STM32_GPIOB->BSRR = 1u << 0u; /* gate-driver enable high */
    if (s_tripped) {              /* a break ran between the check and here */
        stm32_motor_kill();
        return HAL_E_BUS;
    }
    return HAL_OK;
}

const hal_motor_t stm32_hal_motor = {motor_set, motor_enable, 0};
