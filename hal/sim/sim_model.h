/* SPDX-License-Identifier: Apache-2.0 */
/*
 * sim_model.h — vehicle and IMU model for the closed-loop simulation
 * (HAL backend hal/sim, library upright_hal_sim: plain C, double precision,
 * host/Linux code, never on the MCU path).
 *
 * Vehicle: planar two-wheeled inverted pendulum with a rider, plus yaw.
 *   Generalised coordinates: x (travel along the ground, m), theta (body
 *   pitch from the true vertical, rad, + = leaning forward), psi (heading).
 *   Body (frame + rider) mass M, COM l above the axle, inertia J_b about its
 *   COM; wheels (both) mass m_w, inertia J_w, radius r, track W; slip-free
 *   rolling; ground slope alpha (+ = uphill ahead). Lagrange equations:
 *     (m_w + J_w/r^2 + M) x'' + M l cos(theta+alpha) theta'' - M l sin(theta+alpha) theta'^2
 *         + (M + m_w) g sin(alpha) = (tauL + tauR)/r + F_push
 *     M l cos(theta+alpha) x'' + (J_b + M l^2) theta'' - M (g + z'') l sin(theta)
 *         = -(tauL + tauR) + tau_rider + F_push h_push cos(theta)
 *     J_z psi'' = (tauR - tauL) W / (2 r) - c_yaw psi'
 *   Motors: current-mode drivers, torque = duty * tau_max per wheel, first-
 *   order current loop (tau_lag_s), limited by back-EMF: no driving torque
 *   beyond the no-load speed w0. Wheels in the air (pick-up): each wheel
 *   spins freely (J_w/2), the body is held by a hand (stiff spring/damper on
 *   pitch towards a carrying tilt) and lifted.
 *   Integrated by RK4 in double with sub-steps (>= 5 per control tick).
 *
 * IMU (at height h_imu above the axle, on the frame, axes = vehicle frame
 *   x forward, y left, z up): gyro = body rate + drift + white noise, drift
 *   per axis eps(t) = C1 (1 - exp(-t/T)) + C2 (the paper's eq. 17);
 *   accelerometer = specific force of the IMU point incl. the lever arm
 *   (tangential, centripetal) and the vehicle's own acceleration, ground
 *   vibration, white noise; magnetometer = earth field + a disturbance
 *   proportional to the motor currents, at mag_div-th samples; quantisation
 *   to the LSB and saturation at full scale with over-range flags.
 *   Noise from a seeded xorshift generator: the same seed gives the same run.
 *
 * Hall sensors (sim_hall_t, what hal_odometry.h gives): per wheel the angle
 *   RELATIVE TO THE FRAME, wrel = xd/r -+ psi' W/(2r) - theta' on the
 *   ground (so xd = r (mean wrel + theta')), the free spin when lifted;
 *   integrated per control tick (trapezoid), quantised to counts_per_rev
 *   edges per revolution (default 90: a 15-pole-pair hub motor's three hall
 *   sensors). Speed as a timer-capture driver measures it: one edge spacing
 *   over the time between the last two edges (edge times interpolated
 *   inside the tick), bounded by the time since the last edge when that is
 *   longer (a slowing wheel), 0 after 0.25 s without an edge; times
 *   (1 + noise N(0,1)) for the magnets' placement error.
 *
 * Units SI (m, kg, s, rad, N, N*m), magnetic field uT.
 */
#ifndef UPRIGHT_SIM_MODEL_H
#define UPRIGHT_SIM_MODEL_H

#include <stdint.h>
#include "hal_imu.h"
#include "hal_odometry.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sim_params {
    double g;
    double body_mass, body_com_h, body_inertia; /* M [kg], l [m], J_b [kg m^2] about the COM */
    double wheel_mass, wheel_inertia;           /* both wheels together [kg], [kg m^2] */
    double wheel_radius, track;                 /* r, W [m] */
    double yaw_inertia, yaw_damping;            /* J_z [kg m^2], c_yaw [N m s] */
    double tau_max;                             /* per wheel at duty 1 [N m] */
    double w0;                                  /* no-load wheel speed [rad/s] */
    double tau_stall;                           /* back-EMF line: tau <= tau_stall (1 - w/w0) [N m] */
    double tau_lag_s;                           /* current loop time constant [s] */
    double push_h;                              /* height of the rider's hips above the axle [m] */
    double slope;                               /* alpha [rad] */
    double substeps;                            /* RK4 sub-steps per control tick (>= 5) */
} sim_params_t;

