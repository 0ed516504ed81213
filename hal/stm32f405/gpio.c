/* SPDX-License-Identifier: Apache-2.0 */
/*
 * gpio.c — enable/fault/stop/LED lines of the reference wiring (board.md).
 * Logical 1 = asserted. Electrical: enable PB0 and LED PB1 active high
 * (push-pull; the board has a pull-down on the driver enable so the
 * driver is off while the MCU is in reset); nFAULT PC0 and the stop button
 * PC1 active low with internal pull-ups (open-drain / switch to ground).
 * Emulation: QEMU 7.2 has no GPIO model (reads 0), so outputs are kept in
 * RAM and inputs read deasserted.
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

void stm32_pin_config(volatile void *port, uint32_t pin, uint32_t mode, uint32_t pull, uint32_t af)
{
    stm32_gpio_t *g = (stm32_gpio_t *)port;
    const uint32_t s2 = pin * 2u;
    g->MODER = (g->MODER & ~(3u << s2)) | (mode << s2);
    g->PUPDR = (g->PUPDR & ~(3u << s2)) | (pull << s2);
    g->OSPEEDR = (g->OSPEEDR & ~(3u << s2)) | (2u << s2); /* fast */
    const uint32_t s4 = (pin & 7u) * 4u;
    g->AFR[pin >> 3] = (g->AFR[pin >> 3] & ~(0xFu << s4)) | (af << s4);
}

#if UPRIGHT_EMU
static int s_out[HAL_GPIO_NUM_LINES];
#endif

hal_status_t stm32_gpio_init(void)
{
    STM32_RCC->AHB1ENR |= STM32_RCC_AHB1ENR_GPIOA | STM32_RCC_AHB1ENR_GPIOB | STM32_RCC_AHB1ENR_GPIOC;
    (void)STM32_RCC->AHB1ENR;
    STM32_GPIOB->BSRR = (1u << (0u + 16u)) | (1u << (1u + 16u)); /* enable, LED low first */
    stm32_pin_config(STM32_GPIOB, 0u, STM32_GPIO_MODE_OUT, STM32_GPIO_PULL_DOWN, 0u);
    stm32_pin_config(STM32_GPIOB, 1u, STM32_GPIO_MODE_OUT, STM32_GPIO_PULL_NONE, 0u);
    stm32_pin_config(STM32_GPIOC, 0u, STM32_GPIO_MODE_IN, STM32_GPIO_PULL_UP, 0u);
    stm32_pin_config(STM32_GPIOC, 1u, STM32_GPIO_MODE_IN, STM32_GPIO_PULL_UP, 0u);
    return HAL_OK;
}

static hal_status_t gpio_write(void *ctx, hal_gpio_line_t line, int value)
{
    (void)ctx;
    uint32_t pin;
    switch (line) {
    case HAL_GPIO_MOTOR_ENABLE:
        pin = 0u;
        break;
    case HAL_GPIO_LED:
        pin = 1u;
        break;
    default:
        return HAL_E_PARAM; /* inputs and unknown lines */
    }
#if UPRIGHT_EMU
    s_out[line] = value ? 1 : 0;
#endif
    STM32_GPIOB->BSRR = value ? (1u << pin) : (1u << (pin + 16u));
    return HAL_OK;
}

static hal_status_t gpio_read(void *ctx, hal_gpio_line_t line, int *value)
{
    (void)ctx;
    if (!value) return HAL_E_PARAM;
    switch (line) {
#if UPRIGHT_EMU
    case HAL_GPIO_MOTOR_ENABLE:
    case HAL_GPIO_LED:
        *value = s_out[line];
        return HAL_OK;
    case HAL_GPIO_MOTOR_FAULT:
    case HAL_GPIO_STOP_BUTTON:
        *value = 0;
        return HAL_OK;
#else
    case HAL_GPIO_MOTOR_ENABLE:
        *value = (int)((STM32_GPIOB->ODR >> 0) & 1u);
        return HAL_OK;
    case HAL_GPIO_LED:
        *value = (int)((STM32_GPIOB->ODR >> 1) & 1u);
        return HAL_OK;
    case HAL_GPIO_MOTOR_FAULT:
        *value = (int)(((STM32_GPIOC->IDR >> 0) & 1u) ^ 1u);
        return HAL_OK;
    case HAL_GPIO_STOP_BUTTON:
        *value = (int)(((STM32_GPIOC->IDR >> 1) & 1u) ^ 1u);
        return HAL_OK;
#endif
    default:
        return HAL_E_PARAM;
    }
}

const hal_gpio_t stm32_hal_gpio = {gpio_write, gpio_read, 0};
