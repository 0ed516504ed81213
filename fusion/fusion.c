/* fusion.c — the fusion step: validation, initialisation, RK4 propagation,
 * Kalman corrections from accelerometer and magnetometer, rest detection.
 * See fusion.h for what it does and the conventions. */
#include "fusion.h"

#include <string.h>

#include "fusion_kf.h"
#include "fusion_math.h"
#include "fusion_quat.h"

void fusion_settings_default(fusion_settings_t *s)
{
    memset(s, 0, sizeof *s);
    s->rate_hz = 500.0f;
    s->use_mag = 1;
    s->gyr_hold = 1;

    s->gyr_noise = 0.004f;
    for (int i = 0; i < 3; i++) {
        s->drift_c1[i] = 0.0f;
        s->drift_c2[i] = 0.0f;
        s->drift_tau_s[i] = 600.0f;
    }
    s->drift_noise = 2.0e-4f;
    s->drift_init_sigma = 0.02f;
    s->drift_max = 0.2f;

    s->acc_sigma = 0.2f;
    s->acc_dyn_gain = 0.0f;
    s->acc_reject = 150.0f;
    s->acc_tau_s = 2.0f;

    s->mag_sigma = 0.5f;
    s->mag_norm_tol = 0.15f;
    s->mag_dip_tol = 10.0f * FUSION_DEG;
    s->mag_declination = 0.0f;

    s->rest_gyr_th = 2.0f * FUSION_DEG;
    s->rest_acc_th = 0.5f;
    s->rest_time_s = 1.5f;
    s->rest_bias_sigma = 0.01f;

    s->init_time_s = 0.5f;
    s->init_timeout_s = 3.0f;

    s->gyr_range = 34.9f;  /* 2000 deg/s */
    s->acc_range = 156.9f; /* 16 g */
    s->mag_range = 4900.0f;
    s->stuck_time_s = 0.2f;
    s->max_gap_periods = 50.0f;
}

static int in_range(float v, float lo, float hi)
{
    return v >= lo && v <= hi; /* false for NaN */
}

int fusion_init(fusion_t *f, const fusion_settings_t *s)
{
    if (!f || !s) return FUSION_E_SETTINGS;
    int ok = in_range(s->rate_hz, 20.0f, 4000.0f) && in_range(s->gyr_noise, 0.0f, 1.0f)
             && in_range(s->drift_noise, 0.0f, 1.0f) && in_range(s->drift_init_sigma, 0.0f, 1.0f)
             && in_range(s->drift_max, 0.0f, 2.0f) && in_range(s->acc_sigma, 1e-4f, 10.0f)
             && in_range(s->acc_dyn_gain, 0.0f, 1e4f) && in_range(s->acc_reject, 0.0f, 200.0f)
             && in_range(s->acc_tau_s, 0.0f, 100.0f) && in_range(s->mag_sigma, 1e-4f, 10.0f)
             && in_range(s->mag_norm_tol, 0.0f, 10.0f) && in_range(s->mag_dip_tol, 0.0f, FUSION_PI)
             && in_range(s->mag_declination, -FUSION_PI, FUSION_PI)
             && in_range(s->rest_gyr_th, 0.0f, 10.0f) && in_range(s->rest_acc_th, 0.0f, 100.0f)
             && in_range(s->rest_time_s, 0.0f, 100.0f) && in_range(s->rest_bias_sigma, 1e-6f, 1.0f)
             && in_range(s->init_time_s, 0.0f, 60.0f) && in_range(s->init_timeout_s, 0.0f, 600.0f)
             && in_range(s->gyr_range, 0.1f, 1000.0f) && in_range(s->acc_range, 1.0f, 10000.0f)
             && in_range(s->mag_range, 1.0f, 1e6f) && in_range(s->stuck_time_s, 0.0f, 60.0f)
             && in_range(s->max_gap_periods, 1.5f, 1e6f) && s->use_mag <= 1 && s->gyr_hold <= 1;
    for (int i = 0; i < 3; i++) {
        ok = ok && in_range(s->drift_tau_s[i], 1e-3f, 1e7f) && in_range(s->drift_c1[i], -2.0f, 2.0f)
             && in_range(s->drift_c2[i], -2.0f, 2.0f);
    }
    if (!ok) return FUSION_E_SETTINGS;

    memset(f, 0, sizeof *f);
    f->s = *s;
    f->dt = 1.0f / s->rate_hz;
    f->period_us = (uint32_t)(1e6f / s->rate_hz + 0.5f);
    for (int i = 0; i < 3; i++) {
        float tau = s->drift_tau_s[i];
        f->a_drift[i] = tau / (tau + f->dt);
        f->u_drift[i] = f->dt / (tau + f->dt) * (s->drift_c1[i] + s->drift_c2[i]);
        f->qb[i] = s->drift_noise * s->drift_noise * f->dt;
    }
    f->qa = s->gyr_noise * s->gyr_noise * f->dt;
    f->k_acc = s->acc_tau_s > 0.0f ? f->dt / (s->acc_tau_s + f->dt) : 1.0f;
    f->k_rest = f->dt / (0.5f + f->dt);
    f->rest_n = (uint32_t)(s->rest_time_s * s->rate_hz + 0.5f);
    f->init_n = (uint32_t)(s->init_time_s * s->rate_hz + 0.5f);
    if (f->init_n < 1u) f->init_n = 1u;
    f->init_timeout_n = (uint32_t)(s->init_timeout_s * s->rate_hz + 0.5f);
    f->stuck_n = (uint32_t)(s->stuck_time_s * s->rate_hz + 0.5f);
    if (f->stuck_n < 2u) f->stuck_n = 2u;
    f->max_bad_n = (uint32_t)(0.05f * s->rate_hz + 0.5f) + 1u;
    fusion_reset(f);
    return FUSION_OK;
}

