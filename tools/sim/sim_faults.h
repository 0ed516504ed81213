/* SPDX-License-Identifier: Apache-2.0 */
/*
 * sim_faults.h — the fault campaign: one fault at a time injected into the
 * closed-loop simulation while the vehicle balances, and what the firmware
 * did about it.
 *
 * Each scenario runs the real fw_app_step() and the real CAN telemetry
 * (tlm.c on an in-memory bus) on the simulated vehicle (sim_model.h,
 * sim_board.h). The rider stands on it, the firmware arms, and at a seeded
 * random moment 2..4 s after BALANCING began the fault starts and lasts the
 * scenario's dur_s; the run goes on for 4 s after it ends. Nothing is
 * handed to the firmware that a vehicle would not know: it gets the IMU,
 * hall sensors, lines, supply and CAN frames of the simulated board only.
 *
 * Expected outcome per scenario (fx_outcome_t):
 *   RIDE     the vehicle keeps balancing (the fault may go unnoticed);
 *   DEGRADE  it keeps balancing and the firmware shows it noticed (a fusion
 *            or odometry flag, a counter, a refused command);
 *   STOP     the supervisor stops (motors off).
 *
 * Observed per run (fx_result_t): the outcome; detection time (first step
 * after the fault began in which the firmware shows it: a fusion status
 * flag that was clear before, a supervisor state change, an odometry,
 * deadline or CAN counter moving, a refused command); time to motors off
 * after detection; the steps from the supervisor leaving BALANCING to the
 * motors being off; the largest |fused - true| pitch while balancing from
 * the fault start on; the recovery time (from the fault's end until the
 * status is clean again and the pitch error is back under 0.5 deg).
 *
 * A run passes when: no non-finite value reaches a motor or the telemetry
 * snapshot; every duty stays within ctl.duty_max; every stop disables the
 * motors within one step of the supervisor's decision; the observed outcome
 * is the expected one (DEGRADE also needs a detection); a RIDE or DEGRADE
 * run stays upright (|true pitch| < 15 deg) and BALANCING to the end; and
 * the scenario's own check, where it has one, holds.
 */
#ifndef UPRIGHT_SIM_FAULTS_H
#define UPRIGHT_SIM_FAULTS_H

#include <stdint.h>

#include "hal_imu.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum fx_outcome {
    FX_RIDE = 0,
    FX_DEGRADE = 1,
    FX_STOP = 2
} fx_outcome_t;

typedef struct fx_result {
    int expected, observed; /* fx_outcome_t */
    int pass;
    double t_fault;           /* fault start [s] (simulation time) */
    double detect_s;          /* after the fault start; -1 never */
    double off_s;             /* motors off after the fault start; -1 never */
    uint32_t steps_to_off;    /* from leaving BALANCING to motors off */
    double max_err_deg;       /* largest |fused - true| pitch while balancing */
    double recover_s;         /* after the fault's end; -1 never / n/a */
    double max_abs_pitch_deg; /* true pitch, from the fault start on */
    int stop_reason;          /* CTL_STOP_* at the end */
    uint32_t nonfinite;       /* non-finite duties or snapshot values */
    uint32_t over_limit;      /* duties beyond ctl.duty_max */
    char why[160];            /* first failed condition, "" when it passed */
} fx_result_t;

/* Number of scenarios, and their names / one-line descriptions. */
int fx_count(void);
const char *fx_name(int i);
const char *fx_what(int i);
/* Index of a scenario by name, -1 when there is none. */
int fx_find(const char *name);
const char *fx_outcome_name(int o);
/* Runs scenario i with the given seed (fault moment, noise). 0 when it ran
 * (r->pass says whether it passed), negative on a setup error. */
int fx_run(int i, uint64_t seed, fx_result_t *r);

/* Every IMU sample the firmware is given, in step order, during the runs
 * that follow (a failed read or a dropped sample gives none): upright-faults
 * --trace-dir records them for the emulated MCU. fn NULL: no tap (the
 * default). */
typedef void (*fx_imu_tap_fn)(void *ctx, const hal_imu_sample_t *s);
void fx_set_imu_tap(fx_imu_tap_fn fn, void *ctx);

#ifdef __cplusplus
}
#endif
#endif
