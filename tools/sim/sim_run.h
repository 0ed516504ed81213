/* SPDX-License-Identifier: Apache-2.0 */
/*
 * sim_run.h — closed-loop scenarios: the vehicle + IMU model (sim_model.h)
 * driving the real fw_app_step() through sim_board, with per-scenario
 * metrics. Used by upright-sim and the sim tests.
 *
 * Pitch in the loop (sim_source_t): the firmware's fused pitch (default),
 * or, through fw_config_t.pitch_source, the true pitch and rate, gyro-only
 * (integrated raw gyro, from the fused pitch at arming time) or
 * accelerometer-only (atan2 of the accelerometer; D term from the raw gyro)
 * — the paper's baselines.
 *
 * Timeline of every scenario: the rider holds the vehicle upright from t=0,
 * the firmware gets ARM at t=0, the fusion initialises, the supervisor arms
 * and releases (BALANCING, ~1 s); events start at 2 s or later. The rider
 * sways (filtered random torque, same seed for every pitch source).
 *
 * Metrics (true pitch, evaluation window from t_eval to the end or the stop):
 *   max |pitch| [deg]; ISE = integral (pitch - lean - pitch_eq)^2 dt
 *   [rad^2 s] with lean the operator's lean command and pitch_eq the pitch
 *   that holds the vehicle at a steady speed on the scenario's ground
 *   (0 on level ground; slope alpha: asin((M + m_w) r sin(alpha) / (M l)),
 *   1.40 deg for 5 deg: a vehicle that holds its ground on a slope leans
 *   that much, one that rolls away does too); settling [s] and overshoot [%] for
 *   the lean steps (error to the firmware's pitch set-point, which includes
 *   the speed-loop trim: settled = the first time from which the error
 *   stays within 10 % of the step for 0.5 s; overshoot = largest error
 *   beyond the set-point in the step's direction, in % of the step;
 *   overshoot_cmd the same beyond the commanded lean, for the two steps
 *   out of neutral (on the way back the speed loop brakes by leaning back,
 *   on purpose); worst of the steps) and the push (time from the push until |pitch|
 *   stays within 1 deg to the end); distance = |x_end -
 *   x_release| [m]; stop reason/state codes (ctl_supervisor.h); the
 *   fused pitch error: the fusion's pitch minus the true pitch, RMS and max
 *   [deg] (the estimate, not the control).
 *
 * Wheel odometry: by default the board has hall sensors (sim_hall_t in
 * sim_model.h, 90 edges/rev, 2 % speed error) and the firmware's speed
 * loop uses them (CTL_SPEED_WHEELS); no_odometry = 1 runs the model-only
 * path (ctl.speed_model). odo_fault injects an odometry failure.
 */
#ifndef UPRIGHT_SIM_RUN_H
#define UPRIGHT_SIM_RUN_H

#include <stdint.h>
#include "fusion.h"
#include "sim_model.h"

