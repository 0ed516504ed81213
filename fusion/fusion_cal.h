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
 * Settings: FUSION_CAL_SETTINGS below, one line per field, as the other
 * modules' lists (fusion.h's FUSION_SETTINGS): name, kind, unit, default,
 * lo, hi, parameter id, change class, description. Kinds: V3 a 3-vector
 * (rows _x/_y/_z); a 3x3 matrix is two lines of the same field and id
 * base, M33_DIAG its diagonal (_00, _11, _22) and M33_OFF the six others,
 * each with its own range; element (r, c) has id base + 3r + c. From the
 * list come fusion_cal_t, the defaults (the identity: zero bias and
 * offsets, unit matrices), fusion_cal_check's ranges and the firmware's
 * parameter table rows "cal.<field>..." (fw_params.h, ids 400..499, all
 * DISARMED). NaN and inf are never in range.
 *
 * Joint constraints (FUSION_CAL_CONSTRAINTS, checked after the ranges by
 * fusion_cal_check and the firmware's fw_config_check): the two matrices
 * well conditioned (their determinants).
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

#include <stdint.h>

#include "fusion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* X(name, kind, unit, default, lo, hi, id, class, description) */
#define FUSION_CAL_SETTINGS(X) \
    X(gyr_bias, V3, "rad/s", 0.0f, -0.5f, 0.5f, 400, DISARMED, \
      "gyro zero-rate offset, subtracted (a MEMS offset is a few deg/s)") \
    X(acc_offset, V3, "m/s^2", 0.0f, -5.0f, 5.0f, 403, DISARMED, "accelerometer offset, subtracted before acc_m") \
    X(acc_m, M33_DIAG, "", 1.0f, 0.5f, 2.0f, 406, DISARMED, "accelerometer scale: the diagonal of acc_m") \
    X(acc_m, M33_OFF, "", 0.0f, -0.2f, 0.2f, 406, DISARMED, \
      "accelerometer misalignment: acc_m off the diagonal (row-major)") \
    X(mag_hard, V3, "uT", 0.0f, -2000.0f, 2000.0f, 415, DISARMED, "magnetometer hard iron, subtracted") \
    X(mag_soft, M33_DIAG, "", 1.0f, 0.2f, 5.0f, 418, DISARMED, "magnetometer soft iron: the diagonal of mag_soft") \
    X(mag_soft, M33_OFF, "", 0.0f, -2.0f, 2.0f, 418, DISARMED, "magnetometer soft iron off the diagonal (row-major)")

/* The determinant of a row-major 3x3 matrix. */
static inline float fusion_cal_det3(const float m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* Joint constraints: C(name, code, holds, why), holds an expression of
 * s (const fusion_cal_t *); code: the firmware reports a failure as
 * ParamStatus 16 + code (fw_params.h; cal: 80..99, stable). */
#define FUSION_CAL_CONSTRAINTS(C) \
    C(acc_m_conditioned, 80, fusion_cal_det3(s->acc_m) >= 0.5f && fusion_cal_det3(s->acc_m) <= 2.0f, \
      "det acc_m within 0.5 .. 2: a near-singular matrix would amplify noise on one axis or fold one axis onto " \
      "another; a real accelerometer's scale is within a few percent of 1") \
    C(mag_soft_conditioned, 81, fusion_cal_det3(s->mag_soft) >= 0.05f && fusion_cal_det3(s->mag_soft) <= 20.0f, \
      "det mag_soft within 0.05 .. 20: a near-singular soft-iron matrix flattens the field onto a plane and the " \
      "heading follows noise (upright-calibrate fits det 1)")

#define FUSION_CAL_FIELD_V3(name)                                       float name[3];
#define FUSION_CAL_FIELD_M33_DIAG(name)                                 float name[9]; /* row-major */
#define FUSION_CAL_FIELD_M33_OFF(name)                                  /* the same array as its M33_DIAG line */
#define FUSION_CAL_FIELD_(name, kind, unit, def, lo, hi, id, cls, desc) FUSION_CAL_FIELD_##kind(name)

typedef struct fusion_cal {
    FUSION_CAL_SETTINGS(FUSION_CAL_FIELD_)
} fusion_cal_t;

/* The identity calibration (the list's defaults). */
void fusion_cal_default(fusion_cal_t *c);

/* 1 when c is bit for bit the identity calibration (then the firmware
 * skips it: the fusion sees the raw bits, as before calibrations). */
int fusion_cal_is_identity(const fusion_cal_t *c);

/* FUSION_OK when every element is inside its range (NaN never is) and the
 * joint constraints hold; FUSION_E_SETTINGS or FUSION_E_CONSTRAINT
 * otherwise (FUSION_E_SETTINGS for NULL). */
hal_status_t fusion_cal_check(const fusion_cal_t *c);

/* Corrects x in place (the formulas above). */
void fusion_cal_apply(const fusion_cal_t *c, fusion_sample_t *x);

#ifdef __cplusplus
}
#endif
#endif
