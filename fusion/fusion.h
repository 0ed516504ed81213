/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion.h — the attitude fusion core: one public step API.
 *
 * What it does
 *   Turns one IMU sample per call (gyroscope, accelerometer, optional
 *   magnetometer) at a fixed rate into an attitude quaternion, Euler angles
 *   and the gyro drift estimate.
 *   - Every sample: validation (NaN, inf, over-range, time, stuck sensors),
 *     RK4 propagation of the attitude with the drift-corrected gyro,
 *     rest detection, and a low-pass (acc_tau_s) of the specific force
 *     rotated into the earth frame, in which translational accelerations
 *     average out and gravity stays.
 *   - Odometry (optional, fusion_sample_t.wheel_v: the axle's forward speed
 *     over ground): the IMU point's velocity it implies (axle along the
 *     heading, plus the lever arm imu_height along body z) is differenced
 *     and low-passed exactly like the specific force, so the vehicle's own
 *     acceleration (forward, centripetal in turns, the lever-arm terms
 *     h pitch_acc and h pitch_rate^2) is subtracted before the tilt update
 *     with the same bandwidth and delay. Slip and lift (wheel speed that
 *     runs away from the accelerometer's velocity) reject it and suspend
 *     the accelerometer until both agree again (FUSION_FLAG_ODO_*). A
 *     balancing vehicle is never at rest while its odometry is used.
 *   - Every kf_decimation samples, the Kalman step: a 6-element error state
 *     (3 attitude errors in the earth frame, 3 gyro drift terms, fusion_kf.h)
 *     is predicted with the drift model of the paper, eq. 18,
 *         eps(k+1) = T/(T+Ts) eps(k) + Ts/(T+Ts) (C1 + C2)   per axis,
 *     for the model's mean (the estimate takes the mean's change and keeps
 *     its learnt offset from it, a random walk), then corrected by the low-passed accelerometer (roll, pitch), the
 *     tilt-compensated magnetometer heading (heading only: its gain on roll
 *     and pitch is zero) and, at rest, the low-passed gyro as a direct
 *     observation of the drift (at rest: still, and the low-passed gyro
 *     within rest_gyr_th of the drift estimate, so a steady turn is no
 *     rest). The accelerometer's noise grows with | |a| - g | and with the
 *     recent unexplained acceleration (acc_res_gain); the
 *     magnetometer is rejected while its norm or dip angle leaves the
 *     reference learned at initialisation. The drift states learn nothing
 *     while the body turns faster than drift_rate_max.
 *   - Start and restart, also in motion: an attitude from the first valid
 *     sample (tilt from its accelerometer, heading from its field, zero
 *     drift), then a fast-convergence phase of init_timeout_s: the
 *     earth-frame low-pass starts as the running mean of the samples, every
 *     tilt and heading update takes its measurement nearly whole (large
 *     variance added first), the drift learns nothing, and there is no
 *     field reference; at its end the attitude-drift covariance is dropped,
 *     the field reference is learnt through the converged tilt, and
 *     FUSION_FLAG_INITIALISING clears. A still period of init_time_s
 *     (rest_gyr_th / rest_acc_th) ends it at once: roll and pitch from the
 *     mean accelerometer, yaw from the tilt-compensated mean field, the
 *     drift from the mean gyro, as if the phase had not been.

 * Conventions (fixed)
 *   Quaternion: Hamilton, scalar first (w, x, y, z), body-to-earth:
 *   v_earth = q (x) (0, v_body) (x) q*.  Earth frame ENU (x East, y North,
 *   z Up). Kinematics q_dot = 1/2 q (x) (0, w_body).
 *   Euler angles ZYX: yaw about z (0 = body y axis points magnetic North,
 *   positive counter-clockwise seen from above), pitch about the rotated y,
 *   roll about the rotated x.
 *
 * Units and ranges
 *   gyro rad/s, accelerometer m/s^2 (specific force: +9.81 on the up axis at
 *   rest), magnetometer uT (any consistent unit works: only direction and the
 *   norm relative to the learned reference are used), time microseconds in a
 *   wrapping uint32_t. Over-range limits are settings.
 *
 * Properties
 *   C11, single precision, no heap, no OS calls, no libm (see fusion_math.h),
 *   deterministic: the same inputs give the same bits on host and MCU when
 *   built with -ffp-contract=off. All state lives in fusion_t.
 */
#ifndef UPRIGHT_FUSION_H
#define UPRIGHT_FUSION_H