typedef struct sim_imu_params {
    double h_imu;                                  /* IMU height above the axle [m] */
    double gyr_noise, acc_noise;                   /* white noise, 1-sigma per sample [rad/s], [m/s^2] */
    double mag_noise;                              /* [uT] */
    double drift_c1[3], drift_c2[3], drift_tau[3]; /* eq. 17 [rad/s], [rad/s], [s] */
    double gyr_lsb, acc_lsb, mag_lsb;              /* quantisation step */
    double gyr_fs, acc_fs, mag_fs;                 /* full scale (saturation) */
    double mag_earth[3];                           /* ENU field [uT] */
    double mag_per_nm;                             /* motor disturbance [uT per N m of motor torque] */
    int mag_div;                                   /* magnetometer every mag_div-th sample */
} sim_imu_params_t;

typedef struct sim_state {
    double x, xd, th, thd, psi, psid;
    double tau[2];   /* actual motor torque per wheel [N m] */
    double wspin[2]; /* wheel speeds when in the air [rad/s] */
    double z, zd;    /* lift height [m] */
} sim_state_t;

/* External inputs held over one control tick. */
typedef struct sim_inputs {
    double duty[2];    /* motor duty (0 when disabled) */
    int enabled;       /* motor outputs enabled */
    double f_push;     /* horizontal push at push_h [N] */
    double tau_rider;  /* rider sway torque on the body [N m] */
    double z_acc;      /* vertical ground acceleration (vibration) [m/s^2] */
    int held;          /* 1: body held upright (before release) */
    int lifted;        /* 1: wheels in the air, held by a hand */
    double hand_pitch; /* pitch the hand holds when lifted [rad] */
    double lift_acc;   /* vertical acceleration of the hand [m/s^2] */
} sim_inputs_t;

typedef struct sim_vehicle {
    sim_params_t p;
    sim_state_t s;
    double t;
    double xdd, thdd; /* last accelerations (for the IMU) */
    int fallen;       /* body hit the ground (|theta| > 75 deg) */
} sim_vehicle_t;

typedef struct sim_imu {
    sim_imu_params_t p;
    uint64_t rng;
    uint32_t n;
    double last_mag[3];
} sim_imu_t;

void sim_params_default(sim_params_t *p);
void sim_imu_params_default(sim_imu_params_t *p);
void sim_vehicle_init(sim_vehicle_t *v, const sim_params_t *p);
/* Advance by dt [s] with inputs held. */
void sim_vehicle_step(sim_vehicle_t *v, const sim_inputs_t *in, double dt);

void sim_imu_init(sim_imu_t *m, const sim_imu_params_t *p, uint64_t seed);
/* IMU sample of the current vehicle state at time t_us. */
void sim_imu_sample(sim_imu_t *m, const sim_vehicle_t *v, const sim_inputs_t *in, uint32_t t_us, hal_imu_sample_t *out);
/* Gyro drift eq. 17 at time t [s] for axis i. */
double sim_imu_drift(const sim_imu_params_t *p, int axis, double t);

typedef struct sim_hall {
    uint32_t cpr; /* edges per wheel revolution */
    double noise; /* relative 1-sigma speed error */
    uint64_t rng;
    double angle[2];  /* relative wheel angle [rad] */
    double w_prev[2]; /* relative wheel speed at the start of the tick [rad/s] */
    long count[2];    /* edges counted (floor of angle / edge spacing) */
    double t_edge[2]; /* time of the last edge [s] */
    double period[2]; /* time between the last two edges [s], 0 = none yet */
    int dir[2];       /* direction of the last edge (+1 / -1) */
} sim_hall_t;

/* Relative wheel speeds (wheel against frame, + = forward) [rad/s]. */
void sim_hall_wrel(const sim_vehicle_t *v, int lifted, double w[2]);
void sim_hall_init(sim_hall_t *h, const sim_vehicle_t *v, uint32_t cpr, double noise, uint64_t seed);
/* After sim_vehicle_step over [t - dt, t] (lifted: the inputs' lifted flag). */
void sim_hall_update(sim_hall_t *h, const sim_vehicle_t *v, int lifted, double t, double dt);
/* What the odometry driver reports at time t. */
void sim_hall_sample(sim_hall_t *h, double t, uint32_t t_us, hal_odometry_sample_t *out);

/* Deterministic noise: uniform (0,1) and standard normal. */
double sim_rand_uniform(uint64_t *state);
double sim_rand_normal(uint64_t *state);

#ifdef __cplusplus
}
#endif
#endif
