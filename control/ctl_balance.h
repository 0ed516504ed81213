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

#ifdef __cplusplus
extern "C" {
#endif

#define CTL_OK 0
#define CTL_E_SETTINGS (-1)

/* Output flags */
#define CTL_OUT_SATURATED  (1u << 0) /* the balance torque demand exceeded duty_max */
#define CTL_OUT_TRIM_LIMIT (1u << 1) /* the speed-loop trim is at trim_max */
#define CTL_OUT_NONFINITE  (1u << 2) /* a non-finite value was seen: output forced to 0 */
#define CTL_OUT_SLEW       (1u << 3) /* the slew limit acted on a wheel */
#define CTL_OUT_MEASURED   (1u << 4) /* the speed came from the wheel sensors (CTL_SPEED_WHEELS) */

typedef struct ctl_balance_settings {
    float kp;              /* N*m/rad (total axle torque), 0..1e4 */
    float kd;              /* N*m*s/rad, 0..2e3 */
    float kff;             /* N*m/rad of set-point, 0..1e4 */
    float speed_kp;        /* rad per m/s, 0..1 */
    float speed_ki;        /* rad per m, 0..1 */
    float trim_max;        /* rad, 0..0.35 */
    float lean_max;        /* |operator lean| clamp, rad, 0..0.35 */
    float yaw_kp;          /* N*m per wheel per rad/s, 0..500 */
    float yaw_ki;          /* N*m per wheel per rad (integral of the yaw-rate error), 0..2000 */
    float yaw_rate_max;    /* |yaw-rate command| clamp, rad/s, 0..6 */
    float torque_per_duty; /* N*m per wheel at duty 1, > 0 */
    float duty_max;        /* 0.05..1 */
    float slew_per_s;      /* max |d duty/dt| per wheel, 1/s, > 0 */
    float wheel_radius;    /* m, 0.02..1 */
    float mass_eff;        /* kg: all mass + wheel inertia / r^2 (FORCE model), > 0 */
    float body_j;          /* kg*m^2: body (frame + rider) inertia about the axle (BODY model), > 0 */
    float body_ml;         /* kg*m: body mass x COM height above the axle, > 0 */
    float speed_leak_s;    /* s, leak time constant of the speed estimate, > 0 */
    float speed_max;       /* m/s, clamp of the speed estimate, > 0 */
    uint32_t speed_model;  /* CTL_SPEED_FORCE, _BODY, _BLEND or _FORCE_SLOPE */
    float blend_s;         /* s, BLEND time constant, 0.1..100 */
    float slope_gain;      /* 1/s^2, FORCE_SLOPE learning gain, 0..100 */
    float slope_deadband;  /* m/s, FORCE_SLOPE deadband on the BODY-FORCE speed difference, 0..10 */
    float wheel_speed_ki;  /* rad per m: integral (position-hold) gain with measured wheel speed, 0..1 */
    float wheel_blend_s;   /* s, time constant of the wheel-speed observer, 0.02..10 */
} ctl_balance_settings_t;

#define CTL_SPEED_FORCE 0u
#define CTL_SPEED_BODY 1u
#define CTL_SPEED_BLEND 2u
#define CTL_SPEED_FORCE_SLOPE 3u
#define CTL_SPEED_WHEELS 4u /* measured (in->wheel_valid): never a speed_model setting, only a speed_source */

typedef struct ctl_balance_input {
    float pitch;        /* rad, + = leaning forward */
    float pitch_rate;   /* rad/s, drift-corrected gyro */
    float yaw_rate;     /* rad/s, + = counter-clockwise seen from above */
    float lean_cmd;     /* operator lean added to the set-point, rad */
    float yaw_rate_cmd; /* rad/s */
    float wheel_rate[2]; /* left, right wheel speed relative to the frame, rad/s, + = forward */
    uint32_t wheel_valid; /* 1: wheel_rate is a fresh, plausible measurement; 0: use speed_model */
} ctl_balance_input_t;

typedef struct ctl_balance_output {
    float duty[2];        /* left, right: -duty_max..duty_max */
    float torque;         /* total axle torque demanded (before saturation), N*m */
    float pitch_setpoint; /* rad */
    float speed_est;      /* m/s: wheel-centre ground speed (measured or model) */
    uint32_t speed_source; /* CTL_SPEED_WHEELS when measured, else speed_model */
    uint32_t flags;       /* CTL_OUT_* */
} ctl_balance_output_t;

/* Coefficients of one speed estimator (chosen in ctl_balance_init: [0] for
 * speed_model, [1] for the measured wheel speed). Every estimator is an
 * integrator vint driven by the force acceleration tau / (r mass_eff) (BODY:
 * the body's, g pitch - tau / body_ml), optionally (corr) corrected towards
 * a reference speed (BLEND, FORCE_SLOPE: the BODY speed vint_b - (body_j /
 * body_ml) pitch_rate against v; measured: the wheels' momentum speed
 * against vint) with the error e:
 *   v   = vint - kv pitch_rate        (reported speed)
 *   vl  = vint - kvl pitch_rate       (the speed the loop regulates)
 *   acc_ext' = acc_ext + k2 deadband(e, th) dt, |acc_ext'| <= 3 m/s^2
 *   vint    <- leak vint + (acc + ext + k1 e) dt
 *   ext = w_old acc_ext + w_new acc_ext' + w_ff acc_ff (0/1 weights:
 *         which learnt external acceleration enters the model). */
typedef struct ctl_speed_est {
    float kv, kvl;   /* m/s per rad/s: pitch-rate terms of v and vl */
    float leak;      /* vint factor per step (1 - dt / speed_leak_s, or 1) */
    float k1, k2;    /* 1/s, 1/s^2: correction gains towards the reference */
    float th;        /* m/s: deadband of the k2 correction */
    float w_old, w_new, w_ff;
    uint32_t body;   /* 1: vint integrates the BODY model's acceleration */
    uint32_t corr;   /* 1: corrected towards a reference (BLEND, FORCE_SLOPE, measured) */
} ctl_speed_est_t;

typedef struct ctl_balance {
    ctl_balance_settings_t s;
    float dt;            /* s */
    ctl_speed_est_t est[2]; /* [0]: speed_model, [1]: measured wheel speed */
    float k_ext;         /* rad per m/s^2: set-point per learnt external acceleration (measured speed) */
    float k_leak;        /* 1 - dt / speed_leak_s */
    float j_over_ml, ml_over_meff, dj, inv_r_meff; /* dj = j_over_ml - ml_over_meff */
    float inv_ml, inv_tpd, slew_step; /* 1 / body_ml, 1 / torque_per_duty, slew_per_s * dt: no division in the step */
    /* State, from vint to the end: zeroed by ctl_balance_reset, kept by ctl_balance_set. */
    float vint;          /* integral of the model acceleration (FORCE or BODY; the observer while measured), m/s */
    float vint_b;        /* BLEND, FORCE_SLOPE: the BODY integral, m/s */
    float acc_ext;       /* BLEND, FORCE_SLOPE, measured: learnt external acceleration (slope), m/s^2 */
    float acc_ff;        /* external acceleration of the feed-forward: acc_ext while measured, then fading, m/s^2 */
    float speed_int;     /* integral of the speed, m */
    float yaw_int;       /* integral of the yaw-rate error, rad */
    float duty_prev[2];
    uint32_t measured;   /* 1: the last step used the measured wheel speed */
} ctl_balance_t;

/* Defaults for an adult on a ~90 kg-class vehicle (see the sim model). */
void ctl_balance_settings_default(ctl_balance_settings_t *s);
/* CTL_OK, or CTL_E_SETTINGS for an out-of-range or non-finite setting or dt
 * outside 1/4000..1/20 s. Also resets the state. */
int ctl_balance_init(ctl_balance_t *c, const ctl_balance_settings_t *s, float dt);
/* Change settings while running, keeping the state: CTL_OK or CTL_E_SETTINGS
 * (then nothing changes). */
int ctl_balance_set(ctl_balance_t *c, const ctl_balance_settings_t *s);
/* Zero the integrators and the output memory (call when motors get enabled). */
void ctl_balance_reset(ctl_balance_t *c);
/* One step. Always fills out; returns out->flags. */
uint32_t ctl_balance_step(ctl_balance_t *c, const ctl_balance_input_t *in, ctl_balance_output_t *out);
/* 1 when x is neither NaN nor inf (bit test, no libm). */
static inline int ctl_finite(float x)
{
    union {
        float f;
        uint32_t u;
    } v;
    v.f = x;
    return (v.u & 0x7F800000u) != 0x7F800000u;
}

/* |x| (one vabs/andps instruction, never a libm call; NaN stays NaN). */
static inline float ctl_absf(float x)
{
    return __builtin_fabsf(x);
}

/* 1 when all five are finite: x * -0 is +-0 for a finite x and NaN for
 * NaN/inf, so the sum is +-0 exactly when every one is finite (one multiply-
 * add each, one branch, no libm; the build never contracts or
 * reassociates: -ffp-contract=off, no -ffast-math). Pad with 0 for fewer:
 * a padding term is 0 * -0 = -0, the additive identity, which the compiler
 * drops. */
static inline int ctl_all_finite5(float a, float b, float c, float d, float e)
{
    const float z = -0.0f;
    return a * z + b * z + c * z + d * z + e * z == 0.0f;
}

/* The accepted ranges of a module's settings, a struct of n 4-byte fields
 * (float, or the one uint32_t field, compared as (float)value), as one
 * byte table t: t[CTL_ST_N] = n, t[CTL_ST_INT] = the uint32_t field's
 * index, t[CTL_ST_BOUND] = the index in ctl_settings_bound of the module's
 * first bound; then, in field order, field i's range is [bound[r & 15],
 * bound[r >> 4]] with r = t[CTL_ST_RANGE + i] (at most 16 distinct finite
 * bounds per module, from its first); t[CTL_ST_RANGE + n] is the range of
 * dt (1/4000..1/20 s in both modules).
 * Both modules' bounds are one list, ctl_settings_bound[CTL_BD_N], indexed
 * by the names below: the supervisor's table reaches the first 13 (first
 * bound CTL_BD_0001), the balance law's the last 16 (first bound
 * CTL_BD_0); the bounds both use sit in the overlap. */
enum { CTL_ST_N, CTL_ST_INT, CTL_ST_BOUND, CTL_ST_RANGE };
enum {
    CTL_BD_0001, CTL_BD_05, CTL_BD_12, CTL_BD_2, CTL_BD_5, CTL_BD_20, CTL_BD_1000, /* supervisor only */
    CTL_BD_0, CTL_BD_001, CTL_BD_005, CTL_BD_1, CTL_BD_10, CTL_BD_00025,           /* both */
    CTL_BD_002, CTL_BD_01, CTL_BD_035, CTL_BD_3, CTL_BD_6, CTL_BD_100, CTL_BD_500, /* balance law only */
    CTL_BD_2000, CTL_BD_1E4, CTL_BD_1E6, CTL_BD_N
};
extern const float ctl_settings_bound[CTL_BD_N];

/* Init of a module object that starts with its settings struct followed by
 * float dt: when src is not NULL, every field of the settings at src and
 * dt are inside their ranges (so also finite) and obj is not NULL,
 * copies the settings (src may be obj's own) and dt into obj, zeroes the
 * rest of its first size bytes (size >= the settings + dt: an init zeroes
 * the whole object, a set only the coefficients before the state) and
 * returns 1; else returns 0 and obj is untouched. */
int ctl_settings_load(void *obj, size_t size, const void *src, const uint8_t *t, float dt);

#ifdef __cplusplus
}
#endif
#endif