#include <stdint.h>

#include "fusion_kf.h"
#include "hal_status.h"  /* the error convention */
#include "fusion_quat.h" /* fusion_euler_t */

#ifdef __cplusplus
extern "C" {
#endif

/* Status flags, returned by fusion_step() and fusion_flags(). */
/* INITIALISING: not converged yet. The attitude is given from the first
 * valid sample on, but do not control on it: the supervisor arms only once
 * this flag has cleared (a still period of init_time_s, or the end of the
 * fast-convergence phase, init_timeout_s after the first sample). */
#define FUSION_FLAG_INITIALISING    (1u << 0) /* converging: attitude not yet trustworthy */
/* ACC/MAG_REJECTED give the latest verdict of the Kalman filter's update of
 * that sensor (once per kf_decimation samples); MAG_REJECTED is also set at
 * once for a sample without a valid magnetometer reading, and always in 6D. */
#define FUSION_FLAG_ACC_REJECTED    (1u << 1) /* accelerometer not used (acceleration too large) */
#define FUSION_FLAG_MAG_REJECTED    (1u << 2) /* magnetometer not used (disturbed / missing / 6D) */
#define FUSION_FLAG_SAMPLE_REJECTED (1u << 3) /* whole sample discarded (NaN, inf, over-range, time) */
#define FUSION_FLAG_FAULT           (1u << 4) /* attitude not trustworthy: do not control on it */
#define FUSION_FLAG_AT_REST         (1u << 5) /* rest detected: gyro drift observed directly */
#define FUSION_FLAG_GAP             (1u << 6) /* timestamp gap or missing samples before this one */
#define FUSION_FLAG_STUCK           (1u << 7) /* a sensor repeats bit-identical values for too long */
/* Odometry (fusion_sample_t.wheel_v): REJECTED while the wheel speed
 * disagrees with gyro and accelerometer (slip, wheels off the ground): it is
 * then not used, and neither is the accelerometer, until they agree again;
 * USED when this sample's wheel speed compensated the specific force. */
#define FUSION_FLAG_ODO_REJECTED    (1u << 8) /* wheel speed disagrees with the IMU: not used */
#define FUSION_FLAG_ODO_USED        (1u << 9) /* wheel speed used for this sample */

/* Error codes of fusion_settings_check() and fusion_init(). */
#define FUSION_OK           HAL_OK
#define FUSION_E_SETTINGS   HAL_E_RANGE      /* a setting out of its range, or not finite (or a NULL pointer) */
#define FUSION_E_CONSTRAINT HAL_E_CONSTRAINT /* the ranges hold, a joint constraint (FUSION_CONSTRAINTS) does not */

/* A zero-initialised sample has no magnetometer and no odometry reading. */
typedef struct fusion_sample {
    uint32_t t_us;         /* sample time, microseconds, wraps (only differences are used) */
    float gyr[3];          /* rad/s, body frame */
    float acc[3];          /* m/s^2, body frame, specific force */
    float mag[3];          /* uT, body frame; ignored unless mag_valid */
    float wheel_v;         /* forward speed of the axle over ground, m/s, vehicle x; ignored unless
                          wheel_v_valid (|wheel_v| > 100 or non-finite: treated as no reading) */
    uint8_t mag_valid;     /* 1 when mag[] holds a measurement */
    uint8_t wheel_v_valid; /* 1 when wheel_v is a measurement */
} fusion_sample_t;

/* The settings, one line each, in struct order:
 *
 *   X(name, kind, unit, default, lo, hi, id, class, "description")
 *
 *   kind   F32 (float), V3 (float[3], per axis: each element has the
 *          default and the range; ids id, id+1, id+2 for _x, _y, _z) or
 *          U8 (uint8_t, whole numbers)
 *   lo, hi the accepted range, ends included; NaN and inf never pass
 *   id     the parameter id of the firmware's table (fw_params.h, ids
 *          300..399 "fusion."): stable, used by CAN and stored parameters
 *   class  the firmware's change policy (fw_params.h): DISARMED for all,
 *          since a change re-initialises the filter
 *
 * This one list declares the fields, fills fusion_settings_default, drives
 * fusion_settings_check and the firmware's parameter table and README
 * reference. The defaults are one parameter set, tuned on the BROAD DEV
 * trials (README.md, "Fusion accuracy") and kept physically plausible:
 * rest means < 3.4 deg/s and < 0.6 m/s^2 of deviation from the 0.5 s
 * low-pass.
 *
 *   gyr_noise     process noise of the attitude.
 *   drift_*       the drift model, eqs. 17-18: C1, C2 and the time constant
 *                 T per axis; its random-walk intensity, start-up 1-sigma
 *                 and clamp. Eq. 18 moves the model's mean; the estimate
 *                 follows the mean's change and keeps its own offset from it,
 *                 a random walk of intensity drift_noise (what the
 *                 corrections learn, e.g. a temperature drift, is not pulled
 *                 back to C1 + C2).
 *   acc_*         accelerometer measurement: acc_dyn_gain is the extra
 *                 variance per (m/s^2)^2 of | |a| - g | (largest since the
 *                 last Kalman step); acc_res_gain the extra variance per
 *                 (m/s^2)^2 of acc_res, the running mean square (over
 *                 0.5 s) of the horizontal acceleration that nothing
 *                 explains and that tilts the low-pass: with odometry in use,
 *                 the slip observer's disagreement (wheels minus integrated
 *                 specific force, m/s) over its 0.25 s pull, per Kalman
 *                 period; without, the earth-frame specific force's
 *                 horizontal deviation from its low-pass, per sample (0: off,
 *                 the default; the firmware's vehicle configuration sets
 *                 it). The variance is
 *                     acc_sigma^2 (1 + acc_dyn_gain dev^2) + acc_res_gain acc_res,
 *                 never below acc_sigma^2 (acc_res is a low-pass of squares
 *                 of finite, validated values: >= 0 and finite). Above
 *                 acc_reject the accelerometer is not used; acc_tau_s the
 *                 low-pass of the specific force in the earth frame (0: none).
 *   mag_*         magnetometer: heading noise; rejected when |m| leaves the
 *                 reference by mag_norm_tol (fraction) or the dip angle by
 *                 mag_dip_tol; mag_declination east positive (yaw is then to
 *                 true North; 0: to magnetic North).
 *   rest_*        rest detection: |w - lowpass(w)|, |a - lowpass(a)| below
 *                 the thresholds for rest_time_s (0: never at rest); then
 *                 the low-passed gyro observes the drift with noise
 *                 rest_bias_sigma.
 *   init_*        the attitude starts at the first valid sample (tilt from
 *                 its accelerometer, heading from its magnetometer) and
 *                 converges; a still period of init_time_s (rest_gyr_th,
 *                 rest_acc_th) re-initialises from its means (drift from the
 *                 mean gyro) and ends the convergence at once; otherwise the
 *                 fast-convergence phase ends init_timeout_s after the
 *                 first sample (see fusion_step).
 *   *_range       |component| above this => over-range sample.
 *   stuck_time_s  bit-identical samples this long => stuck sensor (the
 *                 magnetometer: 20x as long), at least 2 samples; at most
 *                 0.1 s: a frozen gyro must not steer the attitude longer
 *                 than the supervisor's stale-IMU limit (20 ms by default).
 *   max_gap_periods  a gap longer than this many periods re-initialises.
 *   use_mag, gyr_hold, kf_decimation: see their lines. gyr_hold = 0 needs
 *                 FUSION_RK4_3POINT (below).
 *   drift_rate_max   above this body rate [rad/s], and for 1 s after, the
 *                 drift states learn nothing: under fast rotation a gyro's
 *                 scale and cross-axis errors look like drift, and a
 *                 drift estimate that learns them wanders (BROAD trial 21:
 *                 to 9.7 mrad/s off the true drift, which 6D turns into
 *                 heading drift). 1000: always learn.
 *   imu_height    vehicle geometry: the IMU's height above the axle along
 *                 body z, for the lever-arm terms of the odometry
 *                 compensation.
 *   odo_tol       slip / lift: the wheel speed is rejected when the IMU
 *                 point's horizontal velocity it predicts and the one the
 *                 accelerometer integrates (an observer pulled to the wheels
 *                 over 0.25 s) differ by more, for 20 ms; accepted again
 *                 after 0.3 s within odo_tol / 2. */
#define FUSION_SETTINGS(X) \
    X(gyr_noise, F32, "rad/s/sqrt(Hz)", 0.0036f, 0.0f, 1.0f, 300, DISARMED, "gyro white noise") \
    X(drift_c1, V3, "rad/s", 0.0f, -2.0f, 2.0f, 301, DISARMED, "drift model C1 per axis (eq. 17)") \
    X(drift_c2, V3, "rad/s", 0.0f, -2.0f, 2.0f, 304, DISARMED, "drift model C2 per axis (eq. 17)") \
    X(drift_tau_s, V3, "s", 30000.0f, 1e-3f, 1e7f, 307, DISARMED, "drift model time constant T per axis") \
    X(drift_noise, F32, "rad/s/sqrt(s)", 6.0e-5f, 0.0f, 1.0f, 310, DISARMED, "drift random walk") \
    X(drift_init_sigma, F32, "rad/s", 0.03f, 0.0f, 1.0f, 311, DISARMED, "1-sigma of the drift at start") \
    X(drift_max, F32, "rad/s", 0.2f, 0.0f, 2.0f, 312, DISARMED, "|drift| clamp") \
    X(acc_sigma, F32, "rad", 0.044f, 1e-4f, 10.0f, 313, DISARMED, "inclination noise at rest") \
    X(acc_dyn_gain, F32, "1/(m/s^2)^2", 0.001f, 0.0f, 1e4f, 314, DISARMED, \
      "extra variance per (m/s^2)^2 of | |a| - g |") \
    X(acc_res_gain, F32, "rad^2/(m/s^2)^2", 0.0f, 0.0f, 1e4f, 338, DISARMED, \
      "extra variance per (m/s^2)^2 of the unexplained horizontal acceleration's mean square") \
    X(acc_reject, F32, "m/s^2", 150.0f, 0.0f, 200.0f, 315, DISARMED, "| |a| - g | above this: accelerometer not used") \
    X(acc_tau_s, F32, "s", 2.0f, 0.0f, 100.0f, 316, DISARMED, "earth-frame low-pass of the specific force") \
    X(mag_sigma, F32, "rad", 0.45f, 1e-4f, 10.0f, 317, DISARMED, "heading noise") \
    X(mag_norm_tol, F32, "", 0.4f, 0.0f, 10.0f, 318, DISARMED, "field norm tolerance, fraction of the reference") \
    X(mag_dip_tol, F32, "rad", 3.2f * (FUSION_PI_F / 180.0f), 0.0f, 0.5f, 319, DISARMED, \
      "dip angle tolerance (3.2 deg)") \
    X(mag_declination, F32, "rad", 0.0f, -FUSION_PI_F, FUSION_PI_F, 320, DISARMED, "declination, east positive") \
    X(rest_gyr_th, F32, "rad/s", 0.06f, 0.0f, 10.0f, 321, DISARMED, "rest: gyro deviation threshold") \
    X(rest_acc_th, F32, "m/s^2", 0.6f, 0.0f, 100.0f, 322, DISARMED, "rest: accelerometer deviation threshold") \
    X(rest_time_s, F32, "s", 0.7f, 0.0f, 100.0f, 323, DISARMED, "rest after this long (0: never)") \
    X(rest_bias_sigma, F32, "rad/s", 0.02f, 1e-6f, 1.0f, 324, DISARMED, "noise of the drift observation at rest") \
    X(init_time_s, F32, "s", 0.5f, 0.0f, 60.0f, 325, DISARMED, "still period that initialises") \
    X(init_timeout_s, F32, "s", 2.0f, 0.0f, 600.0f, 326, DISARMED, "the fast-convergence phase from the first sample") \
    X(gyr_range, F32, "rad/s", 34.9f, 0.1f, 1000.0f, 327, DISARMED, "gyro over-range (2000 deg/s)") \
    X(acc_range, F32, "m/s^2", 156.9f, 1.0f, 10000.0f, 328, DISARMED, "accelerometer over-range (16 g)") \
    X(mag_range, F32, "uT", 4900.0f, 1.0f, 1e6f, 329, DISARMED, "magnetometer over-range") \
    X(stuck_time_s, F32, "s", 0.02f, 0.0f, 0.1f, 330, DISARMED, "bit-identical samples this long: stuck sensor") \
    X(max_gap_periods, F32, "periods", 50.0f, 1.5f, 1e6f, 331, DISARMED, "a longer gap re-initialises") \
    X(drift_rate_max, F32, "rad/s", 6.0f, 0.0f, 1000.0f, 335, DISARMED, \
      "no drift learning above this body rate, and for 1 s after (1000: always learn)") \
    /* vehicle settings (issue 12): geometry and odometry */ \
    X(imu_height, F32, "m", 0.0f, 0.0f, 2.0f, 336, DISARMED, "IMU height above the axle (odometry lever arm)") \
    X(odo_tol, F32, "m/s", 0.3f, 1e-3f, 10.0f, 337, DISARMED, \
      "slip / lift: wheel and accelerometer velocities this far apart reject the wheel speed") \
    X(use_mag, U8, "", 1u, 0.0f, 1.0f, 332, DISARMED, "1 = 9D (heading from the magnetometer), 0 = 6D") \
    X(gyr_hold, U8, "", 1u, (FUSION_RK4_3POINT ? 0.0f : 1.0f), 1.0f, 333, DISARMED, \
      "1: a gyro sample is the mean rate over its period; 0: instantaneous (3-point RK4)") \
    X(kf_decimation, U8, "samples", 4u, 1.0f, 16.0f, 334, DISARMED, "Kalman step every this many samples")

/* Joint constraints, checked by fusion_settings_check after the ranges:
 * C(name, code, holds, why); code: the firmware reports a failure as
 * ParamStatus 16 + code (fw_params.h; fusion: 60..79, stable). */
#define FUSION_CONSTRAINTS(C) \
    C(init_before_timeout, 60, s->init_time_s < s->init_timeout_s, \
      "a still period as long as the fast-convergence phase can never end it first: the drift would never be " \
      "measured from a still period at start")

/* Build option: 1 (default) includes the 3-point RK4 for instantaneous-rate
 * gyro samples (gyr_hold = 0); 0 leaves it out, and fusion_settings_check
 * then refuses gyr_hold = 0. The STM32F405 image builds with 0 (338 B of
 * flash): its IMU delivers decimated mean rates, the gyr_hold = 1 model, and
 * no parameter of the firmware selects 0. Same bits for gyr_hold = 1. */
#ifndef FUSION_RK4_3POINT
#define FUSION_RK4_3POINT 1
#endif

#define FUSION_PI_F             3.14159265358979323846f
#define FUSION_SETTING_TYPE_F32 float
#define FUSION_SETTING_TYPE_V3  float
#define FUSION_SETTING_TYPE_U8  uint8_t
#define FUSION_SETTING_DIM_F32
#define FUSION_SETTING_DIM_V3 [3]
#define FUSION_SETTING_DIM_U8
#define FUSION_SETTING_FIELD_(name, kind, unit, def, lo, hi, id, cls, desc) \
    FUSION_SETTING_TYPE_##kind name FUSION_SETTING_DIM_##kind;

typedef struct fusion_settings {
    /* The sample rate [Hz], 20..4000, default 500: not in the list above
     * because it is not a tunable of its own: whoever runs the filter sets
     * it (the firmware from its loop rate, sys.rate_hz). */
    float rate_hz;
    FUSION_SETTINGS(FUSION_SETTING_FIELD_)
} fusion_settings_t;

/* The filter. Opaque in spirit: read it through the getters below.
 * Integer fields first: on Thumb-2 a word within 124 bytes (a byte within
 * 31) of the object's start loads and stores with a 2-byte instruction. */
typedef struct fusion {
    /* stuck-sensor counts, time and step counts from the settings (kept across fusion_reset) */
    uint32_t n_same_gyr, n_same_acc, n_same_mag;
    uint32_t t_prev_us;
    uint32_t period_us, rest_n, init_n, conv_n_max, conv_n_min, stuck_n, max_bad_n;
    uint32_t fast_hold; /* Kalman periods without drift learning after fast rotation */
    /* everything from here up to s is zeroed by fusion_reset */
    uint32_t has_prev, initialised;
    uint32_t has_back, t_back_us; /* the last sample (if rejected, n_bad > 0) was behind t_prev_us, at t_back_us */
    uint32_t n_init, n_init_mag, n_total, n_rest, n_bad;
    /* the tracking state: from here up to gyr_prev also zeroed when a still period initialises */
    uint32_t mag_fresh;      /* raw_mag_last not yet used by an update */
    uint32_t last_flags;     /* latest accelerometer/magnetometer/odometry verdicts */
    uint32_t n_kf, kf_count; /* Kalman periods done; phase within the period */
    uint32_t flags;
    uint32_t converging, conv_n; /* fast-convergence phase; tracked samples in it */
    uint32_t fast_n;             /* Kalman periods left without drift learning after fast rotation */
    uint32_t odo_on;             /* the last sample's wheel speed was used (odo_* below are live) */
    uint32_t odo_rej, odo_bad_n, odo_agree_n, odo_rej_n; /* slip detection state, counts */
    float q[4];                                          /* attitude, body-to-earth */
    float b[3];                                          /* gyro drift estimate [rad/s] */
    float drift_m[3];                                    /* the drift model's mean (eq. 18) [rad/s] */
    fusion_cov_t P;                                      /* error covariance */
    float w[3];                   /* drift-corrected rate RK4 used on the last tracked sample [rad/s] */
    float ex[6];                  /* pending error-state corrections of this Kalman period */
    float kf_dt;                  /* time since the last Kalman time update [s] */
    float a_kf[3], a_T;           /* the drift model's factors tau / (tau + T) of the last time update, and T */
    float kf_rejected_dt;         /* the part of kf_dt covered by rejected samples [s] */
    float acc_dev;                /* max | |a| - g | since the last accelerometer update */
    float acc_res;                /* mean square of the unexplained acceleration (acc_res_gain) [(m/s^2)^2] */
    float acc_lp[3];              /* low-passed specific force, earth frame, minus the odometry's acceleration */
    float g_ref;                  /* gravity norm learned at initialisation [m/s^2] */
    float mag_ref_norm;           /* learned field norm (0: none yet) */
    float mag_ref_sd, mag_ref_cd; /* sin and cos of the learned dip angle */
    float odo_u[2];               /* observer: the IMU point's horizontal velocity, earth frame [m/s] */
    float odo_i[2];               /* its integral of the horizontal specific force in this Kalman period [m/s] */
    float odo_w[2];               /* the wheels' horizontal velocity of the IMU point, last sample [m/s] */
    float odo_v[3];               /* the IMU point's velocity of the last sample (odometry or observer) [m/s] */
    float odo_em[2];              /* the wheels' disagreement with the observer, low-passed over 0.5 s [m/s] */
    /* end of the tracking state */
    float gyr_prev[3];              /* previous accepted raw gyro (the 3-point RK4) */
    float rest_gyr[3], rest_acc[3]; /* low-passed raw gyro / acc, body frame */
    float init_sum[3][3];           /* sums over the still window: accelerometer, field, gyro */
    /* zeroed up to here */
    fusion_settings_t s;
    /* derived constants (from settings) */
    float dt;                         /* nominal period [s] */
    float k_acc, k_rest;              /* low-pass coefficients */
    float k_odo;                      /* slip observer's gain per Kalman period (T / (0.25 s + T)) */
    float k_res, k_res_s;             /* acc_res low-pass per Kalman period and per sample (0.5 s) */
    float sin_dip_tol;                /* sin(mag_dip_tol) */
    float rest_gyr_th2, rest_acc_th2; /* squared rest thresholds (per-sample test) */
    float gap_max_us;                 /* max_gap_periods * period_us */
    /* slip detection: persistence, agreement, re-sync [Kalman periods]
     * (here, not with the counts above: so the slip state lies within 124 B) */
    uint32_t odo_bad_max, odo_agree_max, odo_resync_max;
    /* last samples of the stuck-sensor check (kept across fusion_reset) */
    float raw_gyr_last[3], raw_acc_last[3];
    float raw_mag_last[3]; /* latest valid field sample (also the magnetometer update's) */
} fusion_t;

/* Defaults that work on any MEMS gyro at 100..1000 Hz. */
void fusion_settings_default(fusion_settings_t *s);

/* FUSION_OK when every setting is inside its range (NaN never is) and the
 * joint constraints hold; FUSION_E_SETTINGS or FUSION_E_CONSTRAINT
 * otherwise. */
hal_status_t fusion_settings_check(const fusion_settings_t *s);

/* Checks the settings (the error of fusion_settings_check) and resets the
 * filter to "initialising". */
hal_status_t fusion_init(fusion_t *f, const fusion_settings_t *s);

/* Forget the attitude and start initialising again (settings kept). */
void fusion_reset(fusion_t *f);

/* One sample. Call once per sample at the configured rate. Returns the flags. */
uint32_t fusion_step(fusion_t *f, const fusion_sample_t *x);

uint32_t fusion_flags(const fusion_t *f);
void fusion_get_quat(const fusion_t *f, float q[4]);
void fusion_get_euler(const fusion_t *f, fusion_euler_t *e);
void fusion_get_bias(const fusion_t *f, float b[3]);
/* Drift-corrected body rate of the last accepted sample [rad/s]: the rate
 * the attitude was propagated with (the drift estimate before that sample's
 * Kalman correction). 0 until the first sample after initialisation. */
void fusion_get_rate(const fusion_t *f, float w[3]);

#ifdef __cplusplus
}
#endif
#endif