#ifdef __cplusplus
extern "C" {
#endif

struct fw_config;

typedef enum sim_source {
    SIM_SRC_FUSED = 0,
    SIM_SRC_TRUE = 1,
    SIM_SRC_GYRO = 2,
    SIM_SRC_ACCEL = 3,
    SIM_SRC_COUNT = 4
} sim_source_t;

typedef enum sim_scenario_id {
    SIM_SC_STILL = 0,
    SIM_SC_LEAN,
    SIM_SC_PUSH,
    SIM_SC_SLOPE,
    SIM_SC_ROUGH,
    SIM_SC_SENSOR_FAULTS,
    SIM_SC_PICKUP,
    SIM_SC_SENSOR_DEAD,
    SIM_SC_PICKUP_TILT,
    SIM_SC_TURN,
    SIM_SC_COUNT
} sim_scenario_id_t;

typedef struct sim_metrics {
    double max_pitch_deg;
    double settle_s;          /* -1 when not applicable; 1e9 when it never settled */
    double overshoot_pct;     /* -1 when not applicable */
    double overshoot_cmd_pct; /* lean steps out of neutral: peak beyond the commanded lean, % of the step; -1 n/a */
    double ise;
    double distance_m;
    double max_speed; /* m/s */
    double t_release; /* BALANCING began [s], -1 never */
    double t_stop;    /* motors stopped after balancing [s], -1 never */
    double t_event;   /* scenario event (push, lift, fault) [s], -1 none */
    int stop_reason, final_state, fallen;
    uint32_t nonfinite_cmds;        /* motor set() calls with NaN/inf */
    uint32_t enabled_not_balancing; /* steps with motors enabled while the supervisor was not BALANCING */
    uint32_t steps_to_off;          /* steps from detection (state left BALANCING) to motors disabled */
    double max_abs_duty;
    double yaw_rate_mean; /* SIM_SC_TURN: mean yaw rate over the turn's second half [rad/s] */
    int expect_stop;      /* the scenario must end stopped (pick-up, dead sensor) */
    double final_speed;   /* |ground speed| at the end [m/s] */
    double measured_frac; /* share of the balancing steps with a usable odometry reading (speed loop on it) */
    uint32_t odo_rejects, odo_fallbacks; /* fw_snapshot_t counters at the end */
    int odo_valid_end;                   /* the last step used the wheel sensors */
    /* The estimate's error over the evaluation window: the fusion's own pitch
     * (its quaternion, whatever pitch source the controller gets) minus the
     * true pitch, RMS and largest |error| [deg]. */
    double pitch_err_rms_deg, pitch_err_max_deg;
} sim_metrics_t;

/* Odometry faults (sim_options_t.odo_fault), from odo_fault_s to the end. */
typedef enum sim_odo_fault {
    SIM_ODO_OK = 0,
    SIM_ODO_NAN,   /* wheel speeds NaN */
    SIM_ODO_STUCK, /* the same reading repeated (frozen driver) */
    SIM_ODO_RANGE, /* wheel speed 1e4 rad/s and a tick jump */
    SIM_ODO_ERROR, /* read fails (HAL_E_IO) */
    SIM_ODO_COUNT
} sim_odo_fault_t;

typedef struct sim_options {
    uint64_t seed;
    const char *csv_path; /* NULL: no CSV. Columns, one row per step: t [s], pitch_true_deg,
                             * pitch_est_deg (what the controller got), setpoint_deg, lean_deg,
                             * duty_l, duty_r, state, reason (codes of ctl_supervisor.h), x [m],
                             * v_true, v_est [m/s], motors (enabled), fused_deg (the fusion's
                             * pitch), fusion_flags (FUSION_FLAG_*), odo_valid
                             * (1: a usable wheel-odometry reading: the speed loop is on it) */
    double duration_s;    /* 0: the scenario's own */
    double lean_deg;      /* lean step size (SIM_SC_LEAN) */
    double push_ns;       /* push impulse [N s] (SIM_SC_PUSH) */
    double slope_deg;     /* (SIM_SC_SLOPE) */
    int speed_model;      /* ctl.speed_model for the firmware, -1 = its default */
    int no_odometry;      /* 1: board.odometry NULL (speed from the model only) */
    uint32_t hall_cpr;    /* hall edges per wheel revolution (default 90) */
    double hall_noise;    /* relative speed error, 1-sigma (default 0.02) */
    int odo_fault;        /* sim_odo_fault_t */
    double odo_fault_s;   /* event clock time the fault starts [s] */
    /* Applied to the firmware's configuration after its defaults and the
     * simulated IMU's drift model, before fw_app_init (upright-sim --params:
     * a parameter file); non-zero fails the run (-4). NULL: none. */
    int (*config_hook)(void *ctx, struct fw_config *cfg);
    void *config_ctx;
    const char *trace_path; /* NULL: none. An IMU trace of the run as upright-replay reads it
                             * (trace_csv.h), one row per step: t_s, gyr_x..z, acc_x..z, mag_x..z
                             * (NaN between magnetometer samples), wheel_v [m/s] (what the
                             * firmware measures, r (mean wheel rate + gyro pitch rate); NaN
                             * without a usable hall reading or odometry), then the truth for
                             * scoring only: gt_qw..gt_qz (vehicle attitude, body to ENU),
                             * moving (1 while balancing), gt_pitch_deg, gt_v [m/s],
                             * gt_acc [m/s^2] (axle), gt_yaw_rate [rad/s], lifted, gt_bx..gt_bz
                             * (the gyro's drift, eq. 17 [rad/s]) */
} sim_options_t;

void sim_options_default(sim_options_t *o);
const char *sim_scenario_name(int sc);
const char *sim_scenario_what(int sc);
const char *sim_source_name(int src);
int sim_scenario_expect_stop(int sc);
/* The drift model a user would flash (issue 13): a 10-minute still
 * recording of this simulated IMU from power-on, at rate_hz, fitted per
 * axis by upright-calibrate's eq. 17 fit (tools/calibrate/calib_drift.h);
 * sets fs->drift_c1/c2/tau_s. The firmware in the simulation gets this,
 * never the model's own drift parameters. 0, or -1 when a fit fails. */
int sim_calibrate_drift(const sim_imu_params_t *ip, uint64_t seed, float rate_hz, fusion_settings_t *fs);
/* Runs one scenario; 0 on success, negative on a setup error. */
int sim_run(int scenario, sim_source_t src, const sim_options_t *o, sim_metrics_t *m);

#ifdef __cplusplus
}
#endif
#endif
