/* SPDX-License-Identifier: Apache-2.0 */
/* fusion.c — the fusion step: validation, initialisation, RK4 propagation,
 * Kalman corrections from accelerometer and magnetometer, rest detection.
 * See fusion.h for what it does and the conventions. */
#include "fusion.h"

#include <stddef.h>
#include <string.h>

#include "fusion_kf.h"
#include "fusion_math.h"
#include "fusion_quat.h"

/* The defaults and the ranges: fusion.h's list (and rate_hz, 500 Hz,
 * 20..4000). A range row covers one field (n = 3 for a per-axis one). */
#define DEF_F32(def) def
#define DEF_V3(def) \
    { \
        def, def, def \
    }
#define DEF_U8(def)                                        def
#define DEF_(name, kind, unit, def, lo, hi, id, cls, desc) .name = DEF_##kind(def),
static const fusion_settings_t k_default = {.rate_hz = 500.0f, FUSION_SETTINGS(DEF_)};

/* The ranges: one {lo, hi} row per setting, in struct order (rate_hz
 * first, then the list: its floats, then its uint8_t settings). The row of
 * a per-axis setting covers its three elements: bit r of AXES_ROWS is set
 * for such a row r. */
typedef struct setting_range {
    float lo, hi;
} setting_range_t;
#define RANGE_(name, kind, unit, def, lo, hi, id, cls, desc) {lo, hi},
static const setting_range_t k_range[] = {{20.0f, 4000.0f}, FUSION_SETTINGS(RANGE_)};
#define ROW_(name, kind, unit, def, lo, hi, id, cls, desc) ROW_##name,
enum setting_row {
    ROW_rate_hz,
    FUSION_SETTINGS(ROW_) N_ROWS
};
#define AXES_F32(name)
#define AXES_V3(name) | (1u << ROW_##name)
#define AXES_U8(name)
#define AXES_(name, kind, unit, def, lo, hi, id, cls, desc) AXES_##kind(name)
#define AXES_ROWS                                           (0u FUSION_SETTINGS(AXES_))
#define AXES_FIT_F32(name)
#define AXES_FIT_V3(name) _Static_assert(ROW_##name < 32, "AXES_ROWS: a bit per row");
#define AXES_FIT_U8(name)
#define AXES_FIT_(name, kind, unit, def, lo, hi, id, cls, desc) AXES_FIT_##kind(name)
FUSION_SETTINGS(AXES_FIT_)
/* the float elements (rate_hz and the list's) and the uint8_t settings */
/* NOLINTBEGIN(bugprone-macro-parentheses): each is one "+ n" term of a sum */
#define FLOATS_F32                                            +1
#define FLOATS_V3                                             +3
#define FLOATS_U8                                             +0
#define FLOATS_(name, kind, unit, def, lo, hi, id, cls, desc) FLOATS_##kind
#define BYTES_F32                                             +0
#define BYTES_V3                                              +0
#define BYTES_U8                                              +1
#define BYTES_(name, kind, unit, def, lo, hi, id, cls, desc)  BYTES_##kind
/* NOLINTEND(bugprone-macro-parentheses) */
enum {
    N_FLOATS = 1 FUSION_SETTINGS(FLOATS_),
    N_BYTES = 0 FUSION_SETTINGS(BYTES_)
};
_Static_assert(sizeof k_range / sizeof k_range[0] == N_ROWS, "k_range: a row per setting");
/* each float of the list before its uint8_t settings (and the floats fill
 * their part: no padding there), the uint8_t ones packed at the end */
