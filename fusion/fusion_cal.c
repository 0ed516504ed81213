/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_cal.c — IMU calibration apply and its parameter table
 * (fusion_cal.h).
 */
#include "fusion_cal.h"

#include <string.h>

#define CAL_OFF(field, i) ((uint16_t)(offsetof(fusion_cal_t, field) + sizeof(float) * (i)))
#define VEC(name, field, unit, lim) \
    {"cal." name "_x", unit, -(lim), (lim), CAL_OFF(field, 0)}, \
        {"cal." name "_y", unit, -(lim), (lim), CAL_OFF(field, 1)}, \
    { \
        "cal." name "_z", unit, -(lim), (lim), CAL_OFF(field, 2) \
    }
#define MEL(name, field, r, c, dlo, dhi, off) \
    { \
        "cal." name "_" #r #c, "", (r) == (c) ? (dlo) : -(off), (r) == (c) ? (dhi) : (off), \
            CAL_OFF(field, 3 * (r) + (c)) \
    }
#define MAT(name, field, dlo, dhi, off) \
    MEL(name, field, 0, 0, dlo, dhi, off), MEL(name, field, 0, 1, dlo, dhi, off), \
        MEL(name, field, 0, 2, dlo, dhi, off), MEL(name, field, 1, 0, dlo, dhi, off), \
        MEL(name, field, 1, 1, dlo, dhi, off), MEL(name, field, 1, 2, dlo, dhi, off), \
        MEL(name, field, 2, 0, dlo, dhi, off), MEL(name, field, 2, 1, dlo, dhi, off), \
        MEL(name, field, 2, 2, dlo, dhi, off)

static const fusion_cal_param_t k_params[FUSION_CAL_PARAMS] = {
    VEC("gyr_bias", gyr_bias, "rad/s", 0.5f),    VEC("acc_offset", acc_offset, "m/s^2", 5.0f),
    MAT("acc_m", acc_m, 0.5f, 2.0f, 0.2f),       VEC("mag_hard", mag_hard, "uT", 2000.0f),
    MAT("mag_soft", mag_soft, 0.2f, 5.0f, 2.0f),
};

void fusion_cal_default(fusion_cal_t *c)
{
    memset(c, 0, sizeof *c);
    for (int i = 0; i < 3; i++) {
        c->acc_m[4 * i] = 1.0f;
        c->mag_soft[4 * i] = 1.0f;
    }
}

const fusion_cal_param_t *fusion_cal_param_at(size_t i)
{
    return i < FUSION_CAL_PARAMS ? &k_params[i] : NULL;
}

const fusion_cal_param_t *fusion_cal_param_find(const char *name)
{
    if (name == NULL) {
        return NULL;
    }
    for (size_t i = 0; i < FUSION_CAL_PARAMS; i++) {
        if (strcmp(k_params[i].name, name) == 0) {
            return &k_params[i];
        }
    }
    return NULL;
}

float *fusion_cal_field(fusion_cal_t *c, const fusion_cal_param_t *p)
{
    return (float *)(void *)((unsigned char *)c + p->offset);
}

static float det3(const float m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

hal_status_t fusion_cal_check(const fusion_cal_t *c)
{
    if (c == NULL) {
        return FUSION_E_SETTINGS;
    }
    fusion_cal_t t = *c;
    for (size_t i = 0; i < FUSION_CAL_PARAMS; i++) {
        float v = *fusion_cal_field(&t, &k_params[i]);
        if (!(v >= k_params[i].lo && v <= k_params[i].hi)) { /* also false for NaN */
            return FUSION_E_SETTINGS;
        }
    }
    float da = det3(c->acc_m), dm = det3(c->mag_soft);
    if (!(da >= 0.5f && da <= 2.0f) || !(dm >= 0.05f && dm <= 20.0f)) {
        return FUSION_E_SETTINGS;
    }
    return FUSION_OK;
}

static void affine(const float m[9], const float off[3], float v[3])
{
    float d0 = v[0] - off[0], d1 = v[1] - off[1], d2 = v[2] - off[2];
    v[0] = m[0] * d0 + m[1] * d1 + m[2] * d2;
    v[1] = m[3] * d0 + m[4] * d1 + m[5] * d2;
    v[2] = m[6] * d0 + m[7] * d1 + m[8] * d2;
}

void fusion_cal_apply(const fusion_cal_t *c, fusion_sample_t *x)
{
    x->gyr[0] -= c->gyr_bias[0];
    x->gyr[1] -= c->gyr_bias[1];
    x->gyr[2] -= c->gyr_bias[2];
    affine(c->acc_m, c->acc_offset, x->acc);
    if (x->mag_valid) {
        affine(c->mag_soft, c->mag_hard, x->mag);
    }
}
