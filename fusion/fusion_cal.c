/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_cal.c — IMU calibration: its defaults and range check from
 * FUSION_CAL_SETTINGS, and the per-sample apply (fusion_cal.h). The names,
 * units and descriptions live in the firmware's parameter table
 * (fw_params.c), as for the other modules' lists.
 */
#include "fusion_cal.h"

#include <stddef.h>
#include <string.h>

#include "fusion_quat.h"

/* The ranges: one row per line, its elements as a mask over the field's
 * floats (bit i: element i, row-major for a matrix). */
typedef struct cal_range {
    uint16_t offset; /* in fusion_cal_t */
    uint16_t mask;
    float lo, hi;
} cal_range_t;
#define MASK_V3       0x007u
#define MASK_M33_DIAG 0x111u /* elements 0, 4, 8 */
#define MASK_M33_OFF  0x0EEu /* 1, 2, 3, 5, 6, 7 */
#define RANGE_(name, kind, unit, def, lo, hi, id, cls, desc) \
    {(uint16_t)offsetof(fusion_cal_t, name), MASK_##kind, lo, hi},
static const cal_range_t k_range[] = {FUSION_CAL_SETTINGS(RANGE_)};

/* The defaults, from the list: the identity is mostly zeros (the memset:
 * +0.0f), then each line with a non-zero default sets its elements (the
 * test on def is a constant: only the unit diagonals are left). Built, not
 * stored: a stored copy was a 108-byte table of 25 zeros and 6 ones. */
/* NOLINTBEGIN(bugprone-macro-parentheses): name is a member, def an initializer */
#define SET_V3(name, def)       c->name[0] = c->name[1] = c->name[2] = (def);
#define SET_M33_DIAG(name, def) c->name[0] = c->name[4] = c->name[8] = (def);
#define SET_M33_OFF(name, def)  c->name[1] = c->name[2] = c->name[3] = c->name[5] = c->name[6] = c->name[7] = (def);
#define SET_(name, kind, unit, def, lo, hi, id, cls, desc) \
    if ((def) != 0.0f) { \
        SET_##kind(name, def) \
    }
/* NOLINTEND(bugprone-macro-parentheses) */
void fusion_cal_default(fusion_cal_t *c)
{
    memset(c, 0, sizeof *c);
    FUSION_CAL_SETTINGS(SET_)
}

int fusion_cal_is_identity(const fusion_cal_t *c)
{
    fusion_cal_t id;
    fusion_cal_default(&id);
    /* bit identity is the test (-0 and NaN payloads count), not equal values */
    /* NOLINTNEXTLINE(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c) */
    return memcmp(c, &id, sizeof id) == 0;
}

hal_status_t fusion_cal_check(const fusion_cal_t *s)
{
    if (s == NULL) {
        return FUSION_E_SETTINGS;
    }
    const unsigned char *base = (const unsigned char *)s;
    for (size_t k = 0; k < sizeof k_range / sizeof k_range[0]; k++) {
        const cal_range_t *r = &k_range[k];
        for (unsigned i = 0; (r->mask >> i) != 0u; i++) { /* up to the field's last element */
            float v;
            memcpy(&v, base + r->offset + i * sizeof(float), sizeof v);
            if (((r->mask >> i) & 1u) && !(v >= r->lo && v <= r->hi)) { /* NaN fails */
                return FUSION_E_SETTINGS;
            }
        }
    }
#define HOLDS_(name, code, holds, why) \
    if (!(holds)) { \
        return FUSION_E_CONSTRAINT; \
    }
    FUSION_CAL_CONSTRAINTS(HOLDS_)
#undef HOLDS_
    return FUSION_OK;
}

/* v <- m (v - off) */
static void affine(const float m[9], const float off[3], float v[3])
{
    for (int i = 0; i < 3; i++) v[i] -= off[i];
    fusion_mat_vec(m, v, v);
}

void fusion_cal_apply(const fusion_cal_t *c, fusion_sample_t *x)
{
    for (int i = 0; i < 3; i++) x->gyr[i] -= c->gyr_bias[i];
    affine(c->acc_m, c->acc_offset, x->acc);
    if (x->mag_valid) {
        affine(c->mag_soft, c->mag_hard, x->mag);
    }
}
