/* SPDX-License-Identifier: Apache-2.0 */
/*
 * main.c — the STM32F405 image's main on the real board: board bring-up,
 * then fw_app_step() at the fixed rate, forever. The emulation build
 * (UPRIGHT_EMU=1, QEMU netduinoplus2) has its own main, the QEMU harness
 * in emu_main.c.
 *
 * Real board: ICM-20948 on I2C1, motors on TIM1, CAN telemetry and commands
 * (firmware/telemetry, tlm_fw_hook) on bxCAN1; any start-up failure leaves
 * the motors off and blinks the LED (2 clock, 3 IMU, 4 configuration). The
 * parameter store (flash sectors 10/11, firmware/app/fw_store.h) is loaded
 * before anything else; parameters that fail validation hold FAULT.
 */
#include <stddef.h>
#include <stdint.h>
#include "fw_app.h"
#include "fw_store.h"
#include "hal_stm32f405.h"
#include "icm20948.h"
#include "tlm.h"
#include "tlm_fw_app.h"

static fw_app_t s_app;
static fw_config_t s_cfg;
static hal_board_t s_board;

static icm20948_t s_imu_dev;
static hal_imu_t s_imu;
static tlm_t s_tlm;
static tlm_imu_tap_t s_tap;

/* Motors off for good and the error code on the LED. The watchdog (if
 * fw_app_init already started it) is kept fed in 50 ms slices: a halted
 * start-up is a safe state to stay in, and a watchdog reset loop would
 * never show the code. */
static void halt_blink(uint32_t code)
{
    stm32_motor_kill();
    for (;;) { /* code = number of blinks, then a pause (in 50 ms slices) */
        for (uint32_t k = 0; k < 2u * code + 4u; k++) {
            stm32_hal_gpio.write(0, HAL_GPIO_LED, k < 2u * code && !(k & 1u));
            for (int n = 0; n < 5; n++) {
                stm32_delay_us(50000u);
                stm32_hal_watchdog.kick(stm32_hal_watchdog.ctx);
            }
        }
        stm32_motor_kill();
    }
}

int main(void)
{
    stm32_board_info_t info;
    const hal_bus_t *bus = NULL;
    fw_config_default(&s_cfg);
    /* The parameter store first (memory-mapped reads, no set-up needed):
     * the stored rate programs the tick. FW_STORE_INVALID runs on the
     * defaults, held in FAULT (CTL_STOP_PARAMS) until valid ones are stored. */
    fw_store_status_t sst;
    (void)fw_store_load(&stm32_hal_flash, &s_cfg, &sst);
    if (stm32_board_init(&s_board, &bus, (uint32_t)(s_cfg.rate_hz + 0.5f), &info) != HAL_OK) halt_blink(2u);
    icm20948_config_t ic;
    icm20948_config_default(&ic);
    hal_status_t st = HAL_E_NODEV;
    for (int attempt = 0; attempt < 3 && st != HAL_OK; attempt++) {
        st = icm20948_init(&s_imu_dev, bus, &ic, &stm32_hal_clock);
        if (st != HAL_OK) (void)stm32_i2c_recover();
    }
    if (st != HAL_OK) halt_blink(3u);
    icm20948_bind_imu(&s_imu_dev, &s_imu);
    tlm_imu_tap_init(&s_tap, &s_imu); /* raw-IMU telemetry sees what the step read */
    s_board.imu = &s_tap.imu;
    if (fw_app_init(&s_app, &s_cfg, &s_board) != 0) halt_blink(4u);
    fw_app_set_store(&s_app, &sst);
    /* CAN telemetry and commands (tools/upright.dbc); without CAN it only counts */
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &s_app);
    if (tlm_init(&s_tlm, &tc, &ops, s_board.can) != 0) halt_blink(4u);
    /* the controller receives the command ids only (the stop in its own FIFO) */
    uint16_t cmd_ids[TLM_OFF_ERROR];
    if (s_board.can &&
        stm32_can_set_filter(cmd_ids, (uint32_t)tlm_cmd_ids(tc.base_id, cmd_ids, TLM_OFF_ERROR)) != HAL_OK) {
        halt_blink(4u);
    }
    tlm_set_imu_tap(&s_tlm, &s_tap);
    fw_app_set_telemetry(&s_app, tlm_fw_hook, &s_tlm);
    stm32_tick_sync(); /* start-up time is not a deadline miss */
    for (;;) {
        (void)fw_app_step(&s_app); /* faults are the supervisor's: it disables the motors */
    }
}