#define LAYOUT_F32(name) offsetof(fusion_settings_t, name) < 4u * N_FLOATS
#define LAYOUT_V3        LAYOUT_F32
#define LAYOUT_U8(name)  offsetof(fusion_settings_t, name) >= 4u * N_FLOATS
#define LAYOUT_(name, kind, unit, def, lo, hi, id, cls, desc) \
    _Static_assert(LAYOUT_##kind(name), "fusion_settings_t: the floats, then the uint8_t settings");
FUSION_SETTINGS(LAYOUT_)
_Static_assert(sizeof(fusion_settings_t) < 4u * N_FLOATS + N_BYTES + 4u, "fusion_settings_t: nothing else");

#define ODO_TAU_S       0.25f /* the slip observer's pull towards the wheel speed [s] */
#define ODO_STILL_V     0.05f /* [m/s]: a vehicle whose wheels turn faster is not at rest */
#define ACC_RES_TAU_S   0.5f  /* the running mean square acc_res (acc_res_gain) [s] */
#define CONV_MEAN_MIN_S 0.1f  /* the fast phase's running mean starts as a low-pass of this time constant */
#define CONV_VAR \
    1.0f                 /* [rad^2] added to the tilt (and 9D heading) variance before each update of the
                           fast-convergence phase: the correction takes the measurement nearly whole */
#define FAST_HOLD_S 1.0f /* no drift learning for this long after the body turned faster than drift_rate_max */

void fusion_settings_default(fusion_settings_t *s)
{
    *s = k_default;
}

hal_status_t fusion_settings_check(const fusion_settings_t *s)
{
    if (!s) {
        return FUSION_E_SETTINGS;
    }
    const unsigned char *p = (const unsigned char *)s; /* the next element */
    uint32_t axes = AXES_ROWS;                         /* bit 0: this row's */
    for (uint32_t r = 0; r < N_ROWS; r++, axes >>= 1) {
        for (uint32_t n = (axes & 1u) ? 3u : 1u; n > 0u; n--) {
            float v;
            if (r < N_ROWS - N_BYTES) { /* a float's row */
                memcpy(&v, p, sizeof v);
                p += sizeof v;
            } else {
                v = (float)*p++;
            }
            if (!(v >= k_range[r].lo && v <= k_range[r].hi)) return FUSION_E_SETTINGS; /* NaN fails */
        }
    }
#define HOLDS_(name, code, holds, why) \
    if (!(holds)) return FUSION_E_CONSTRAINT;
    FUSION_CONSTRAINTS(HOLDS_)
#undef HOLDS_
    return FUSION_OK;
}

/* sin of |x| <= pi/2 by its Taylor polynomial to x^11, in Horner form from
 * the innermost term (cold path: initialisation only; keeps the
 * trigonometric library out of the image). */
static float sin_small(float x)
{
    static const float k_sin[5] = {110.0f, 72.0f, 42.0f, 20.0f, 6.0f};
    float z = x * x, s = 1.0f;
    for (int k = 0; k < 5; k++) s = 1.0f - z / k_sin[k] * s;
    return x * s;
}

hal_status_t fusion_init(fusion_t *f, const fusion_settings_t *s)
{
    hal_status_t err = fusion_settings_check(s);
    if (!f || err != FUSION_OK) return f ? err : FUSION_E_SETTINGS;

    memset(f, 0, sizeof *f);
    f->s = *s;
    /* the counts of samples (and of Kalman periods: the slip check runs
     * once per Kalman period) */
    float kf_rate = s->rate_hz / (float)s->kf_decimation;
    f->rest_n = fusion_count(s->rest_time_s, s->rate_hz);
    if (f->rest_n == 0u) f->rest_n = 0xffffffffu; /* never at rest (n_rest stops below) */
    f->init_n = fusion_count(s->init_time_s, s->rate_hz);
    if (f->init_n < 1u) f->init_n = 1u;
    f->conv_n_max = fusion_count(s->init_timeout_s, s->rate_hz);
    f->conv_n_min = fusion_count(CONV_MEAN_MIN_S, s->rate_hz) + 1u;
    f->stuck_n = fusion_count(s->stuck_time_s, s->rate_hz);
    if (f->stuck_n < 2u) f->stuck_n = 2u;
    f->max_bad_n = fusion_count(0.05f, s->rate_hz) + 1u;
    f->odo_bad_max = fusion_count(0.02f, kf_rate) + 1u;
    f->odo_agree_max = fusion_count(0.3f, kf_rate) + 1u;
    f->odo_resync_max = fusion_count(1.0f, kf_rate) + 1u;
    /* the coefficients */
    f->dt = 1.0f / s->rate_hz;
    f->period_us = (uint32_t)(1e6f / s->rate_hz + 0.5f);
    f->k_acc = f->dt / (s->acc_tau_s + f->dt); /* exactly 1 for acc_tau_s = 0 */
    f->sin_dip_tol = sin_small(s->mag_dip_tol);
    f->k_rest = f->dt / (0.5f + f->dt);
    f->rest_gyr_th2 = s->rest_gyr_th * s->rest_gyr_th;
    f->rest_acc_th2 = s->rest_acc_th * s->rest_acc_th;
    f->fast_hold = (uint32_t)(FAST_HOLD_S * s->rate_hz / (float)s->kf_decimation) + 1u;
    f->gap_max_us = s->max_gap_periods * (float)f->period_us;
    float T = 1.0f / kf_rate;
    f->k_odo = T / (ODO_TAU_S + T);
    f->k_res = T / (ACC_RES_TAU_S + T);
    f->k_res_s = f->dt / (ACC_RES_TAU_S + f->dt);
    fusion_reset(f);
    return FUSION_OK;
}

void fusion_reset(fusion_t *f)
{
    memset(&f->has_prev, 0, offsetof(fusion_t, s) - offsetof(fusion_t, has_prev));
    f->q[0] = 1.0f;
    f->flags = FUSION_FLAG_INITIALISING;
}

/* Forgets the tracking state (attitude, covariance, low-passes, verdicts),
 * keeping the acquisition state (time, rest detection, the still window). */
static void reset_tracking(fusion_t *f)
{
    memset(&f->mag_fresh, 0, offsetof(fusion_t, gyr_prev) - offsetof(fusion_t, mag_fresh));
}

/* |v|^2 */
static float dot3(const float v[3])
{
    return v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
}

/* x clamped to [-m, m] */
static float clamp_abs(float x, float m)
{
    return x > m ? m : (x < -m ? -m : x);
}

/* The bit pattern of a float. */
static uint32_t bits(const float *x)
{
    uint32_t u;
    memcpy(&u, x, sizeof u);
    return u;
}

/* |v_i| <= lim for all i, lim >= 0 finite (a setting); false for NaN and
 * infinities too. On the bits: IEEE-754 orders non-negative floats as
 * their bit patterns, and |x| is x without the sign bit (NaN and inf
 * patterns lie above every finite one). */
static int within(const float v[3], const float *lim)
{
    uint32_t l = bits(lim);
    return (bits(&v[0]) & 0x7fffffffu) <= l && (bits(&v[1]) & 0x7fffffffu) <= l && (bits(&v[2]) & 0x7fffffffu) <= l;
}

/* Counts consecutive bit-identical vectors (compared as integers: -0 and
 * +0 differ, the same NaN bits are equal). */
static uint32_t same_count(uint32_t n, float last[3], const float v[3])
{
    uint32_t d = (bits(&last[0]) ^ bits(&v[0])) | (bits(&last[1]) ^ bits(&v[1])) | (bits(&last[2]) ^ bits(&v[2]));
    memcpy(last, v, 3 * sizeof(float));
    return d ? 0u : n + 1u;
}

/* An earth-frame field vector me: the square of its horizontal part (h2)
 * and of its norm (returned). */
static float field_norms(const float me[3], float *h2)
{
    *h2 = me[0] * me[0] + me[1] * me[1];
    return *h2 + me[2] * me[2];
}

/* Sine and cosine of the dip angle of an earth-frame field vector me of
 * norm nm > 0 and squared horizontal part h2 (dip positive downwards). */
static void field_dip(const float me[3], float h2, float nm, float *sd, float *cd)
{
    float inv = 1.0f / nm;
    *sd = -me[2] * inv;
    *cd = fusion_sqrtf(h2) * inv;
}

/* Learns the field reference: its norm and the sine and cosine of its dip
 * angle (the band accepted later is dip +- mag_dip_tol). */
static void set_mag_ref(fusion_t *f, const float me[3], float h2, float nm)
{
    f->mag_ref_norm = nm;
    field_dip(me, h2, nm, &f->mag_ref_sd, &f->mag_ref_cd);
}

/* Heading error the field shows: its heading (counter-clockwise from +y,
 * North) plus the declination, in [-pi, pi]. */
static float mag_heading(const fusion_t *f, const float me[3])
{
    /* atan2 and the declination are both in [-pi, pi]: one turn at most */
    float h = fusion_atan2f(-me[0], me[1]) + f->s.mag_declination;
    if (h > FUSION_PI) {
        h -= 2.0f * FUSION_PI;
    } else if (h < -FUSION_PI) {
        h += 2.0f * FUSION_PI;
    }
    return h;
}

/* The start heading (in initialise): the field of the still window seen
 * through roll and pitch only (eq. 5 with tilt compensation); the attitude
 * is turned about earth z by the heading error it shows, so that the
 * field's horizontal part points to magnetic North rotated by the
 * declination. */
static void initial_heading(fusion_t *f, int still)
{
    float *q = f->q;
    float me[3], R[9]; /* the field's sum in the earth frame: only its direction counts here */
    fusion_quat_to_matrix(q, R);
    fusion_mat_vec(R, f->init_sum[1], me);
    float h2, n2 = field_norms(me, &h2);
    if (h2 > 0.01f * n2) {                    /* (h2 <= n2: so n2 > 0) */
        float h = -0.5f * mag_heading(f, me); /* |h| <= pi/2: cos h = sin(pi/2 - |h|) */
        float qz[4] = {sin_small(FUSION_PI_2 - __builtin_fabsf(h)), 0.0f, 0.0f, sin_small(h)};
        fusion_quat_mul(qz, q, q);
        fusion_quat_normalise(q);
        if (still) { /* in motion, the field reference is learnt once the tilt has converged */
            set_mag_ref(f, me, h2, fusion_sqrtf(n2));
            f->mag_ref_norm /= (float)f->n_init_mag; /* the mean field's norm */
        }
    }
}

/* Attitude from the accelerometer of the still window (still: its mean
 * over init_time_s; else the first valid sample alone: the start of the
 * fast-convergence phase): roll, pitch (eqs. 2-3 done right) and, when
 * available, the tilt-compensated magnetometer heading. */
static void initialise(fusion_t *f, int still)
{
    const fusion_settings_t *s = &f->s;
    float k = 1.0f / (float)f->n_init, a[3];
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        float g = f->init_sum[2][i] * k;
        a[i] = f->init_sum[0][i] * k;
        f->b[i] = f->drift_m[i] = still ? clamp_abs(g, s->drift_max) : 0.0f;
    }
    /* Roll and pitch: the shortest rotation taking the measured up
     * direction u = a / |a| to earth z, q ~ (1 + u_z, u_y, -u_x, 0) (eqs. 2-3
     * done right, without their singularity). */
    float na = fusion_sqrtf(dot3(a));
    float *q = f->q;
    q[0] = na + a[2];
    q[1] = a[1];
    q[2] = -a[0];
    if (!(q[0] > 1e-6f * na)) { /* upside down: half a turn about x */
        q[0] = q[2] = 0.0f;
        q[1] = 1.0f;
    }
    fusion_quat_normalise(q);
    f->g_ref = __builtin_fabsf(na - 10.0f) < 5.0f ? na : 9.81f; /* 5 < |a| < 15 (na - 10 is exact there) */

    /* in motion the start may be off by anything: the fast-convergence
     * phase takes the first measurements nearly whole */
    float va = CONV_VAR, vh = CONV_VAR, sb = s->drift_init_sigma;
    if (still) {
        va = 0.02f * 0.02f;
        vh = 0.1f * 0.1f;
        sb *= 0.25f;
    }
    if (s->use_mag && f->n_init_mag > 0u) {
        initial_heading(f, still);
    } else {
        vh = 1e-4f; /* 6D: heading is arbitrary but starts known (0) */
    }
    /* the covariance: diagonal (P is zero here: fusion_reset or
     * reset_tracking), P(0,0), P(1,1), P(2,2), then the drift's */
    float *p = f->P.p;
    p[0] = p[6] = va;
    p[11] = vh;
    p[15] = p[18] = p[20] = sb * sb;
    /* q turns the mean specific force a onto earth z: R a = (0, 0, |a|)
     * (acc_lp[0], [1] are 0: reset_tracking or fusion_reset) */
    f->acc_lp[2] = na;
    f->initialised = still ? 2u : 1u;
    f->converging = !still;
    f->conv_n = 1u;
}

