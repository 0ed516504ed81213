/* SPDX-License-Identifier: Apache-2.0 */
/* sim_board.c — see sim_board.h. */
#include "sim_board.h"

#include <string.h>

static int finitef_(float x)
{
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return (u & 0x7F800000u) != 0x7F800000u;
}

static hal_status_t imu_read(void *ctx, hal_imu_sample_t *out)
{
    sim_board_t *b = ctx;
    if (b->imu_status != HAL_OK) {
        return b->imu_status;
    }
    if (!b->imu_fresh) {
        return HAL_E_AGAIN;
    }
    *out = b->sample;
    b->imu_fresh = 0;
    return HAL_OK;
}

static hal_status_t motor_set(void *ctx, const float duty[2])
{
    sim_board_t *b = ctx;
    b->set_calls++;
    for (int i = 0; i < 2; i++) {
        float d = duty[i];
        if (!finitef_(d)) {
            b->nonfinite_duty++;
            d = 0.0f;
        }
        d = d > 1.0f ? 1.0f : (d < -1.0f ? -1.0f : d);
        if (!b->enabled && d != 0.0f) {
            b->set_while_disabled_nonzero++;
        }
        b->duty[i] = d;
    }
    return b->motor_status;
}

static hal_status_t motor_enable(void *ctx, int on)
{
    sim_board_t *b = ctx;
    b->enable_calls++;
    if (b->motor_status != HAL_OK && on) {
        return b->motor_status;
    }
    b->enabled = on != 0;
    if (!on) {
        b->duty[0] = b->duty[1] = 0.0f;
    }
    return b->motor_status;
}

static uint32_t clk_now(void *ctx)
{
    return ((sim_board_t *)ctx)->t_us;
}

static hal_status_t clk_wait(void *ctx, uint32_t *missed)
{
    sim_board_t *b = ctx;
    b->ticks++;
    *missed = b->missed_next;
    b->missed_next = 0;
    return b->tick_status;
}

static uint32_t clk_cycles(void *ctx)
{
    (void)ctx;
    return 0u;
}

static hal_status_t wd_start(void *ctx, uint32_t ms)
{
    sim_board_t *b = ctx;
    b->wd_started = 1;
    b->wd_timeout_ms = ms;
    return HAL_OK;
}

static void wd_kick(void *ctx)
{
    ((sim_board_t *)ctx)->kicks++;
}

static int wd_caused(void *ctx)
{
    return ((sim_board_t *)ctx)->wd_caused_reset;
}

static hal_status_t gpio_write(void *ctx, hal_gpio_line_t line, int value)
{
    sim_board_t *b = ctx;
    if ((unsigned)line >= HAL_GPIO_NUM_LINES) {
        return HAL_E_PARAM;
    }
    b->gpio[line] = value != 0;
    return HAL_OK;
}

static hal_status_t gpio_read(void *ctx, hal_gpio_line_t line, int *value)
{
    sim_board_t *b = ctx;
    if ((unsigned)line >= HAL_GPIO_NUM_LINES) {
        return HAL_E_PARAM;
    }
    if (b->gpio_read_status != HAL_OK) {
        return b->gpio_read_status;
    }
    *value = b->gpio[line];
    return HAL_OK;
}

static hal_status_t power_read(void *ctx, float *v)
{
    sim_board_t *b = ctx;
    *v = b->supply_v;
    return b->supply_status;
}

static hal_status_t odo_read(void *ctx, hal_odometry_sample_t *out)
{
    sim_board_t *b = ctx;
    b->odo_reads++;
    if (b->odo_status != HAL_OK) {
        return b->odo_status;
    }
    if (!b->odo_fresh) {
        return HAL_E_AGAIN;
    }
    *out = b->odo;
    b->odo_fresh = 0;
    return HAL_OK;
}

void sim_board_init(sim_board_t *b, int with_power)
{
    memset(b, 0, sizeof *b);
    b->supply_v = 48.0f;
    b->imu = (hal_imu_t){imu_read, b};
    b->motor = (hal_motor_t){motor_set, motor_enable, b};
    b->clock = (hal_clock_t){clk_now, clk_wait, clk_cycles, b};
    b->watchdog = (hal_watchdog_t){wd_start, wd_kick, wd_caused, b};
    b->gpio_if = (hal_gpio_t){gpio_write, gpio_read, b};
    b->power = (hal_power_t){power_read, b};
    b->board.imu = &b->imu;
    b->board.motor = &b->motor;
    b->board.clock = &b->clock;
    b->board.watchdog = &b->watchdog;
    b->board.gpio = &b->gpio_if;
    b->board.power = with_power ? &b->power : NULL;
    b->board.can = NULL;
    b->odometry = (hal_odometry_t){odo_read, 0u, b};
    b->board.odometry = NULL;
}

void sim_board_enable_odometry(sim_board_t *b, uint32_t counts_per_rev)
{
    b->odometry.counts_per_rev = counts_per_rev;
    b->board.odometry = counts_per_rev ? &b->odometry : NULL;
}

void sim_board_put_odometry(sim_board_t *b, const hal_odometry_sample_t *s)
{
    b->odo = *s;
    b->odo_fresh = 1;
}

void sim_board_put_sample(sim_board_t *b, const hal_imu_sample_t *s)
{
    b->sample = *s;
    b->imu_fresh = 1;
    b->t_us = s->t_us;
}
