/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_fusion — libFuzzer target: fusion_step() fed raw float bits.
 *
 * Input: byte 0 picks the settings and the start:
 *   bits 0..1  settings: 0 the defaults (9D), 1 the defaults in 6D, 2 the
 *              firmware's (fw_config_default: acc_res_gain 100, no rest
 *              detection), 3 the defaults with gyr_hold = 0 (3-point RK4)
 *   bit 2      start from a filter initialised on 2 s of still data (a
 *              snapshot taken once), else from fusion_init
 *   FUZZ_SETTINGS builds only (target fuzz_fusion_settings): then one
 *   4-byte word per setting value (rate_hz, then FUSION_SETTINGS order, a
 *   per-axis setting three): bit 0 clear keeps the default, else bits 1..2
 *   pick the accepted range's low end, its high end, a log-uniform or a
 *   uniform value in it (fusion.h's [lo, hi]), the high 24 bits placing it;
 *   settings a joint constraint refuses are skipped.
 * Then 46-byte samples: byte 0 = how to read the rest: bit 0 time is the
 *   previous + the next 2 bytes (else the 4 bytes raw), bit 1 the floats
 *   are small perturbations (int8 steps) of a still sample (else raw
 *   binary32 bits: NaN, inf, denormals, huge), bit 2 mag_valid, bit 3
 *   wheel_v_valid; bytes 41..44 the wheel speed (raw bits, or byte 41 as
 *   int8 steps of 0.1 m/s).
 * Invariants after every step (abort on failure):
 *   - the quaternion is finite and | |q| - 1 | <= 1e-5;
 *   - roll, pitch, yaw finite; |bias| <= drift_max on each axis;
 *   - bad input is flagged: a non-finite or over-range gyro/accelerometer
 *     component, or a timestamp equal to the previous one, sets
 *     SAMPLE_REJECTED; a timestamp behind the previous one sets
 *     SAMPLE_REJECTED, or GAP when it is the fusion's IMU-clock restart
 *     (the second sample in a row behind); a rejected
 *     sample leaves the attitude finite.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_check.h"
#include "fusion.h"
#include "fw_app.h"

#define SAMPLE_BYTES 46u

#ifdef FUZZ_SETTINGS
/* Settings from the input: one 4-byte word per setting value, in
 * FUSION_SETTINGS order (rate_hz first, a per-axis setting takes three). */
typedef struct words {
    const uint8_t *p;
    size_t n;
} words_t;

static uint32_t next_word(words_t *w)
{
    uint32_t v = 0;
    if (w->n >= 4) {
        memcpy(&v, w->p, 4);
        w->p += 4;
        w->n -= 4;
    } else {
        w->n = 0; /* out of input: the rest keep their defaults */
    }
    return v;
}

/* bit 0 clear: the default; else bits 1..2: low end, high end, log-uniform
 * or uniform in [lo, hi], the high 24 bits placing it. */
static float pick(words_t *w, float def, float lo, float hi)
{
    uint32_t u = next_word(w);
    if (!(u & 1u)) {
        return def;
    }
    double fr = (double)(u >> 8) / 16777215.0, dl = (double)lo, dh = (double)hi;
    double v;
    switch ((u >> 1) & 3u) {
    case 0:
        v = dl;
        break;
    case 1:
        v = dh;
        break;
    case 2:
        v = dl > 0.0 ? dl * pow(dh / dl, fr) : dl + (dh - dl) * fr;
        break;
    default:
        v = dl + (dh - dl) * fr;
        break;
    }
    float f = (float)v;
    return f < lo ? lo : f > hi ? hi : f; /* float rounding */
}

#define FZ_SET_F32(name, def, lo, hi) fs->name = pick(w, def, lo, hi);
#define FZ_SET_V3(name, def, lo, hi) \
    for (int k_ = 0; k_ < 3; k_++) fs->name[k_] = pick(w, def, lo, hi);
#define FZ_SET_U8(name, def, lo, hi)                          fs->name = (uint8_t)pick(w, (float)(def), lo, hi);
#define FZ_SET_(name, kind, unit, def, lo, hi, id, cls, desc) FZ_SET_##kind(name, def, lo, hi)

static void settings_from(words_t *w, fusion_settings_t *fs)
{
    fusion_settings_default(fs);
    fs->rate_hz = pick(w, fs->rate_hz, 20.0f, 4000.0f);
    FUSION_SETTINGS(FZ_SET_)
}
#endif

static fusion_settings_t g_set[4];
static fusion_t g_warm[4];
static fusion_t g_f;
static uint32_t g_warm_t[4];
static int g_ready;

static const float k_still_acc[3] = {0.0f, 0.0f, 9.81f};
static const float k_still_mag[3] = {0.0f, 20.0f, -40.0f};

static void still_sample(fusion_sample_t *x, uint32_t t, uint32_t k)
{
    float n = 0.001f * (float)((k * 7u) % 5u) - 0.002f; /* never bit-identical: no stuck sensor */
    x->t_us = t;
    for (int i = 0; i < 3; i++) {
        x->gyr[i] = 0.0005f * n * (float)(i + 1);
        x->acc[i] = k_still_acc[i] + n;
        x->mag[i] = k_still_mag[i] + 10.0f * n;
    }
    x->mag_valid = 1;
    x->wheel_v = 0.0f;
    x->wheel_v_valid = 0;
}

static void setup(void)
{
    for (int p = 0; p < 4; p++) {
        fusion_settings_default(&g_set[p]);
        if (p == 1) g_set[p].use_mag = 0;
        if (p == 2) {
            fw_config_t c;
            fw_config_default(&c);
            g_set[p] = c.fusion;
            g_set[p].rate_hz = c.rate_hz;
        }
        if (p == 3) g_set[p].gyr_hold = 0;
        FUZZ_CHECK(fusion_init(&g_warm[p], &g_set[p]) == FUSION_OK);
        uint32_t period = (uint32_t)(1e6f / g_set[p].rate_hz + 0.5f);
        uint32_t t = 1000u;
        for (uint32_t k = 0; k < 2u * (uint32_t)g_set[p].rate_hz; k++) {
            fusion_sample_t x;
            still_sample(&x, t, k);
            fusion_step(&g_warm[p], &x);
            t += period;
        }
        FUZZ_CHECK(!(fusion_flags(&g_warm[p]) & FUSION_FLAG_INITIALISING));
        g_warm_t[p] = t - period;
    }
    g_ready = 1;
}

static float get_f32(const uint8_t *p)
{
    float f;
    memcpy(&f, p, sizeof f);
    return f;
}

static uint32_t get_u32(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

static int finite3(const float *v)
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static int within3(const float *v, float lim)
{
    return fabsf(v[0]) <= lim && fabsf(v[1]) <= lim && fabsf(v[2]) <= lim;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        setup();
    }
    if (size < 1) {
        return 0;
    }
    uint8_t mode = data[0];
    int p = mode & 3;
    data++;
    size--;
    const fusion_settings_t *s = &g_set[p];
    uint32_t t_prev = 0;
#ifdef FUZZ_SETTINGS
    static fusion_settings_t fs;
    words_t w = {data, size};
    settings_from(&w, &fs);
    data = w.p;
    size = w.n;
    (void)p;
    if (fusion_init(&g_f, &fs) != FUSION_OK) {
        return 0; /* a joint constraint refused it */
    }
    s = &fs;
#else
    if (mode & 4u) {
        g_f = g_warm[p];
        t_prev = g_warm_t[p];
    } else {
        FUZZ_CHECK(fusion_init(&g_f, s) == FUSION_OK);
    }
#endif
    for (size_t k = 0; k + SAMPLE_BYTES <= size; k += SAMPLE_BYTES) {
        const uint8_t *r = data + k;
        fusion_sample_t x;
        uint32_t t = (r[0] & 1u) ? t_prev + (uint32_t)(r[1] | (r[2] << 8)) : get_u32(r + 1);
        if (r[0] & 2u) {
            still_sample(&x, t, (uint32_t)k);
            for (int i = 0; i < 3; i++) {
                x.gyr[i] += 0.01f * (float)(int8_t)r[5 + i];
                x.acc[i] += 0.1f * (float)(int8_t)r[8 + i];
                x.mag[i] += 0.5f * (float)(int8_t)r[11 + i];
            }
            x.wheel_v = 0.1f * (float)(int8_t)r[41];
        } else {
            x.t_us = t;
            for (int i = 0; i < 3; i++) {
                x.gyr[i] = get_f32(r + 5 + 4 * i);
                x.acc[i] = get_f32(r + 17 + 4 * i);
                x.mag[i] = get_f32(r + 29 + 4 * i);
            }
            x.wheel_v = get_f32(r + 41);
        }
        x.mag_valid = (uint8_t)((r[0] >> 2) & 1u);
        x.wheel_v_valid = (uint8_t)((r[0] >> 3) & 1u);
        /* what the fusion takes as the previous time (public fields, read only) */
        int has_prev_f = g_f.has_prev != 0;
        uint32_t d = x.t_us - g_f.t_prev_us;
        uint32_t fl = fusion_step(&g_f, &x);

        float q[4], b[3];
        fusion_euler_t e;
        fusion_get_quat(&g_f, q);
        fusion_get_bias(&g_f, b);
        fusion_get_euler(&g_f, &e);
        FUZZ_CHECK(isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2]) && isfinite(q[3]));
        double q0 = (double)q[0], q1 = (double)q[1], q2 = (double)q[2], q3 = (double)q[3];
        double nq = sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
        FUZZ_CHECK(fabs(nq - 1.0) <= 1e-5);
        FUZZ_CHECK(isfinite(e.roll) && isfinite(e.pitch) && isfinite(e.yaw));
        FUZZ_CHECK(finite3(b) && within3(b, s->drift_max));
        /* a non-finite or over-range gyro/accelerometer, or a timestamp equal
         * to the previous one, is always rejected; a timestamp behind the
         * previous one is rejected or, the second time in a row (an IMU
         * clock restart), restarts the filter (GAP) */
        int bad_value = !finite3(x.gyr) || !finite3(x.acc) || !within3(x.gyr, s->gyr_range) ||
                        !within3(x.acc, s->acc_range) || (has_prev_f && d == 0u);
        int back = has_prev_f && d > 0x80000000u;
        int rejected = (fl & FUSION_FLAG_SAMPLE_REJECTED) != 0;
        if ((bad_value && !rejected) || (back && !rejected && !(fl & FUSION_FLAG_GAP))) {
            fprintf(stderr, "sample %zu: t_us %u (previous %u, had one %d), gyr %a %a %a, acc %a %a %a, flags 0x%x\n",
                    k / SAMPLE_BYTES, (unsigned)x.t_us, (unsigned)(x.t_us - d), has_prev_f, (double)x.gyr[0],
                    (double)x.gyr[1], (double)x.gyr[2], (double)x.acc[0], (double)x.acc[1], (double)x.acc[2],
                    (unsigned)fl);
            FUZZ_CHECK(!bad_value || rejected);
            FUZZ_CHECK(!back || rejected || (fl & FUSION_FLAG_GAP));
        }
        t_prev = x.t_us;
    }
    return 0;
}