/* Accumulates the current still period (the rest detector's: it starts
 * again after the detector sees motion). 1 when it is long enough. */
static int init_step(fusion_t *f, const fusion_sample_t *x, int mag_ok)
{
    /* motion empties the window (once: nothing else to do while moving) */
    if (f->n_rest == 0u) {
        if (f->n_init) {
            f->n_init = 0;
            f->n_init_mag = 0;
            memset(f->init_sum, 0, sizeof f->init_sum);
        }
        return 0;
    }
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        f->init_sum[0][i] += x->acc[i];
        f->init_sum[2][i] += x->gyr[i];
        if (mag_ok) f->init_sum[1][i] += x->mag[i];
    }
    f->n_init++;
    if (mag_ok) f->n_init_mag++;
    return f->n_init >= f->init_n;
}

/* Rest detection on low-passed raw signals (body frame), from the first
 * sample on: counts the samples whose deviation from the low-pass (0.5 s)
 * stays below the thresholds. */
static void rest_detect(fusion_t *f, const fusion_sample_t *x)
{
    float dg = 0.0f, da = 0.0f;
    /* first sample: the low-pass (zeroed by fusion_reset) starts on it, exactly */
    float k = f->n_total == 1u ? 1.0f : f->k_rest;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        const float g = x->gyr[i], a = x->acc[i]; /* loaded once (x could alias f) */
        const float lg = f->rest_gyr[i] + k * (g - f->rest_gyr[i]), la = f->rest_acc[i] + k * (a - f->rest_acc[i]);
        f->rest_gyr[i] = lg;
        f->rest_acc[i] = la;
        dg += (g - lg) * (g - lg);
        da += (a - la) * (a - la);
    }
    /* wheels that turn are motion too (NaN: no evidence of rest) */
    int rolling = x->wheel_v_valid && !(__builtin_fabsf(x->wheel_v) <= ODO_STILL_V);
    if (dg < f->rest_gyr_th2 && da < f->rest_acc_th2 && !rolling) {
        if (f->n_rest < 0xfffffffeu) f->n_rest++;
    } else {
        f->n_rest = 0;
    }
}

