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
 *   - Every kf_decimation samples, the Kalman step: a 6-element error state
 *     (3 attitude errors in the earth frame, 3 gyro drift terms, fusion_kf.h)
 *     is predicted with the drift model of the paper, eq. 18,
 *         eps(k+1) = T/(T+Ts) eps(k) + Ts/(T+Ts) (C1 + C2)   per axis,
 *     then corrected by the low-passed accelerometer (roll, pitch), the
 *     tilt-compensated magnetometer heading (heading only: its gain on roll
 *     and pitch is zero) and, at rest, the low-passed gyro as a direct
 *     observation of the drift. The accelerometer's noise grows with
 *     | |a| - g |; the magnetometer is rejected while its norm or dip angle
 *     leaves the reference learned at initialisation.
 *   - Initialisation from a still period (init_time_s, still as the rest
 *     detector judges it, rest_gyr_th / rest_acc_th): roll and pitch from
 *     the mean accelerometer, yaw from the tilt-compensated mean field, the
 *     drift from the mean gyro. Without a still period it initialises after
 *     init_timeout_s from the accelerometer alone, with zero drift.
 *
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

#ifdef __cplusplus
extern "C" {
#endif

/* Status flags, returned by fusion_step() and fusion_flags(). */
#define FUSION_FLAG_INITIALISING   (1u << 0) /* no attitude yet: waiting for a still period */
/* ACC/MAG_REJECTED give the latest verdict of the Kalman filter's update of
 * that sensor (once per kf_decimation samples); MAG_REJECTED is also set at
 * once for a sample without a valid magnetometer reading, and always in 6D. */
#define FUSION_FLAG_ACC_REJECTED   (1u << 1) /* accelerometer not used (acceleration too large) */
#define FUSION_FLAG_MAG_REJECTED   (1u << 2) /* magnetometer not used (disturbed / missing / 6D) */
#define FUSION_FLAG_SAMPLE_REJECTED (1u << 3) /* whole sample discarded (NaN, inf, over-range, time) */
#define FUSION_FLAG_FAULT          (1u << 4) /* attitude not trustworthy: do not control on it */
#define FUSION_FLAG_AT_REST        (1u << 5) /* rest detected: gyro drift observed directly */
#define FUSION_FLAG_GAP            (1u << 6) /* timestamp gap or missing samples before this one */
#define FUSION_FLAG_STUCK          (1u << 7) /* a sensor repeats bit-identical values for too long */

/* Error codes of fusion_init(). */
#define FUSION_OK          0
#define FUSION_E_SETTINGS (-1)

typedef struct fusion_sample {
    uint32_t t_us;     /* sample time, microseconds, wraps (only differences are used) */
    float gyr[3];      /* rad/s, body frame */
    float acc[3];      /* m/s^2, body frame, specific force */
    float mag[3];      /* uT, body frame; ignored unless mag_valid */
    uint8_t mag_valid; /* 1 when mag[] holds a measurement */
} fusion_sample_t;

/* The float settings, in struct order, with their default and accepted
 * range [lo, hi] (NaN is never accepted): X(name, default, lo, hi) is one
 * float, X3 an array of three (per axis, each element checked). This one
 * list declares the fields, fills fusion_settings_default and drives
 * fusion_settings_check. The defaults are one parameter set, tuned on the
 * BROAD DEV trials (README.md, "Fusion accuracy") and kept physically
 * plausible: rest means < 3.4 deg/s and < 0.6 m/s^2 of deviation from the
 * 0.5 s low-pass.
 *
 *   gyr_noise     process noise of the attitude.
 *   drift_*       the drift model, eqs. 17-18: C1, C2 and the time constant
 *                 T per axis; its random-walk intensity, start-up 1-sigma
 *                 and clamp.
 *   acc_*         accelerometer measurement: acc_dyn_gain is the extra
 *                 variance per (m/s^2)^2 of | |a| - g | (largest since the
 *                 last Kalman step); above acc_reject it is not used;
 *                 acc_tau_s the low-pass of the specific force in the earth
 *                 frame (0: none).
 *   mag_*         magnetometer: heading noise; rejected when |m| leaves the
 *                 reference by mag_norm_tol (fraction) or the dip angle by
 *                 mag_dip_tol; mag_declination east positive (yaw is then to
 *                 true North; 0: to magnetic North).
 *   rest_*        rest detection: |w - lowpass(w)|, |a - lowpass(a)| below
 *                 the thresholds for rest_time_s (0: never at rest); then
 *                 the low-passed gyro observes the drift with noise
 *                 rest_bias_sigma.
 *   init_*        a still period this long (rest_gyr_th, rest_acc_th)
 *                 initialises; after the timeout it initialises anyway
 *                 (accelerometer only, zero drift).
 *   *_range       |component| above this => over-range sample.
 *   stuck_time_s  bit-identical samples this long => stuck sensor (the
 *                 magnetometer: 20x as long).
 *   max_gap_periods  a gap longer than this many periods re-initialises. */
#define FUSION_SETTINGS_FLOATS(X, X3)                                                             \
    X(rate_hz, 500.0f, 20.0f, 4000.0f)          /* nominal sample rate [Hz] */                 \
    X(gyr_noise, 0.0036f, 0.0f, 1.0f)           /* gyro white noise [rad/s per sqrt(Hz)] */    \
    X3(drift_c1, 0.0f, -2.0f, 2.0f)             /* drift model C1 [rad/s] (eq. 17) */           \
    X3(drift_c2, 0.0f, -2.0f, 2.0f)             /* drift model C2 [rad/s] (eq. 17) */           \
    X3(drift_tau_s, 30000.0f, 1e-3f, 1e7f)      /* drift model time constant T [s] */           \
    X(drift_noise, 6.0e-5f, 0.0f, 1.0f)         /* drift random walk [rad/s per sqrt(s)] */     \
    X(drift_init_sigma, 0.03f, 0.0f, 1.0f)      /* 1-sigma of the drift at start [rad/s] */     \
    X(drift_max, 0.2f, 0.0f, 2.0f)              /* |drift| clamp [rad/s] */                     \
    X(acc_sigma, 0.044f, 1e-4f, 10.0f)          /* inclination noise at rest [rad] */           \
    X(acc_dyn_gain, 0.001f, 0.0f, 1e4f)         /* extra variance per (m/s^2)^2 */              \
    X(acc_reject, 150.0f, 0.0f, 200.0f)         /* [m/s^2] */                                   \
    X(acc_tau_s, 2.0f, 0.0f, 100.0f)            /* earth-frame low-pass [s] */                  \
    X(mag_sigma, 0.45f, 1e-4f, 10.0f)           /* heading noise [rad] */                       \
    X(mag_norm_tol, 0.4f, 0.0f, 10.0f)          /* fraction of the reference norm */            \
    X(mag_dip_tol, 3.2f * (FUSION_PI_F / 180.0f), 0.0f, 0.5f) /* [rad] (3.2 deg) */           \
    X(mag_declination, 0.0f, -FUSION_PI_F, FUSION_PI_F) /* east positive [rad] */               \
    X(rest_gyr_th, 0.06f, 0.0f, 10.0f)          /* [rad/s] */                                   \
    X(rest_acc_th, 0.6f, 0.0f, 100.0f)          /* [m/s^2] */                                   \
    X(rest_time_s, 0.7f, 0.0f, 100.0f)          /* [s] */                                       \
    X(rest_bias_sigma, 0.02f, 1e-6f, 1.0f)      /* [rad/s] */                                   \
    X(init_time_s, 0.5f, 0.0f, 60.0f)           /* [s] */                                       \
    X(init_timeout_s, 3.0f, 0.0f, 600.0f)       /* [s] */                                       \
    X(gyr_range, 34.9f, 0.1f, 1000.0f)          /* [rad/s] (2000 deg/s) */                      \
    X(acc_range, 156.9f, 1.0f, 10000.0f)        /* [m/s^2] (16 g) */                            \
    X(mag_range, 4900.0f, 1.0f, 1e6f)           /* [uT] */                                      \
    X(stuck_time_s, 0.2f, 0.0f, 60.0f)          /* [s] */                                       \
    X(max_gap_periods, 50.0f, 1.5f, 1e6f)       /* [periods] */

/* Build option: 1 (default) includes the 3-point RK4 for instantaneous-rate
 * gyro samples (gyr_hold = 0); 0 leaves it out, and fusion_settings_check
 * then refuses gyr_hold = 0. The STM32F405 image builds with 0 (338 B of
 * flash): its IMU delivers decimated mean rates, the gyr_hold = 1 model, and
 * no parameter of the firmware selects 0. Same bits for gyr_hold = 1. */
#ifndef FUSION_RK4_3POINT
#define FUSION_RK4_3POINT 1
#endif

#define FUSION_PI_F 3.14159265358979323846f
#define FUSION_SETTING_FIELD_(name, def, lo, hi) float name;
#define FUSION_SETTING_FIELD3_(name, def, lo, hi) float name[3];

typedef struct fusion_settings {
    FUSION_SETTINGS_FLOATS(FUSION_SETTING_FIELD_, FUSION_SETTING_FIELD3_)
    uint8_t use_mag;          /* 1 = 9D (heading from magnetometer), 0 = 6D; default 1 */
    uint8_t gyr_hold;         /* 1: a gyro sample is the mean rate over the period ending at
                                 its timestamp (MEMS output after on-chip decimation), so the
                                 rate is constant across the RK4 step; 0: samples are
                                 instantaneous rates, RK4 uses w(t), the mean of the two
                                 samples at t+T/2, and w(t+T) (needs FUSION_RK4_3POINT);
                                 default 1 */
    /* Kalman filter rate: the covariance update and the corrections run
     * once every kf_decimation samples (1..16, default 4), their work spread
     * over the samples of the period; RK4 runs on every sample. */
    uint8_t kf_decimation;
} fusion_settings_t;

typedef struct fusion_euler {
    float roll, pitch, yaw;   /* rad; roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2] */
} fusion_euler_t;

/* The filter. Opaque in spirit: read it through the getters below.
 * Integer fields first: on Thumb-2 a word within 124 bytes (a byte within
 * 31) of the object's start loads and stores with a 2-byte instruction. */
typedef struct fusion {
    /* stuck-sensor counts, time and step counts from the settings (kept across fusion_reset) */
    uint32_t n_same_gyr, n_same_acc, n_same_mag;
    uint32_t t_prev_us;
    uint32_t period_us, rest_n, init_n, init_timeout_n, stuck_n, max_bad_n;
    /* everything from here up to s is zeroed by fusion_reset */
    uint32_t mag_fresh;      /* raw_mag_last not yet used by an update */
    uint32_t has_prev, initialised;
    uint32_t last_flags;     /* latest accelerometer/magnetometer verdicts */
    uint32_t n_kf, kf_count; /* Kalman periods done; phase within the period */
    uint32_t flags;
    uint32_t n_init, n_init_mag, n_total, n_rest, n_bad;
    float q[4];              /* attitude, body-to-earth */
    float b[3];              /* gyro drift estimate [rad/s] */
    fusion_cov_t P;          /* error covariance */
    float w[3];              /* drift-corrected rate RK4 used on the last tracked sample [rad/s] */
    float ex[6];             /* pending error-state corrections of this Kalman period */
    float kf_dt;             /* time since the last Kalman time update [s] */
    float kf_rejected_dt;    /* the part of kf_dt covered by rejected samples [s] */
    float acc_dev;           /* max | |a| - g | since the last accelerometer update */
    float gyr_prev[3];       /* previous accepted raw gyro (the 3-point RK4) */
    float acc_lp[3];         /* low-passed specific force, earth frame */
    float rest_gyr[3], rest_acc[3]; /* low-passed raw gyro / acc, body frame */
    float g_ref;             /* gravity norm learned at initialisation [m/s^2] */
    float mag_ref_norm;      /* learned field norm (0: none yet) */
    float mag_ref_sd, mag_ref_cd; /* sin and cos of the learned dip angle */
    float init_sum[3][3];    /* sums over the still window: accelerometer, field, gyro */
    /* zeroed up to here */
    fusion_settings_t s;
    /* derived constants (from settings) */
    float dt;                /* nominal period [s] */
    float k_acc, k_rest;     /* low-pass coefficients */
    float sin_dip_tol;       /* sin(mag_dip_tol) */
    float rest_gyr_th2, rest_acc_th2; /* squared rest thresholds (per-sample test) */
    float gap_max_us;        /* max_gap_periods * period_us */
    /* last samples of the stuck-sensor check (kept across fusion_reset) */
    float raw_gyr_last[3], raw_acc_last[3];
    float raw_mag_last[3];   /* latest valid field sample (also the magnetometer update's) */
} fusion_t;

/* Defaults that work on any MEMS gyro at 100..1000 Hz. */
void fusion_settings_default(fusion_settings_t *s);

/* FUSION_OK when every setting is inside its documented range (NaN never
 * is), FUSION_E_SETTINGS otherwise. */
int fusion_settings_check(const fusion_settings_t *s);

/* Checks the settings and resets the filter to "initialising". */
int fusion_init(fusion_t *f, const fusion_settings_t *s);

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
