/* SPDX-License-Identifier: Apache-2.0 */
/*
 * board.c — bring-up order for the reference board (hal_stm32f405.h):
 * motor outputs off first, then clock, time base, tick, supply, hall
 * sensors, bus, CAN.
 */
#include <stddef.h>
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

hal_status_t stm32_board_init(hal_board_t *b, const hal_bus_t **imu_bus, uint32_t tick_hz, stm32_board_info_t *info)
{
    if (!b || !info) return HAL_E_PARAM;
    stm32_board_info_t inf = {0u, 0u, 0u, 0u, 0u};
    inf.wdg_reset = (uint8_t)stm32_iwdg_caused_reset();
    /* GPIO first so the gate-driver enable is driven low before anything else */
    hal_status_t st = stm32_gpio_init();
    if (st != HAL_OK) return st;
    const int clk = stm32_clock_init();
    if (clk < 0) return HAL_E_TIMEOUT; /* PLL never locked: caller keeps motors off */
    inf.hse_ok = (uint8_t)(clk == 1);
#if UPRIGHT_EMU
    b->motor = 0; /* the caller puts the semihosting sink here */
#else
    st = stm32_motor_init();
    if (st != HAL_OK) return st;
    b->motor = &stm32_hal_motor;
#endif
#if UPRIGHT_EMU
    /* the recorded source sets the pace (wait_tick returns at once); no
     * SysTick interrupts, so they do not disturb the instruction counts */
    (void)tick_hz;
#else
    st = stm32_tick_init(tick_hz);
    if (st != HAL_OK) return st;
#endif
    b->clock = &stm32_hal_clock;
    b->gpio = &stm32_hal_gpio;
    b->watchdog = &stm32_hal_watchdog;
    b->power = NULL;
    b->imu = NULL;
    b->odometry = NULL;          /* emulation: no pads, so no hall sensors */
    b->flash = &stm32_hal_flash; /* parameter store, sectors 10/11 (QEMU: read only) */
#if !UPRIGHT_EMU
    if (stm32_power_init() == HAL_OK) b->power = &stm32_hal_power;
    /* present even when a state is invalid now: the reads then say so
     * (counted by fw_app, which uses its speed model meanwhile) */
    if (stm32_hall_init(&inf.hall_ok) == HAL_OK) b->odometry = &stm32_hal_odometry;
#endif
#if UPRIGHT_EMU
    /* no I2C or CAN model in QEMU 7.2: their waits would only time out */
    b->can = NULL;
    if (imu_bus) *imu_bus = NULL;
#else
    inf.i2c_ok = (uint8_t)(stm32_i2c_init() == HAL_OK);
    if (imu_bus) *imu_bus = &stm32_hal_i2c_bus;
    inf.can_ok = (uint8_t)(stm32_can_init() == HAL_OK);
    b->can = inf.can_ok ? &stm32_hal_can : NULL;
#endif
    *info = inf;
    return HAL_OK;
}