/* Drops the attitude-drift covariance (P stays positive semi-definite: the
 * two diagonal blocks are), so that later corrections do not read the tilt
 * error built up meanwhile as drift. */
static void forget_cross(fusion_t *f)
{
    float *p = f->P.p; /* P[0:3, 3:6], rows 0, 1, 2 stored at 3..5, 8..10, 12..14 (fusion_kf.c) */
    for (int j = 0; j < 3; j++) p[3 + j] = p[8 + j] = p[12 + j] = 0.0f;
}

/* Which states an update must leave alone: the drift while the tilt is
 * still converging (a start error is no drift), and while the body turns
 * faster than drift_rate_max and FAST_HOLD_S after (scale and cross-axis
 * errors of the gyro then look like drift, and the low-passed specific
 * force still holds that motion's accelerations). */
static unsigned frozen_states(fusion_t *f)
{
    if (dot3(f->w) > f->s.drift_rate_max * f->s.drift_rate_max) f->fast_n = f->fast_hold;
    return (f->converging || f->fast_n) ? FUSION_KF_NO_DRIFT : 0u;
}

/* Accelerometer: roll/pitch correction from the low-passed earth-frame
 * specific force v (minus the acceleration the odometry explains, see
 * odometry()): its horizontal part is (-dtheta_y, dtheta_x) |v|. Not used
 * while the odometry disagrees with the IMU (the acceleration is then
 * unknown). In the fast-convergence phase the tilt variance is raised
 * first: the correction takes the measurement nearly whole. */
static int acc_update(fusion_t *f, float x[6], int rest)
{
    const fusion_settings_t *s = &f->s;
    const float *v = f->acc_lp;
    float dn = f->acc_dev;
    float n2 = dot3(v);
    if (f->odo_rej || !(dn < s->acc_reject) || !(n2 > 0.25f * f->g_ref * f->g_ref)) {
        return 0;
    }
    float inv = 1.0f / fusion_sqrtf(n2);
    float r = s->acc_sigma * s->acc_sigma * (1.0f + s->acc_dyn_gain * dn * dn) + s->acc_res_gain * f->acc_res;
    if (rest) r *= 0.25f;
    unsigned fr = frozen_states(f);
    if (f->fast_n) f->fast_n--;
    if (f->converging) {
        f->P.p[0] += CONV_VAR; /* P(0,0), P(1,1): adding to the diagonal keeps P positive */
        f->P.p[6] += CONV_VAR;
    }
    fusion_kf_update(&f->P, x, 1, -1.0f, v[0] * inv, r, fr);
    fusion_kf_update(&f->P, x, 0, 1.0f, v[1] * inv, r, fr);
    return 1;
}

/* Magnetometer: heading only (never tilts), rejected while disturbed. In
 * the fast-convergence phase there is no field reference yet (it is learnt
 * once the tilt has converged), and the heading variance is raised first. */
static int mag_update(fusion_t *f, const float R[9], const float mag[3], float x[6])
{
    const fusion_settings_t *s = &f->s;
    float me[3];
    fusion_mat_vec(R, mag, me);
    float h2, n2 = field_norms(me, &h2);
    if (!(h2 > 0.01f * n2)) {
        return 0;
    }
    if (f->converging) {
        f->P.p[11] += CONV_VAR; /* P(2,2) */
    } else {
        float nm = fusion_sqrtf(n2);
        if (!(f->mag_ref_norm > 0.0f)) {
            /* No reference yet (no field at initialisation, or the fast
             * phase just ended): learn it now. */
            set_mag_ref(f, me, h2, nm);
            return 0;
        }
        /* dip within +-mag_dip_tol of the reference: |sin(d - d_ref)| < sin(tol), cos(d - d_ref) > 0 */
        float rel = nm - f->mag_ref_norm, tol = s->mag_norm_tol * f->mag_ref_norm, sd, cd;
        field_dip(me, h2, nm, &sd, &cd);
        float sdd = sd * f->mag_ref_cd - cd * f->mag_ref_sd, cdd = cd * f->mag_ref_cd + sd * f->mag_ref_sd;
        if (!(__builtin_fabsf(rel) < tol) || !(__builtin_fabsf(sdd) < f->sin_dip_tol && cdd > 0.0f)) {
            return 0;
        }
    }
    float innov = mag_heading(f, me);
    fusion_kf_update(&f->P, x, 2, -1.0f, innov, s->mag_sigma * s->mag_sigma, FUSION_KF_NO_TILT | frozen_states(f));
    return 1;
}

