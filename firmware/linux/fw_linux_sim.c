/* SPDX-License-Identifier: Apache-2.0 */
/* fw_linux_sim.c — see fw_linux_sim.h. */
#include "fw_linux_sim.h"

#include <math.h>
#include <string.h>

#include "ctl_supervisor.h"

static hal_status_t sim_clk_wait(void *ctx, uint32_t *missed)
{
    fw_linux_sim_t *s = ctx;
    uint32_t m = 0;
    hal_status_t st = s->real->wait_tick(s->real->ctx, &m);
    if (missed) {
        *missed = m;
    }
    if (st != HAL_OK) {
        return st;
    }
    /* One simulated period per tick: missed real deadlines are reported
     * (overruns) but leave no gap in the simulated world's time. */
    {
        s->sway = s->a_sway * s->sway + sqrt(1.0 - s->a_sway * s->a_sway) * 5.0 * sim_rand_normal(&s->rng);
        s->in.tau_rider = s->released ? s->sway : 0.0;
        s->in.enabled = s->enabled;
        s->in.duty[0] = s->enabled ? (double)s->duty[0] : 0.0;
        s->in.duty[1] = s->enabled ? (double)s->duty[1] : 0.0;
        sim_vehicle_step(&s->veh, &s->in, s->dt);
        s->t_us += (uint32_t)(s->dt * 1e6 + 0.5);
    }
    s->ticks++;
    s->fresh = 1;
    return HAL_OK;
}

static uint32_t sim_clk_now(void *ctx)
{
    return ((fw_linux_sim_t *)ctx)->t_us;
}

static uint32_t sim_clk_cycles(void *ctx)
{
    fw_linux_sim_t *s = ctx;
    return s->real->cycles ? s->real->cycles(s->real->ctx) : 0u;
}

static hal_status_t sim_imu_read(void *ctx, hal_imu_sample_t *out)
{
    fw_linux_sim_t *s = ctx;
    if (!s->fresh) {
        return HAL_E_AGAIN;
    }
    sim_imu_sample(&s->imu, &s->veh, &s->in, s->t_us, out);
    s->fresh = 0;
    return HAL_OK;
}

static hal_status_t sim_motor_set(void *ctx, const float duty[2])
{
    fw_linux_sim_t *s = ctx;
    hal_status_t st = HAL_OK;
    for (int i = 0; i < 2; i++) {
        float d = duty[i];
        if (!isfinite(d)) {
            d = 0.0f;
            st = HAL_E_PARAM;
        }
        s->duty[i] = d > 1.0f ? 1.0f : (d < -1.0f ? -1.0f : d);
    }
    return st;
}

static hal_status_t sim_motor_enable(void *ctx, int on)
{
    fw_linux_sim_t *s = ctx;
    s->enabled = on != 0;
    if (!on) {
        s->duty[0] = s->duty[1] = 0.0f;
    }
    return HAL_OK;
}

int fw_linux_sim_init(fw_linux_sim_t *s, float rate_hz, uint64_t seed, const hal_clock_t *real)
{
    if (s == NULL || real == NULL || real->wait_tick == NULL || !(rate_hz >= 1.0f && rate_hz <= 10000.0f)) {
        return -1;
    }
    memset(s, 0, sizeof *s);
    sim_params_t vp;
    sim_imu_params_t ip;
    sim_params_default(&vp);
    sim_imu_params_default(&ip);
    sim_vehicle_init(&s->veh, &vp);
    sim_imu_init(&s->imu, &ip, seed);
    s->dt = 1.0 / (double)rate_hz;
    s->a_sway = exp(-s->dt / 0.3);
    s->rng = seed * 0x2545F4914F6CDD1DULL + 77u;
    s->in.held = 1;
    s->real = real;
    s->imu_if.read = sim_imu_read;
    s->imu_if.ctx = s;
    s->motor_if.set = sim_motor_set;
    s->motor_if.enable = sim_motor_enable;
    s->motor_if.ctx = s;
    s->clock_if.wait_tick = sim_clk_wait;
    s->clock_if.now_us = sim_clk_now;
    s->clock_if.cycles = sim_clk_cycles;
    s->clock_if.ctx = s;
    return 0;
}

void fw_linux_sim_after_step(fw_linux_sim_t *s, uint8_t sup_state)
{
    if (!s->released && sup_state == CTL_SUP_BALANCING) {
        s->released = 1;
        s->in.held = 0;
    }
}

float fw_linux_sim_pitch(const fw_linux_sim_t *s)
{
    return (float)s->veh.s.th;
}

int fw_linux_sim_fallen(const fw_linux_sim_t *s)
{
    return s->veh.fallen;
}
