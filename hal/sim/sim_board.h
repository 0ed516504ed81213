/* SPDX-License-Identifier: Apache-2.0 */
/*
 * sim_board.h — an in-memory hal_board_t for the simulation and the
 * firmware tests: the caller puts the next IMU sample (or an error) in,
 * steps the firmware and reads back what it did to motors, GPIO lines and
 * watchdog. Virtual clock: wait_tick returns at once and reports
 * missed_next missed ticks (then 0). No counter: cycles() returns 0.
 * Records every motor call, incl. non-finite duties (which it clamps to 0).
 * Wheel odometry: board.odometry is NULL (no sensor) until
 * sim_board_enable_odometry(); then read returns the sample put by
 * sim_board_put_odometry() once (HAL_E_AGAIN after), or odo_status when
 * that is not HAL_OK.
 */
#ifndef UPRIGHT_SIM_BOARD_H
#define UPRIGHT_SIM_BOARD_H

#include <stdint.h>
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sim_board {
    /* IMU source */
    hal_imu_sample_t sample;
    int imu_fresh;           /* 1: sample is new (read returns it once) */
    hal_status_t imu_status; /* != HAL_OK: read returns this */
    /* clock */
    uint32_t t_us;
    uint32_t missed_next;
    hal_status_t tick_status;
    uint32_t ticks;
    /* motors */
    float duty[2];
    int enabled;
    uint32_t set_calls, nonfinite_duty, enable_calls, set_while_disabled_nonzero;
    hal_status_t motor_status;
    /* GPIO lines (logical) */
    int gpio[HAL_GPIO_NUM_LINES];
    hal_status_t gpio_read_status;
    /* watchdog */
    int wd_started, wd_caused_reset;
    uint32_t wd_timeout_ms, kicks;
    /* supply */
    float supply_v;
    hal_status_t supply_status;
    /* wheel odometry */
    hal_odometry_sample_t odo;
    int odo_fresh;
    hal_status_t odo_status;
    uint32_t odo_reads;

    hal_imu_t imu;
    hal_motor_t motor;
    hal_clock_t clock;
    hal_watchdog_t watchdog;
    hal_gpio_t gpio_if;
    hal_power_t power;
    hal_odometry_t odometry;
    hal_board_t board;
} sim_board_t;

/* with_power: 1 to fill board.power (supply 48 V), 0 to leave it NULL. */
void sim_board_init(sim_board_t *b, int with_power);
/* Queue a new IMU sample for the next step. */
void sim_board_put_sample(sim_board_t *b, const hal_imu_sample_t *s);
/* Fill board.odometry (counts_per_rev edges per wheel revolution), or
 * leave it NULL again with counts_per_rev 0. */
void sim_board_enable_odometry(sim_board_t *b, uint32_t counts_per_rev);
/* Queue a new odometry reading for the next step. */
void sim_board_put_odometry(sim_board_t *b, const hal_odometry_sample_t *s);

#ifdef __cplusplus
}
#endif
#endif