/* v <- v + e x v: v turned with the small correction e (earth frame). */
static inline void rotate_small(float v[3], const float e[3])
{
    const float c[3] = {e[1] * v[2] - e[2] * v[1], e[2] * v[0] - e[0] * v[2], e[0] * v[1] - e[1] * v[0]};
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) v[i] += c[i];
}

/* The latest verdict of an update: flag (..._REJECTED) cleared when used. */
static void verdict(fusion_t *f, uint32_t flag, int used)
{
    f->last_flags = used ? f->last_flags & ~flag : f->last_flags | flag;
}

/* The end of the fast-convergence phase: the tilt has converged. The
 * attitude-drift covariance built up meanwhile described the start error,
 * not drift: forgotten. The field reference is learnt at the next
 * magnetometer update, through the converged tilt. */
static void converged(fusion_t *f)
{
    f->converging = 0;
    f->initialised = 2u;
    forget_cross(f);
    f->mag_ref_norm = 0.0f;
}

static void odo_check(fusion_t *f);

/* Part 0 of the Kalman period: the time update over the elapsed time T
 * with the drift model (eq. 18 with Ts = T): its factors a_i for the
 * covariance here (recomputed only when T changes), its mean with the
 * injection. */
static void time_update(fusion_t *f, const float R[9])
{
    const fusion_settings_t *s = &f->s;
    float T = f->kf_dt, *a = f->a_kf;
    if (T != f->a_T) {
        f->a_T = T;
        FUSION_UNROLL
        for (int i = 0; i < 3; i++) a[i] = s->drift_tau_s[i] / (s->drift_tau_s[i] + T);
    }
    /* rejected samples' time counts 100x: as if the gyro were 10x noisier;
     * the drift's covariance is the estimate's offset from the model's
     * mean: a random walk (fusion_kf.h; a_i move the mean, in inject) */
    fusion_kf_predict(&f->P, R, T, s->gyr_noise * s->gyr_noise * (T + 99.0f * f->kf_rejected_dt),
                      s->drift_noise * s->drift_noise * T);
    f->kf_dt = 0.0f;
    f->kf_rejected_dt = 0.0f;
}

/* The end of the Kalman period: the error state f->ex injected into the
 * nominal state, then zeroed. The low-passed specific force (and the
 * odometry's acceleration, which is subtracted from it) is kept in the
 * corrected frame, and so are the odometry's velocities: a correction is
 * no acceleration. */
static void inject(fusion_t *f)
{
    const fusion_settings_t *s = &f->s;
    float *ex = f->ex;
    fusion_quat_apply_earth_rotation(f->q, ex);
    rotate_small(f->acc_lp, ex);
    if (f->odo_on) {
        rotate_small(f->odo_v, ex);
        float *u = f->odo_u, u0 = u[0];
        u[0] -= ex[2] * u[1];
        u[1] += ex[2] * u0;
    }
    /* the drift: the model's mean takes eq. 18's time update towards its
     * fixed point C1 + C2 (factors of this period's time update); the
     * estimate follows the mean's change and keeps its offset from it (what
     * the corrections taught it, e.g. a temperature drift the model does not
     * know: eq. 18 on the estimate itself pulled that back to C1 + C2 within
     * T), then the correction, the clamp (C1 + C2 may lie beyond drift_max) */
    const float *a = f->a_kf;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        float dm = (1.0f - a[i]) * ((s->drift_c1[i] + s->drift_c2[i]) - f->drift_m[i]);
        f->drift_m[i] += dm;
        f->b[i] = clamp_abs(f->b[i] + dm + ex[3 + i], s->drift_max);
    }
    for (int i = 0; i < 6; i++) ex[i] = 0.0f;
    f->n_kf++;
}

/* The Kalman filter's work, spread over the kf_decimation samples of one
 * Kalman period so that every sample costs about the same. Four parts, part
 * i done at phase floor(i N / 4) of the period (N = kf_decimation):
 *   0 time update over the elapsed time T with the drift model (eq. 18 with
 *     Ts = T);
 *   1 accelerometer update;
 *   2 magnetometer update (with the latest valid field sample), and every
 *     64th period the bounds on the covariance;
 *   3 at rest the drift observation (one axis per period), then the
 *     injection of the error estimate into the nominal state.
 * The error state f->ex holds the pending corrections between the parts
 * (sequential updates: each innovation is taken relative to it). */
