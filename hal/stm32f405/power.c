/* SPDX-License-Identifier: Apache-2.0 */
/*
 * power.c — battery / motor-bus voltage on ADC1 channel 0 (PA0) through the
 * board's 200k / 10k divider (board.md): V = raw / 4095 * 3.3 V * 21.
 * ADC clock 84 MHz / 4 = 21 MHz, 480-cycle sampling (high-impedance
 * divider), one conversion ~23 us. Non-blocking after the first call:
 * supply_v returns the last finished conversion and starts the next one, so
 * the step never waits for the ADC. HAL_E_TIMEOUT if no conversion ever
 * finishes (bounded first wait).
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define VDDA_V  3.3f
#define DIVIDER 21.0f /* (200k + 10k) / 10k */

static uint8_t s_started;
static float s_last_v;

hal_status_t stm32_power_init(void)
{
    STM32_RCC->APB2ENR |= STM32_RCC_APB2ENR_ADC1;
    (void)STM32_RCC->APB2ENR;
    stm32_pin_config(STM32_GPIOA, 0u, STM32_GPIO_MODE_ANALOG, STM32_GPIO_PULL_NONE, 0u);
    STM32_ADC_CCR = (STM32_ADC_CCR & ~(3u << 16)) | STM32_ADC_CCR_ADCPRE_DIV4;
    stm32_adc_t *a = STM32_ADC1;
    a->CR1 = 0u; /* 12-bit, single channel */
    a->CR2 = STM32_ADC_CR2_ADON;
    a->SMPR2 = (a->SMPR2 & ~7u) | 7u; /* channel 0: 480 cycles */
    a->SQR1 = 0u;                     /* one conversion */
    a->SQR3 = 0u;                     /* channel 0 */
    stm32_delay_us(3u);               /* ADC stabilisation tSTAB */
    s_started = 0u;
    return HAL_OK;
}

static hal_status_t power_supply_v(void *ctx, float *volts)
{
    (void)ctx;
    if (!volts) return HAL_E_PARAM;
    stm32_adc_t *a = STM32_ADC1;
    if (!s_started) {
        a->CR2 |= STM32_ADC_CR2_SWSTART;
        s_started = 1u;
        if (!stm32_wait_set(&a->SR, STM32_ADC_SR_EOC, STM32_ADC_SR_EOC, 100u)) {
            s_started = 0u;
            return HAL_E_TIMEOUT;
        }
    }
    if (a->SR & STM32_ADC_SR_EOC) {
        const uint32_t raw = a->DR & 0xFFFu; /* reading DR clears EOC */
        s_last_v = (float)raw * (VDDA_V * DIVIDER / 4095.0f);
        a->CR2 |= STM32_ADC_CR2_SWSTART; /* next one, read by the next step */
    }
    *volts = s_last_v;
    return HAL_OK;
}

const hal_power_t stm32_hal_power = {power_supply_v, 0};
