/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_cal.h — the IMU calibration: gyro bias, accelerometer offset and
 * matrix, magnetometer hard and soft iron, and its per-sample apply.
 *
 * What it does
 *   fusion_cal_apply() corrects one raw sample in place, before fusion_step():
 *     gyr_cal = gyr_raw - gyr_bias
 *     acc_cal = acc_m  * (acc_raw - acc_offset)
 *     mag_cal = mag_soft * (mag_raw - mag_hard)    (only when mag_valid)
 *   The matrices are row-major. acc_m holds scale and misalignment (its
 *   rotation part is not observable from a static calibration:
 *   upright-calibrate fits the symmetric one, so the calibrated axes stay
 *   the IMU's); mag_soft maps the hard-iron-free field ellipsoid onto a
 *   sphere. The gyro bias is the constant part measured at calibration;
 *   the fusion's drift states (eq. 18) track what remains.
 *
 * Units and ranges (fusion_cal_check; NaN and inf never accepted)
 *   gyr_bias    rad/s  |x| <= 0.5        (a MEMS zero-rate offset is a few deg/s)
 *   acc_offset  m/s^2  |x| <= 5
 *   acc_m       1      diagonal 0.5 .. 2, off-diagonal |x| <= 0.2, det 0.5 .. 2
 *   mag_hard    uT     |x| <= 2000
 *   mag_soft    1      diagonal 0.2 .. 5, off-diagonal |x| <= 2, det 0.05 .. 20
 *   The default (fusion_cal_default) is the identity: zero bias and offsets,
 *   unit matrices.
 *
 * Parameter names (the parameter file, fw_paramfile.h): cal.gyr_bias_x/_y/_z,
 * cal.acc_offset_*, cal.acc_m_00 .. _22, cal.mag_hard_*, cal.mag_soft_00 ..
 * _22, with the units above ("" for the dimensionless matrices);
 * fusion_cal_param_*() is that table (name, unit, range, field).
 *
 * Non-finite input stays non-finite (the fusion rejects the sample); a
 * non-finite axis spreads to the whole corrected vector of a matrix.
 *
 * Properties: C11, single precision, no heap, no libm; 9 float
 * subtractions, 18 multiplications and 12 additions per sample with a
 * magnetometer reading.
 */
#ifndef UPRIGHT_FUSION_CAL_H
#define UPRIGHT_FUSION_CAL_H

#include <stddef.h>
#include <stdint.h>

#include "fusion.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fusion_cal {
    float gyr_bias[3];   /* rad/s */
    float acc_offset[3]; /* m/s^2 */
    float acc_m[9];      /* 1, row-major */
    float mag_hard[3];   /* uT */
    float mag_soft[9];   /* 1, row-major */
} fusion_cal_t;

/* One calibration parameter: an element of fusion_cal_t. */
typedef struct fusion_cal_param {
    const char *name; /* "cal.gyr_bias_x" */
    const char *unit; /* "rad/s", "m/s^2", "uT", "" (dimensionless) */
    float lo, hi;     /* accepted range of the element */
    uint16_t offset;  /* byte offset of the float in fusion_cal_t */
} fusion_cal_param_t;

/* The identity calibration. */
void fusion_cal_default(fusion_cal_t *c);

/* FUSION_OK when every element is finite and in its range and the matrix
 * determinants are in theirs, FUSION_E_SETTINGS otherwise. */
hal_status_t fusion_cal_check(const fusion_cal_t *c);

/* Corrects x in place (the formulas above). */
void fusion_cal_apply(const fusion_cal_t *c, fusion_sample_t *x);

/* The parameter table: FUSION_CAL_PARAMS rows in struct order. */
#define FUSION_CAL_PARAMS 27
const fusion_cal_param_t *fusion_cal_param_at(size_t i);           /* NULL beyond */
const fusion_cal_param_t *fusion_cal_param_find(const char *name); /* NULL when unknown */
/* The element a row describes. */
float *fusion_cal_field(fusion_cal_t *c, const fusion_cal_param_t *p);

#ifdef __cplusplus
}
#endif
#endif