static void kf_phase(fusion_t *f, const float R[9], int rest)
{
    const fusion_settings_t *s = &f->s;
    uint32_t n = s->kf_decimation, p = f->kf_count;
    float *ex = f->ex;
    if (p == 0u) time_update(f, R);
    if (p == n / 4u) {
        verdict(f, FUSION_FLAG_ACC_REJECTED, acc_update(f, ex, rest));
        f->acc_dev = 0.0f;
    }
    if (p == (2u * n) / 4u) {
        verdict(f, FUSION_FLAG_MAG_REJECTED, f->mag_fresh && mag_update(f, R, f->raw_mag_last, ex));
        f->mag_fresh = 0;
        if ((f->n_kf & 63u) == 0u) fusion_cov_limit(&f->P, 4.0f, 4.0f * s->drift_init_sigma * s->drift_init_sigma);
    }
    if (p == (3u * n) / 4u) {
        if (rest) {
            /* At rest the low-passed gyro is the drift: one axis per period. */
            uint32_t ax = f->n_kf % 3u;
            fusion_kf_update(&f->P, ex, (int)(3u + ax), 1.0f, f->rest_gyr[ax] - f->b[ax],
                             s->rest_bias_sigma * s->rest_bias_sigma, 0u);
        }
        if (f->odo_on) odo_check(f);
        inject(f);
    }
    f->kf_count = (p + 1u >= n) ? 0u : p + 1u;
}

/* Wheel odometry, every sample (R: this sample's attitude, ae: its specific
 * force in the earth frame): da, the acceleration of the IMU point, earth
 * frame. The IMU point's velocity is the axle's, wheel_v along the heading
 * (the horizontal part of body x), plus the lever arm's, R (w x r) with
 * r = (0, 0, imu_height) in the body frame; its derivative (the difference
 * of two samples) is the whole acceleration the accelerometer sees besides
 * gravity: the axle's forward acceleration, the centripetal wheel_v x yaw
 * rate in turns, and the lever-arm terms h (pitch acceleration) and
 * h (pitch rate)^2. track() subtracts it from the specific force inside the
 * earth-frame low-pass: the same coefficient, the same delay, so acc_lp is
 * the low-passed gravity (and the noise of a differenced speed is low-passed
 * away). Slip and lift (odo_check, once per Kalman period): an observer
 * integrates the horizontal specific force and is pulled towards the
 * wheels' velocity over ODO_TAU_S; wheels that run away from it by more than
 * odo_tol for 20 ms are rejected (the observer's velocity replaces theirs,
 * so the difference stays consistent) until both agree within odo_tol / 2
 * for 0.3 s; every second of rejection the observer is re-synchronised to
 * the wheels (a steady offset does not matter: only the derivative is used).
 * Not checked while converging (the tilt error would look like a slip).
 * Returns the FUSION_FLAG_ODO_* bits (0: no reading, da not written). */
static uint32_t odometry(fusion_t *f, const fusion_sample_t *x, const float R[9], const float ae[3], float dt,
                         float da[3])
{
    const float vw = x->wheel_v;
    float hx = R[0], hy = R[3], n2 = hx * hx + hy * hy;
    if (!x->wheel_v_valid || !(__builtin_fabsf(vw) <= 100.0f) || !(n2 > 0.01f)) { /* NaN fails */
        f->odo_on = 0;  /* (what acc_lp holds stays compensated) */
        f->odo_rej = 0; /* (odo_rej is 0 whenever odo_on is 0) */
        return 0u;
    }
    float hn = 1.0f / fusion_sqrtf(n2), h = f->s.imu_height;
    const float *w = f->w;
    float hwy = h * w[1], hwx = h * w[0];
    float u[3] = {vw * hx * hn + (R[0] * hwy - R[1] * hwx), vw * hy * hn + (R[3] * hwy - R[4] * hwx),
                  R[6] * hwy - R[7] * hwx};
    float *o = f->odo_u, *oi = f->odo_i;
    if (!f->odo_on) { /* odometry (again): start the observer and the difference here */
        f->odo_on = 1;
        f->odo_bad_n = 0;
        o[0] = u[0];
        o[1] = u[1];
        oi[0] = oi[1] = 0.0f;
        memcpy(f->odo_v, u, sizeof u);
    }
    oi[0] += dt * ae[0]; /* the observer's integral of this Kalman period */
    oi[1] += dt * ae[1];
    f->odo_w[0] = u[0]; /* the wheels' velocity, for the period's check */
    f->odo_w[1] = u[1];
    if (f->odo_rej) { /* the observer's velocity stands in for the wheels' */
        u[0] = o[0] + oi[0];
        u[1] = o[1] + oi[1];
    }
    float inv_dt = 1.0f / dt;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        da[i] = (u[i] - f->odo_v[i]) * inv_dt;
        f->odo_v[i] = u[i];
    }
    return f->odo_rej ? FUSION_FLAG_ODO_REJECTED : FUSION_FLAG_ODO_USED;
}

/* The slip and lift check, once per Kalman period (see odometry()): the
 * observer takes the period's integral of the horizontal specific force;
 * the wheels' velocity of the last sample is compared with it. */
