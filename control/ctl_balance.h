/* SPDX-License-Identifier: Apache-2.0 */
/*
 * ctl_balance.h — the balance law of a two-wheeled inverted pendulum.
 *
 * What it does
 *   Turns the estimated pitch (rotation about the wheel axle, positive =
 *   leaning forward), the drift-corrected pitch rate from the gyro and the
 *   yaw rate into a signed duty per wheel (-1..1, positive drives forward):
 *     - PD on pitch: tau = kp (pitch - sp) + kd pitch_rate + kff sp.
 *       The D term uses the gyro rate, never a differentiated angle. kff is
 *       the axle torque that holds a steady lean sp (the vehicle then
 *       accelerates at g tan(sp)).
 *     - outer speed loop: the set-point is sp = lean + trim with
 *       trim = -(speed_kp v + speed_ki integral(v)), clamped to trim_max with
 *       anti-windup (the integral is frozen while the trim or the output is
 *       saturated), so the vehicle does not run away. v is the momentum
 *       speed (the model integral below, without the wheels' backward dip
 *       when the body tips forward; the base speed for the BODY model).
 *     - speed estimate without wheel sensors (no hal_board_t.odometry, or
 *       its reading refused: in->wheel_valid 0), by speed_model:
 *       CTL_SPEED_FORCE (0, default): momentum of the whole vehicle,
 *         mass_eff v + body_ml pitch_rate = integral of tau / r dt,
 *         independent of the pitch estimate; blind to external forces (a
 *         slope, a push), which it sees as speed.
 *       CTL_SPEED_BODY (1): angular momentum of the body about the axle,
 *         v = integral(g pitch - tau / body_ml) dt - (body_j / body_ml) pitch_rate,
 *         independent of external forces; drifts with a pitch-estimate
 *         offset (g x offset) and with unmodelled rider torques.
 *       CTL_SPEED_BLEND (2): the FORCE model, corrected towards the
 *         BODY model by a second-order complementary filter with time
 *         constant blend_s, which also learns a constant external
 *         acceleration (a slope): fast motion from the force balance, a
 *         slower roll down a slope, the pitch estimate entering slowly.
 *       CTL_SPEED_FORCE_SLOPE (3): FORCE, plus a constant external
 *         acceleration (slope) learnt from the BODY-FORCE speed difference
 *         beyond slope_deadband, with gain slope_gain: holds on a slope
 *         (sim: 0.5 m instead of rolling away), but a growing fusion pitch
 *         offset beyond the deadband is learnt as a slope too.
 *       In the closed-loop sim FORCE gives the fused pitch the least
 *       influence (BODY/BLEND feed a pitch-estimate offset back into the
 *       speed loop); but FORCE rolls down a slope.
 *       The BODY integral leaks with speed_leak_s (the FORCE one too, when
 *       used alone).
 *     - measured speed (CTL_SPEED_WHEELS, reported in out->speed_source
 *       and by CTL_OUT_MEASURED): used automatically, whatever speed_model
 *       says, in every step where in->wheel_valid is 1 and both wheel
 *       rates are finite (hall sensors / encoders, hal_odometry.h).
 *       Sign convention: wheel_rate is the wheel's speed RELATIVE TO THE
 *       FRAME (+ = forward), so the wheel-centre ground speed is
 *         v = wheel_radius * (mean(wheel_rate) + pitch_rate)
 *       (the frame's own rotation added back; sim model: wrel = xd/r -
 *       theta', independent of the IMU height). The measured momentum
 *       speed v + (body_ml / mass_eff) pitch_rate (what the FORCE model
 *       integrates) corrects the FORCE model in a second-order observer
 *       with time constant wheel_blend_s, which also learns the external
 *       acceleration a (slope, steady push): the hall speed's lag and
 *       quantisation are filtered, fast motion still comes from the force
 *       balance. The speed loop then uses the observer's momentum speed,
 *       plus:
 *         * a set-point feed-forward -k_ext a, k_ext = r mass_eff
 *           (kp / (body_ml g) - 1) / (kp - kff) (the steady state of the
 *           PD law and the body balance): holds on a slope at once;
 *         * position hold: the integral of a measured speed is distance,
 *           with gain wheel_speed_ki instead of speed_ki; it only counts
 *           while the vehicle is parked (|lean| <= 0.002 rad and |speed|
 *           <= 0.2 m/s), and is held while riding, so a ride does not
 *           pull the vehicle back to where it started.
 *       While measured the model integrators follow the observer, and the
 *       speed integral is rescaled by the ratio of the integral gains at
 *       each switch: a fallback to speed_model (wheel_valid 0) is bumpless;
 *       after it the learnt external acceleration fades with speed_leak_s
 *       (in the feed-forward, and in the FORCE model, which it enters).
 *     - steering: differential torque yaw_kp e + yaw_ki integral(e),
 *       e = yaw_rate_cmd - yaw_rate (the integral overcomes tyre scrub; it
 *       is frozen while the differential is limited by the balance headroom).
 *     - output: torque -> duty via torque_per_duty (the duty is a torque
 *       demand: current-mode motor drivers; a voltage-mode bridge would need
 *       back-EMF compensation), saturation to duty_max
 *       (balance has priority over steering), slew limit slew_per_s.
 *     - any NaN/inf input, setting or result gives a zero output and the
 *       CTL_OUT_NONFINITE flag: a non-finite value never reaches a motor.
 *
 * Units: rad, rad/s, N*m, m, m/s, kg, s. Torques: kp, kd, kff act on the total
 * axle torque (both wheels); yaw_kp and torque_per_duty are per wheel.
 * C11, single precision, no heap, no libm.
 */