static void start_init_window(fusion_t *f)
{
    f->n_init = 0;
    f->n_init_mag = 0;
    for (int i = 0; i < 3; i++) f->init_acc[i] = f->init_mag[i] = f->init_gyr[i] = 0.0f;
}

void fusion_reset(fusion_t *f)
{
    f->q[0] = 1.0f;
    f->q[1] = f->q[2] = f->q[3] = 0.0f;
    for (int i = 0; i < 3; i++) f->b[i] = f->w[i] = 0.0f;
    f->initialised = 0;
    f->has_prev = 0;
    f->n_total = 0;
    f->n_rest = 0;
    f->n_bad = 0;
    f->flags = FUSION_FLAG_INITIALISING;
    start_init_window(f);
}

static float norm3(const float v[3])
{
    return fusion_sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void mat_vec(const float R[9], const float v[3], float o[3])
{
    o[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    o[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    o[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

static int all_finite(const float v[3])
{
    return fusion_isfinitef(v[0]) && fusion_isfinitef(v[1]) && fusion_isfinitef(v[2]);
}

static int within(const float v[3], float lim)
{
    return v[0] <= lim && v[0] >= -lim && v[1] <= lim && v[1] >= -lim && v[2] <= lim && v[2] >= -lim;
}

/* Counts consecutive bit-identical vectors. */
static uint32_t same_count(uint32_t n, float last[3], const float v[3])
{
    n = (memcmp(last, v, 3 * sizeof(float)) == 0) ? n + 1u : 0u;
    memcpy(last, v, 3 * sizeof(float));
    return n;
}

/* Heading of the horizontal part of an earth-frame field vector, measured
 * counter-clockwise from +y (North). */
static float field_heading(const float me[3])
{
    return fusion_atan2f(-me[0], me[1]);
}

/* Attitude from averaged accelerometer (roll, pitch: eqs. 2-3 done right)
 * and, when available, the tilt-compensated magnetometer heading. */
static void initialise(fusion_t *f, int still)
{
    const fusion_settings_t *s = &f->s;
    float n = (float)f->n_init;
    float a[3], g[3];
    for (int i = 0; i < 3; i++) {
        a[i] = f->init_acc[i] / n;
        g[i] = f->init_gyr[i] / n;
    }
    fusion_euler_t e = {0.0f, 0.0f, 0.0f};
    e.roll = fusion_atan2f(a[1], a[2]);
    e.pitch = fusion_atan2f(-a[0], fusion_sqrtf(a[1] * a[1] + a[2] * a[2]));
    fusion_quat_from_euler(&e, f->q);
    f->g_ref = norm3(a);
    if (!(f->g_ref > 5.0f && f->g_ref < 15.0f)) f->g_ref = 9.81f;

    float var_a[3] = {0.02f * 0.02f, 0.02f * 0.02f, 0.1f * 0.1f};
    f->mag_ref_norm = 0.0f;
    if (s->use_mag && f->n_init_mag > 0u) {
        float m[3], me[3], R[9];
        for (int i = 0; i < 3; i++) m[i] = f->init_mag[i] / (float)f->n_init_mag;
        fusion_quat_to_matrix(f->q, R);
        mat_vec(R, m, me);
        float nm = norm3(me);
        if (nm > 0.0f && me[0] * me[0] + me[1] * me[1] > 0.01f * nm * nm) {
            float th[3] = {0.0f, 0.0f, fusion_wrap_pi(-s->mag_declination - field_heading(me))};
            fusion_quat_apply_earth_rotation(f->q, th);
            f->mag_ref_norm = nm;
            f->mag_ref_dip = -me[2] / nm;
        }
    } else {
        var_a[2] = 1e-4f; /* 6D: heading is arbitrary but starts known (0) */
    }
    float sb = still ? s->drift_init_sigma * 0.25f : s->drift_init_sigma;
    float var_b[3] = {sb * sb, sb * sb, sb * sb};
    if (!still) var_a[0] = var_a[1] = 0.1f * 0.1f;
    fusion_cov_init(&f->P, var_a, var_b);
    for (int i = 0; i < 3; i++) {
        f->b[i] = still ? g[i] : 0.0f;
        if (f->b[i] > s->drift_max) f->b[i] = s->drift_max;
        if (f->b[i] < -s->drift_max) f->b[i] = -s->drift_max;
        f->rest_gyr[i] = g[i];
        f->rest_acc[i] = a[i];
    }
    float R[9];
    fusion_quat_to_matrix(f->q, R);
    mat_vec(R, a, f->acc_lp);
    f->initialised = 1;
    f->n_rest = 0;
}

/* Accumulates the still period; initialises when it is long enough, or
 * after the timeout from whatever the last window holds. */
static void init_step(fusion_t *f, const fusion_sample_t *x, int mag_ok)
{
    const fusion_settings_t *s = &f->s;
    if (f->n_init > 0u) {
        float dg = 0.0f, da = 0.0f;
        for (int i = 0; i < 3; i++) {
            float e1 = x->gyr[i] - f->init_gyr0[i], e2 = x->acc[i] - f->init_acc0[i];
            dg += e1 * e1;
            da += e2 * e2;
        }
        float tg = 2.0f * s->rest_gyr_th, ta = 2.0f * s->rest_acc_th;
        if (dg > tg * tg || da > ta * ta) start_init_window(f);
    }
    if (f->n_init == 0u) {
        memcpy(f->init_gyr0, x->gyr, sizeof f->init_gyr0);
        memcpy(f->init_acc0, x->acc, sizeof f->init_acc0);
    }
    for (int i = 0; i < 3; i++) {
        f->init_acc[i] += x->acc[i];
        f->init_gyr[i] += x->gyr[i];
        if (mag_ok) f->init_mag[i] += x->mag[i];
    }
    f->n_init++;
    if (mag_ok) f->n_init_mag++;
    if (f->n_init >= f->init_n) {
        initialise(f, 1);
    } else if (f->n_total >= f->init_timeout_n) {
        initialise(f, 0);
    }
}

/* Accelerometer: roll/pitch correction. r = horizontal part of the measured
 * up direction in the (estimated) earth frame: (-dtheta_y, dtheta_x). */
static void acc_update(fusion_t *f, const float R[9], const float acc[3], float x[6], int rest)
{
    const fusion_settings_t *s = &f->s;
    float ae[3];
    mat_vec(R, acc, ae);
    float na = norm3(ae);
    float dn = na - f->g_ref;
    const float *v = ae;
    if (f->k_acc < 1.0f) {
        for (int i = 0; i < 3; i++) f->acc_lp[i] += f->k_acc * (ae[i] - f->acc_lp[i]);
        v = f->acc_lp;
    }
    if (!(dn < s->acc_reject && dn > -s->acc_reject)) {
        f->flags |= FUSION_FLAG_ACC_REJECTED;
        return;
    }
    float nv = norm3(v);
    if (!(nv > 0.5f * f->g_ref)) {
        f->flags |= FUSION_FLAG_ACC_REJECTED;
        return;
    }
    float inv = 1.0f / nv;
    float r = s->acc_sigma * s->acc_sigma * (1.0f + s->acc_dyn_gain * dn * dn);
    if (rest) r *= 0.25f;
    fusion_kf_update(&f->P, x, 1, -1.0f, v[0] * inv, r);
    fusion_kf_update(&f->P, x, 0, 1.0f, v[1] * inv, r);
}

/* Magnetometer: heading only (never tilts), rejected while disturbed. */
static void mag_update(fusion_t *f, const float R[9], const float mag[3], float x[6])
{
    const fusion_settings_t *s = &f->s;
    float me[3];
    mat_vec(R, mag, me);
    float nm = norm3(me);
    float h2 = me[0] * me[0] + me[1] * me[1];
    if (!(f->mag_ref_norm > 0.0f)) {
        /* No reference yet (no field at initialisation): learn it now. */
        if (nm > 0.0f && h2 > 0.01f * nm * nm) {
            f->mag_ref_norm = nm;
            f->mag_ref_dip = -me[2] / nm;
        }
        f->flags |= FUSION_FLAG_MAG_REJECTED;
        return;
    }
    float rel = nm / f->mag_ref_norm - 1.0f;
    float dip = -me[2] / nm;
    float ddip = fusion_asinf(dip) - fusion_asinf(f->mag_ref_dip);
    if (!(rel < s->mag_norm_tol && rel > -s->mag_norm_tol) || !(ddip < s->mag_dip_tol && ddip > -s->mag_dip_tol)
        || !(h2 > 0.01f * nm * nm)) {
        f->flags |= FUSION_FLAG_MAG_REJECTED;
        return;
    }
    float innov = fusion_wrap_pi(field_heading(me) + s->mag_declination);
    fusion_kf_update_no_tilt(&f->P, x, 2, -1.0f, innov, s->mag_sigma * s->mag_sigma);
}

uint32_t fusion_step(fusion_t *f, const fusion_sample_t *x)
{
    const fusion_settings_t *s = &f->s;
    uint32_t fl = f->flags & FUSION_FLAG_INITIALISING;
    int ok = all_finite(x->gyr) && all_finite(x->acc) && within(x->gyr, s->gyr_range)
             && within(x->acc, s->acc_range);
    int mag_ok = s->use_mag && x->mag_valid && all_finite(x->mag) && within(x->mag, s->mag_range);

    /* Time: reject duplicates and time going backwards; flag gaps. */
    float dt = f->dt;
    int time_ok = 1;
    if (f->has_prev) {
        uint32_t d = x->t_us - f->t_prev_us;
        if (d == 0u || d > 0x80000000u) {
            time_ok = 0;
        } else if ((float)d > s->max_gap_periods * (float)f->period_us) {
            fusion_reset(f);
            fl = FUSION_FLAG_INITIALISING | FUSION_FLAG_GAP;
        } else if (2u * d > 3u * f->period_us) {
            fl |= FUSION_FLAG_GAP;
            dt = (float)d * 1e-6f;
        }
    }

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

    if (!ok || !time_ok) {
        fl |= FUSION_FLAG_SAMPLE_REJECTED;
        f->n_bad++;
        if (time_ok && f->initialised) {
            /* Keep time with the last good rate; never use the bad data. */
            float hw[3] = {f->w[0], f->w[1], f->w[2]};
            float R[9];
            fusion_quat_rk4(f->q, hw, hw, dt);
            fusion_quat_to_matrix(f->q, R);
            fusion_kf_predict(&f->P, R, dt, f->a_drift, f->qa * 100.0f, f->qb);
        }
        if (time_ok) f->t_prev_us = x->t_us;
        if (f->n_bad > f->max_bad_n) fl |= FUSION_FLAG_FAULT;
        f->flags = fl;
        return fl;
    }
    f->n_bad = 0;
    f->t_prev_us = x->t_us;
    f->n_total++;

    if (!f->initialised) {
        init_step(f, x, mag_ok);
        memcpy(f->gyr_prev, x->gyr, sizeof f->gyr_prev);
        f->has_prev = 1;
        if (!f->initialised) {
            f->flags = fl | FUSION_FLAG_INITIALISING | FUSION_FLAG_ACC_REJECTED | FUSION_FLAG_MAG_REJECTED;
            return f->flags;
        }
        f->flags = fl & ~FUSION_FLAG_INITIALISING;
        for (int i = 0; i < 3; i++) f->w[i] = x->gyr[i] - f->b[i];
        return f->flags;
    }
    fl &= ~FUSION_FLAG_INITIALISING;
    f->flags = fl;

    /* Drift model (eq. 18) and RK4 propagation with the corrected rates. */
    float w0[3], w1[3];
    for (int i = 0; i < 3; i++) {
        f->b[i] = f->a_drift[i] * f->b[i] + f->u_drift[i];
        w0[i] = (s->gyr_hold ? x->gyr[i] : f->gyr_prev[i]) - f->b[i];
        w1[i] = x->gyr[i] - f->b[i];
    }
    memcpy(f->gyr_prev, x->gyr, sizeof f->gyr_prev);
    fusion_quat_rk4(f->q, w0, w1, dt);
    float R[9];
    fusion_quat_to_matrix(f->q, R);
    fusion_kf_predict(&f->P, R, dt, f->a_drift, f->qa, f->qb);

    /* Rest detection on low-passed raw signals (body frame). */
    float dg = 0.0f, da = 0.0f;
    for (int i = 0; i < 3; i++) {
        f->rest_gyr[i] += f->k_rest * (x->gyr[i] - f->rest_gyr[i]);
        f->rest_acc[i] += f->k_rest * (x->acc[i] - f->rest_acc[i]);
        float e1 = x->gyr[i] - f->rest_gyr[i], e2 = x->acc[i] - f->rest_acc[i];
        dg += e1 * e1;
        da += e2 * e2;
    }
    if (dg < s->rest_gyr_th * s->rest_gyr_th && da < s->rest_acc_th * s->rest_acc_th) {
        if (f->n_rest < 0xffffffffu) f->n_rest++;
    } else {
        f->n_rest = 0;
    }
    int rest = f->rest_n > 0u && f->n_rest >= f->rest_n;

    float ex[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    acc_update(f, R, x->acc, ex, rest);
    if (mag_ok) {
        mag_update(f, R, x->mag, ex);
    } else {
        f->flags |= FUSION_FLAG_MAG_REJECTED;
    }
    if (rest) {
        f->flags |= FUSION_FLAG_AT_REST;
        float rv = s->rest_bias_sigma * s->rest_bias_sigma;
        for (int i = 0; i < 3; i++) fusion_kf_update(&f->P, ex, 3 + i, 1.0f, f->rest_gyr[i] - f->b[i], rv);
    }

    /* Inject the error estimate into the nominal state. */
    fusion_quat_apply_earth_rotation(f->q, ex);
    if (f->k_acc < 1.0f) {
        /* keep the low-passed vector in the corrected earth frame */
        float c[3] = {ex[1] * f->acc_lp[2] - ex[2] * f->acc_lp[1], ex[2] * f->acc_lp[0] - ex[0] * f->acc_lp[2],
                      ex[0] * f->acc_lp[1] - ex[1] * f->acc_lp[0]};
        for (int i = 0; i < 3; i++) f->acc_lp[i] += c[i];
    }
    for (int i = 0; i < 3; i++) {
        float b = f->b[i] + ex[3 + i];
        if (b > s->drift_max) b = s->drift_max;
        if (b < -s->drift_max) b = -s->drift_max;
        f->b[i] = b;
        f->w[i] = x->gyr[i] - b;
    }
    fusion_cov_limit(&f->P, 4.0f, 1e-12f, s->drift_init_sigma * s->drift_init_sigma * 4.0f);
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