static void odo_check(fusion_t *f)
{
    float *o = f->odo_u, *oi = f->odo_i, *uw = f->odo_w;
    o[0] += oi[0];
    o[1] += oi[1];
    oi[0] = oi[1] = 0.0f;
    float e0 = uw[0] - o[0], e1 = uw[1] - o[1], e2 = e0 * e0 + e1 * e1, tol2 = f->s.odo_tol * f->s.odo_tol;
    /* acc_res: the disagreement's part that changes within 0.5 s, over
     * the pull time (a steady tilt error offsets it; it must not raise the
     * accelerometer's noise that corrects it) */
    float *em = f->odo_em, h0 = e0 - em[0], h1 = e1 - em[1], kr = f->k_res;
    em[0] += kr * h0;
    em[1] += kr * h1;
    f->acc_res += kr * ((h0 * h0 + h1 * h1) * (1.0f / (ODO_TAU_S * ODO_TAU_S)) - f->acc_res);
    if (f->converging) {
        f->odo_bad_n = 0;
    } else if (!f->odo_rej) {
        f->odo_bad_n = e2 > tol2 ? f->odo_bad_n + 1u : 0u;
        if (f->odo_bad_n >= f->odo_bad_max) {
            f->odo_rej = 1;
            f->odo_agree_n = 0;
            f->odo_rej_n = 0;
        }
    } else {
        f->odo_agree_n = 4.0f * e2 < tol2 ? f->odo_agree_n + 1u : 0u;
        const int agree = f->odo_agree_n >= f->odo_agree_max;
        if (agree || ++f->odo_rej_n >= f->odo_resync_max) {
            /* the wheels again (they agree), or the observer re-synchronised
             * to them: the velocity's step between the two is no acceleration */
            f->odo_v[0] += e0;
            f->odo_v[1] += e1;
            if (agree) {
                f->odo_rej = 0;
                f->odo_bad_n = 0;
            } else { /* still rejected: the observer is not pulled below */
                o[0] = uw[0];
                o[1] = uw[1];
                f->odo_rej_n = 0;
            }
        }
    }
    if (!f->odo_rej) {
        o[0] += f->k_odo * e0;
        o[1] += f->k_odo * e1;
    }
}

/* RK4 propagation with the drift-corrected rates (f->w: this sample's,
 * also the published rate). */
static void propagate(fusion_t *f, const fusion_sample_t *x, float dt)
{
    float *w1 = f->w;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) w1[i] = x->gyr[i] - f->b[i];
    if (FUSION_RK4_3POINT && !f->s.gyr_hold) { /* w0: the previous sample's rate */
        float w0[3];
        FUSION_UNROLL
        for (int i = 0; i < 3; i++) w0[i] = f->gyr_prev[i] - f->b[i];
        fusion_quat_rk4(f->q, w0, w1, dt);
    } else {
        fusion_quat_rk4_const(f->q, w1, dt);
    }
    if (FUSION_RK4_3POINT) memcpy(f->gyr_prev, x->gyr, sizeof f->gyr_prev);
}

/* The specific force in the earth frame (R: this sample's attitude),
 * low-passed: translational accelerations average out, gravity stays. In
 * the fast-convergence phase the low-pass is the running mean of the
 * samples since the start until that is the slower of the two. Also the
 * largest deviation of |a| from g since the last Kalman step. Returns the
 * odometry's FUSION_FLAG_ODO_* bits. */
static uint32_t specific_force(fusion_t *f, const fusion_sample_t *x, const float R[9], float dt)
{
    float ae[3], k = f->k_acc;
    if (f->converging) {
        /* the running mean, but no shorter than CONV_MEAN_MIN_S: a
         * differenced wheel speed's noise over a few samples is no mean */
        uint32_t n = ++f->conv_n;
        float km = 1.0f / (float)(n > f->conv_n_min ? n : f->conv_n_min);
        if (km > k) k = km;
    }
    fusion_mat_vec(R, x->acc, ae);
    /* the vehicle's own acceleration at the IMU, from the odometry (none:
     * 0, and ae - 0 has the bits of ae) */
    float da[3] = {0.0f, 0.0f, 0.0f};
    uint32_t odo = (x->wheel_v_valid | f->odo_on) ? odometry(f, x, R, ae, dt, da) : 0u;
    /* the low-pass; without odometry in use, acc_res, the running mean
     * square of the horizontal part of what it smooths away: the
     * acceleration nothing explains (with odometry: odo_check) */
    float dv[3];
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        dv[i] = (ae[i] - da[i]) - f->acc_lp[i];
        f->acc_lp[i] += k * dv[i];
    }
    if (!f->odo_on) f->acc_res += f->k_res_s * ((dv[0] * dv[0] + dv[1] * dv[1]) - f->acc_res);
    float dn = __builtin_fabsf(fusion_sqrtf(dot3(ae)) - f->g_ref);
    if (dn > f->acc_dev) f->acc_dev = dn;
    return odo;
}

/* At rest, the low-passed gyro is the drift: so it must lie within the
 * rest threshold of the drift estimate (a steady turn is no rest). A
 * vehicle on its wheels (odometry in use) balances: never at rest, but its
 * micro-motion passes the rest test. */
static int at_rest(const fusion_t *f, uint32_t odo)
{
    if (!(f->n_rest >= f->rest_n && !odo)) return 0;
    float gd[3];
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) gd[i] = f->rest_gyr[i] - f->b[i];
    return dot3(gd) < f->rest_gyr_th2;
}

/* One sample once initialised: RK4 propagation, the low-passed specific
 * force, the odometry, this sample's part of the Kalman period;
 * sets f->flags from fl and the verdicts. */
static void track(fusion_t *f, const fusion_sample_t *x, float dt, uint32_t fl, int mag_ok)
{
    const uint32_t conv = f->converging;
    propagate(f, x, dt);
    float R[9];
    fusion_quat_to_matrix(f->q, R);
    uint32_t odo = specific_force(f, x, R, dt);
    int rest = at_rest(f, odo);
    if (mag_ok) f->mag_fresh = 1; /* raw_mag_last holds it (stuck check) */
    f->kf_dt += dt;
    kf_phase(f, R, rest);
    fl |= f->last_flags | odo;
    if (conv) {
        if (f->conv_n >= f->conv_n_max) {
            converged(f);
        } else {
            fl |= FUSION_FLAG_INITIALISING;
        }
    }
    if (!mag_ok) fl |= FUSION_FLAG_MAG_REJECTED;
    if (rest) fl |= FUSION_FLAG_AT_REST;
    f->flags = fl;
}

/* Time: duplicates and time going backwards refused (0), gaps flagged
 * (FUSION_FLAG_GAP in *fl; a long one resets the filter, a short one is
 * the elapsed time *dt). */
