/* SPDX-License-Identifier: Apache-2.0 */
/*
 * iwdg.c — independent watchdog on the LSI (~32 kHz, RM0090 21). Timeout
 * 1..32000 ms; the prescaler is the smallest that fits a 12-bit reload.
 * Frozen while a debugger halts the core (DBGMCU). A watchdog reset leaves
 * the pins in their reset state: motors off (board pull-downs).
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define LSI_HZ 32000u

static int s_caused = -1;

int stm32_iwdg_caused_reset(void)
{
    if (s_caused < 0) {
        s_caused = (STM32_RCC->CSR & STM32_RCC_CSR_IWDGRSTF) ? 1 : 0;
        STM32_RCC->CSR |= STM32_RCC_CSR_RMVF; /* clear the reset flags */
    }
    return s_caused;
}

static hal_status_t iwdg_start(void *ctx, uint32_t timeout_ms)
{
    (void)ctx;
    if (timeout_ms < 1u || timeout_ms > 32000u) return HAL_E_RANGE;
    (void)stm32_iwdg_caused_reset();
    uint32_t pr = 0u, div = 4u;
    uint32_t rl = (timeout_ms * (LSI_HZ / 1000u)) / div;
    while (rl > 4096u && pr < 6u) {
        pr++;
        div *= 2u;
        rl = (timeout_ms * (LSI_HZ / 1000u)) / div;
    }
    if (rl < 1u) rl = 1u;
    if (rl > 4096u) rl = 4096u;
#if !UPRIGHT_EMU
    STM32_DBGMCU->APB1_FZ |= STM32_DBGMCU_APB1_FZ_IWDG;
#endif
    STM32_IWDG->KR = STM32_IWDG_KEY_START; /* starts the LSI too */
    STM32_IWDG->KR = STM32_IWDG_KEY_UNLOCK;
    STM32_IWDG->PR = pr;
    STM32_IWDG->RLR = rl - 1u;
    /* PVU/RVU: the new values reach the LSI domain within ~5 LSI periods */
    if (!stm32_wait_set(&STM32_IWDG->SR, 3u, 0u, 2000u)) {
#if !UPRIGHT_EMU
        return HAL_E_TIMEOUT;
#endif
    }
    STM32_IWDG->KR = STM32_IWDG_KEY_RELOAD;
    return HAL_OK;
}

static void iwdg_kick(void *ctx)
{
    (void)ctx;
    STM32_IWDG->KR = STM32_IWDG_KEY_RELOAD;
}

static int iwdg_caused_reset(void *ctx)
{
    (void)ctx;
    return stm32_iwdg_caused_reset();
}

const hal_watchdog_t stm32_hal_watchdog = {iwdg_start, iwdg_kick, iwdg_caused_reset, 0};