#ifndef UPRIGHT_CTL_BALANCE_H
#define UPRIGHT_CTL_BALANCE_H

#include <stddef.h>
#include <stdint.h>

#include "ctl_settings.h"

#include "hal_status.h" /* the error convention */

#ifdef __cplusplus
extern "C" {
#endif

/* Error codes (hal_status.h). */
#define CTL_OK           HAL_OK
#define CTL_E_SETTINGS   HAL_E_RANGE      /* a setting out of its range, or not finite */
#define CTL_E_CONSTRAINT HAL_E_CONSTRAINT /* the ranges hold, a joint constraint does not */

/* Output flags */
#define CTL_OUT_SATURATED  (1u << 0) /* the balance torque demand exceeded duty_max */
#define CTL_OUT_TRIM_LIMIT (1u << 1) /* the speed-loop trim is at trim_max */
#define CTL_OUT_NONFINITE  (1u << 2) /* a non-finite value was seen: output forced to 0 */
#define CTL_OUT_SLEW       (1u << 3) /* the slew limit acted on a wheel */
#define CTL_OUT_MEASURED   (1u << 4) /* the speed came from the wheel sensors (CTL_SPEED_WHEELS) */

#define CTL_SPEED_FORCE       0u
#define CTL_SPEED_BODY        1u
#define CTL_SPEED_BLEND       2u
#define CTL_SPEED_FORCE_SLOPE 3u
#define CTL_SPEED_WHEELS      4u /* measured (in->wheel_valid): never a speed_model setting, only a speed_source */

/* The settings (ctl_settings.h says what each column means). Ids
 * 100..199; the classes are the firmware's change policy (fw_params.h):
 * gains and set-point limits LIVE (kp, kd only inside the stable region
 * below), output limits, the vehicle model and the estimators DISARMED. */
#define CTL_BALANCE_SETTINGS(X) \
    X(kp, F32, "N*m/rad", 900.0f, 0.0f, 1e4f, 100, LIVE, "pitch stiffness (total axle torque)") \
    X(kd, F32, "N*m*s/rad", 115.0f, 0.0f, 2e3f, 101, LIVE, "pitch-rate damping, on the gyro rate") \
    X(kff, F32, "N*m/rad", 172.0f, 0.0f, 1e4f, 102, LIVE, "axle torque per rad of set-point (holds a steady lean)") \
    X(speed_kp, F32, "rad/(m/s)", 0.04f, 0.0f, 1.0f, 103, LIVE, "speed loop: set-point trim per m/s") \
    X(speed_ki, F32, "rad/m", 0.004f, 0.0f, 1.0f, 104, LIVE, "speed loop: trim per m of integrated speed") \
    X(trim_max, F32, "rad", 0.12f, 0.0f, 0.35f, 105, LIVE, "|speed-loop trim| limit") \
    X(lean_max, F32, "rad", 0.2f, 0.0f, 0.35f, 106, LIVE, "|operator lean| clamp") \
    X(yaw_kp, F32, "N*m/(rad/s)", 20.0f, 0.0f, 500.0f, 107, LIVE, \
      "steering: torque per wheel per rad/s of yaw-rate error") \
    X(yaw_ki, F32, "N*m/rad", 40.0f, 0.0f, 2000.0f, 120, LIVE, \
      "steering: torque per wheel per rad of integrated error") \
    X(yaw_rate_max, F32, "rad/s", 2.0f, 0.0f, 6.0f, 108, LIVE, "|yaw-rate command| clamp") \
    X(torque_per_duty, F32, "N*m", 60.0f, 0.01f, 1e4f, 109, DISARMED, "torque per wheel at duty 1") \
    X(duty_max, F32, "", 0.95f, 0.05f, 1.0f, 110, DISARMED, "|duty| limit per wheel") \
    X(slew_per_s, F32, "1/s", 40.0f, 0.01f, 1e6f, 111, DISARMED, "max |d duty/dt| per wheel") \
    X(wheel_radius, F32, "m", 0.24f, 0.02f, 1.0f, 112, DISARMED, "wheel radius") \
    X(mass_eff, F32, "kg", 94.0f, 0.1f, 1e4f, 113, DISARMED, "all mass + wheel inertia / r^2 (FORCE model)") \
    X(body_j, F32, "kg*m^2", 95.9f, 0.01f, 1e4f, 117, DISARMED, "body (frame + rider) inertia about the axle") \
    X(body_ml, F32, "kg*m", 78.0f, 0.01f, 1e4f, 114, DISARMED, "body mass x COM height above the axle") \
    X(speed_leak_s, F32, "s", 10.0f, 0.01f, 1e4f, 115, DISARMED, "leak time constant of the speed estimate") \
    X(speed_max, F32, "m/s", 12.0f, 0.1f, 100.0f, 116, DISARMED, "clamp of the speed estimate") \
    X(speed_model, U32, "", CTL_SPEED_FORCE, 0.0f, 3.0f, 118, DISARMED, \
      "model speed: 0 FORCE, 1 BODY, 2 BLEND, 3 FORCE_SLOPE") \
    X(blend_s, F32, "s", 3.0f, 0.1f, 100.0f, 119, DISARMED, "BLEND time constant") \
    X(slope_gain, F32, "1/s^2", 1.8f, 0.0f, 100.0f, 121, DISARMED, "FORCE_SLOPE learning gain") \
    X(slope_deadband, F32, "m/s", 0.15f, 0.0f, 10.0f, 122, DISARMED, \
      "FORCE_SLOPE deadband on the BODY-FORCE difference") \
    X(wheel_speed_ki, F32, "rad/m", 0.02f, 0.0f, 1.0f, 123, LIVE, "position-hold gain with measured wheel speed") \
    X(wheel_blend_s, F32, "s", 0.3f, 0.02f, 10.0f, 124, DISARMED, "time constant of the wheel-speed observer")

/* Joint constraints, checked by ctl_balance_init/_set after the ranges:
 * C(name, code, holds, why); code: the firmware reports a failure as
 * ParamStatus 16 + code (fw_params.h; ctl: 20..39, stable). */
#define CTL_BALANCE_CONSTRAINTS(C) \
    C(body_inertia, 20, s->body_j > s->body_ml * s->body_ml / s->mass_eff, \
      "the body's inertia about the axle exceeds body_ml^2 / mass_eff (true of any real vehicle: body_j >= m l^2 " \
      "and mass_eff >= m); otherwise the pitch model of ctl_balance.h has no meaning")

typedef struct ctl_balance_settings {
    CTL_BALANCE_SETTINGS(CTL_SETTING_FIELD)
} ctl_balance_settings_t;

typedef struct ctl_balance_input {
    float pitch;          /* rad, + = leaning forward */
    float pitch_rate;     /* rad/s, drift-corrected gyro */
    float yaw_rate;       /* rad/s, + = counter-clockwise seen from above */
    float lean_cmd;       /* operator lean added to the set-point, rad */
    float yaw_rate_cmd;   /* rad/s */
    float wheel_rate[2];  /* left, right wheel speed relative to the frame, rad/s, + = forward */
    uint32_t wheel_valid; /* 1: wheel_rate is a fresh, plausible measurement; 0: use speed_model */
} ctl_balance_input_t;

typedef struct ctl_balance_output {
    float duty[2];         /* left, right: -duty_max..duty_max */
    float torque;          /* total axle torque demanded (before saturation), N*m */
    float pitch_setpoint;  /* rad */
    float speed_est;       /* m/s: wheel-centre ground speed (measured or model) */
    uint32_t speed_source; /* CTL_SPEED_WHEELS when measured, else speed_model */
    uint32_t flags;        /* CTL_OUT_* */
} ctl_balance_output_t;

typedef struct ctl_balance {
    ctl_balance_settings_t s;
    float dt;    /* s */
    float k_ext; /* rad per m/s^2: set-point per learnt external acceleration (measured speed) */
    float j_over_ml, ml_over_meff, r_meff; /* body_j / body_ml, body_ml / mass_eff, wheel_radius * mass_eff */
    /* State, from vint to the end: zeroed by ctl_balance_reset, kept by ctl_balance_set. */
    float vint;      /* integral of the model acceleration (FORCE or BODY; the observer while measured), m/s */
    float vint_b;    /* BLEND, FORCE_SLOPE: the BODY integral, m/s */
    float acc_ext;   /* BLEND, FORCE_SLOPE, measured: learnt external acceleration (slope), m/s^2 */
    float acc_ff;    /* external acceleration of the feed-forward: acc_ext while measured, then fading, m/s^2 */
    float speed_int; /* integral of the speed, m */
    float yaw_int;   /* integral of the yaw-rate error, rad */
    float duty_prev[2];
    uint32_t measured; /* 1: the last step used the measured wheel speed */
} ctl_balance_t;

/* Defaults for an adult on a ~90 kg-class vehicle (see the sim model). */
void ctl_balance_settings_default(ctl_balance_settings_t *s);
/* CTL_OK; CTL_E_SETTINGS for a setting out of its range (CTL_BALANCE_SETTINGS)
 * or not finite, or dt outside 1/4000..1/20 s; CTL_E_CONSTRAINT when a joint
 * constraint (CTL_BALANCE_CONSTRAINTS) fails. Also resets the state. */
hal_status_t ctl_balance_init(ctl_balance_t *c, const ctl_balance_settings_t *s, float dt);
/* Change settings while running, keeping the state: CTL_OK, or the error
 * of ctl_balance_init (then nothing changes). */
hal_status_t ctl_balance_set(ctl_balance_t *c, const ctl_balance_settings_t *s);
/* Zero the integrators and the output memory (call when motors get enabled). */
void ctl_balance_reset(ctl_balance_t *c);
/* One step. Always fills out; returns out->flags. */
uint32_t ctl_balance_step(ctl_balance_t *c, const ctl_balance_input_t *in, ctl_balance_output_t *out);
/* The settings' range and joint check of ctl_balance_init: CTL_OK,
 * CTL_E_SETTINGS or CTL_E_CONSTRAINT (then *which, when not NULL, is the
 * code of the first failing constraint in CTL_BALANCE_CONSTRAINTS). */
hal_status_t ctl_balance_settings_check(const ctl_balance_settings_t *s, unsigned *which);

/* The stable region of kp and kd.
 *
 * Linear model (small angles, no slip; x the axle's position, th the pitch,
 * tau the total axle torque on the wheels, its reaction -tau on the body;
 * M = mass_eff, ml = body_ml, J = body_j, r = wheel_radius):
 *     M x'' + ml th'' = tau / r                  (the whole vehicle: FORCE model)
 *     J th'' + ml x'' = ml g th - tau            (the body about the axle: BODY model)
 * Eliminating x'':
 *     th'' = a th - b tau,  a = ml g / Je,  b = (1 + ml / (M r)) / Je,  Je = J - ml^2 / M
 * (the defaults: Je = 31.2 kg*m^2, a = 24.5 1/s^2, b = 0.143 1/(N*m*s^2)).
 * With the PD law tau = kp th + kd th' (set-point 0) the closed loop is
 *     th'' + b kd th' + (b kp - a) th = 0,
 * stable exactly when b kp > a and b kd > 0 (Routh-Hurwitz, second order):
 * kp > a / b = ml g / (1 + ml / (M r)) = 172 N*m/rad with the defaults.
 * Marginally stable gains let a rider fall slowly, so the firmware asks for
 * a margin too: a closed-loop natural frequency wn = sqrt(b kp - a) at
 * least the open-loop divergence rate sqrt(a) (4.95 rad/s: kp >= 2 a / b =
 * 343), and a damping ratio b kd / (2 wn) >= CTL_STABLE_ZETA_MIN. The
 * defaults: wn = 10.2 rad/s, zeta = 0.81.
 * The module itself runs any gains in range (tests use kp = 0); the
 * firmware refuses gains outside this region at init and on every change
 * (fw_params.h). 1 inside, 0 outside (or a non-finite setting). */
#define CTL_STABLE_ZETA_MIN 0.3f
int ctl_balance_gains_stable(const ctl_balance_settings_t *s);

#ifdef __cplusplus
}
#endif
#endif