static int check_time(fusion_t *f, const fusion_sample_t *x, float *dt, uint32_t *fl)
{
    if (!f->has_prev) return 1;
    uint32_t d = x->t_us - f->t_prev_us;
    if (d == 0u || d > 0x80000000u) {
        /* Two samples in a row behind the last accepted one, the second
         * less than a gap after the first: the IMU's clock restarted (an
         * IMU reset). Start again from the new clock instead of waiting
         * for the old one's time to come back. A single sample back in
         * time (an outlier) is only rejected. */
        uint32_t db = x->t_us - f->t_back_us;
        if (d != 0u && f->n_bad && f->has_back && db != 0u && db < 0x80000000u && (float)db <= f->gap_max_us) {
            fusion_reset(f);
            *fl = FUSION_FLAG_GAP;
            return 1;
        }
        f->has_back = d != 0u;
        f->t_back_us = x->t_us;
        return 0;
    }
    if ((float)d > f->gap_max_us) {
        fusion_reset(f);
        *fl = FUSION_FLAG_GAP;
    } else if (2u * d > 3u * f->period_us) {
        *fl |= FUSION_FLAG_GAP;
        *dt = (float)d * 1e-6f;
    }
    return 1;
}

/* A rejected sample (bad data, or time_ok 0: its time): counted (a run of
 * them is a FAULT); its flags. */
static uint32_t reject(fusion_t *f, const fusion_sample_t *x, uint32_t fl, int time_ok, float dt)
{
    fl |= FUSION_FLAG_SAMPLE_REJECTED | (f->flags & FUSION_FLAG_INITIALISING);
    f->n_bad++;
    if (time_ok) {
        if (f->initialised) {
            /* Keep time with the last good rate; never use the bad data.
             * The covariance grows as if the gyro were 10x noisier (at the
             * next Kalman time update, which covers this period too). */
            fusion_quat_rk4_const(f->q, f->w, dt);
            f->kf_dt += dt;
            f->kf_rejected_dt += dt;
        }
        f->t_prev_us = x->t_us;
        f->has_back = 0;
    }
    if (f->n_bad > f->max_bad_n) fl |= FUSION_FLAG_FAULT;
    f->flags = fl;
    return fl;
}

/* Not yet initialised, or converging: a still period (re-)initialises from
 * its means, whatever the fast-convergence phase has reached; the first
 * valid sample starts that phase. 1 when this sample did (f->flags set). */
static int start(fusion_t *f, const fusion_sample_t *x, uint32_t fl, int mag_ok)
{
    int still = init_step(f, x, mag_ok);
    f->has_prev = 1;
    if (!still && f->initialised) return 0;
    if (still) {
        reset_tracking(f);
    } else if (f->n_init == 0u) { /* a moving first sample: the attitude from it alone */
        memcpy(f->init_sum[0], x->acc, sizeof f->init_sum[0]);
        memcpy(f->init_sum[1], x->mag, sizeof f->init_sum[1]);
        f->n_init = 1;
        f->n_init_mag = (uint32_t)mag_ok;
    }
    initialise(f, still);
    if (FUSION_RK4_3POINT) memcpy(f->gyr_prev, x->gyr, sizeof f->gyr_prev);
    f->flags = still ? fl : fl | FUSION_FLAG_INITIALISING | FUSION_FLAG_ACC_REJECTED | FUSION_FLAG_MAG_REJECTED;
    return 1;
}

uint32_t fusion_step(fusion_t *f, const fusion_sample_t *x)
{
    const fusion_settings_t *s = &f->s;
    uint32_t fl = 0u;
    int ok = within(x->gyr, &s->gyr_range) && within(x->acc, &s->acc_range);
    int mag_ok = s->use_mag && x->mag_valid && within(x->mag, &s->mag_range);
    float dt = f->dt;
    int time_ok = check_time(f, x, &dt, &fl);

    /* Stuck sensors: bit-identical vectors for stuck_time. */
    f->n_same_gyr = same_count(f->n_same_gyr, f->raw_gyr_last, x->gyr);
    f->n_same_acc = same_count(f->n_same_acc, f->raw_acc_last, x->acc);
    if (f->n_same_gyr >= f->stuck_n || f->n_same_acc >= f->stuck_n) {
        fl |= FUSION_FLAG_STUCK | FUSION_FLAG_FAULT;
        ok = 0;
    }
    if (mag_ok) {
        f->n_same_mag = same_count(f->n_same_mag, f->raw_mag_last, x->mag);
        if (f->n_same_mag >= 20u * f->stuck_n) mag_ok = 0;
    }

    if (!ok || !time_ok) return reject(f, x, fl, time_ok, dt);
    f->n_bad = 0; /* (has_back counts only right after a rejected sample) */
    f->t_prev_us = x->t_us;
    f->n_total++;

    rest_detect(f, x);
    if (f->initialised != 2u && start(f, x, fl, mag_ok)) return f->flags;
    track(f, x, dt, fl, mag_ok);
    return f->flags;
}

uint32_t fusion_flags(const fusion_t *f)
{
    return f->flags;
}

void fusion_get_quat(const fusion_t *f, float q[4])
{
    memcpy(q, f->q, 4 * sizeof(float));
}

void fusion_get_euler(const fusion_t *f, fusion_euler_t *e)
{
    fusion_quat_to_euler(f->q, e);
}

void fusion_get_bias(const fusion_t *f, float b[3])
{
    memcpy(b, f->b, 3 * sizeof(float));
}

void fusion_get_rate(const fusion_t *f, float w[3])
{
    memcpy(w, f->w, 3 * sizeof(float));
}
