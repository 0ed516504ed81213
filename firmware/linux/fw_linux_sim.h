/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_linux_sim.h — `upright-linux --sim`: the vehicle and IMU simulation
 * (hal/sim, sim_model.h) behind the HAL, so the real firmware step
 * runs on a Linux machine without sensors or motors.
 *
 *   clock  wraps the real loop clock (hal/linux rt loop: deadlines or the
 *          data-ready edge): each tick first waits on the real clock, then
 *          advances the vehicle by one nominal period with the duty the
 *          firmware last set. Missed real ticks are passed on (the firmware
 *          counts them as overruns) but simulated time has no gap: the
 *          simulated world runs at the pace of the ticks that happen.
 *   imu    one sample of the simulated IMU per tick (HAL_E_AGAIN otherwise).
 *   motor  the duty goes to the simulated motors (0 while disabled).
 * The rider holds the vehicle upright until the supervisor reaches
 * BALANCING (fw_linux_sim_after_step), then sways it with a filtered random
 * torque (5 N m 1-sigma, 0.3 s), as in upright-sim's still scenario.
 * Units SI; simulated time in microseconds (wrapping) from 0.
 */
#ifndef UPRIGHT_FW_LINUX_SIM_H
#define UPRIGHT_FW_LINUX_SIM_H

#include <stdint.h>
#include "hal.h"
#include "sim_model.h"

typedef struct fw_linux_sim {
    sim_vehicle_t veh;
    sim_imu_t imu;
    sim_inputs_t in;
    double dt;           /* nominal period [s] */
    double sway, a_sway; /* rider sway state */
    uint64_t rng;
    uint32_t t_us; /* simulated time */
    uint32_t ticks;
    float duty[2];
    int enabled, fresh, released;
    const hal_clock_t *real; /* the real loop clock */
    hal_imu_t imu_if;
    hal_motor_t motor_if;
    hal_clock_t clock_if;
} fw_linux_sim_t;

/* rate_hz: the firmware's step rate; real: the loop clock that paces it. */
int fw_linux_sim_init(fw_linux_sim_t *s, float rate_hz, uint64_t seed, const hal_clock_t *real);
/* After each firmware step: sup_state is fw_snapshot_t.sup_state. */
void fw_linux_sim_after_step(fw_linux_sim_t *s, uint8_t sup_state);
/* True pitch [rad] and 1 when the simulated body has fallen over. */
float fw_linux_sim_pitch(const fw_linux_sim_t *s);
int fw_linux_sim_fallen(const fw_linux_sim_t *s);

#endif
