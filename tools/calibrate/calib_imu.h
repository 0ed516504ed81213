/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_imu.h — the IMU calibration from a static multi-position recording
 * (upright-calibrate imu): gyro bias, accelerometer offset and matrix,
 * magnetometer hard and soft iron (the fusion_cal_t of fusion_cal.h).
 *
 * 1. Static positions, found automatically: windows of 0.25 s are still
 *    when every gyro and accelerometer axis' standard deviation is below
 *    3x the 20th percentile over all windows (the sensor's own noise) plus
 *    0.005 rad/s / 0.03 m/s^2, and the mean rate is within 0.03 rad/s of the
 *    median rate of those windows (a slow turn has little noise). Runs of
 *    still windows whose mean specific force stays within 1 deg of the run's
 *    are segments; their first and last window are dropped, and a segment
 *    counts when still for at least static_s. Segments whose gravity
 *    directions are within 20 deg of each other are one orientation.
 * 2. Gyro bias: the mean rate over all segments (with the earth rate's
 *    projection, <= 7.3e-5 rad/s, which cancels between opposite positions).
 * 3. Accelerometer: per-segment mean a_s; minimise sum (|M (a_s - o)| - g)^2
 *    by Levenberg-Marquardt (calib_lm.h) over the offset o and M diagonal
 *    (scale) or, with >= 9 orientations, M symmetric (scale and
 *    misalignment; the rotation part of M is not observable from norms, so
 *    the calibrated axes stay the accelerometer's). Quality: the norm
 *    residual | |M (a_s - o)| / g - 1 | [g], rms and max over the segments.
 * 4. Magnetometer (when the trace has it): every valid reading, moving or
 *    not (at most 20000, evenly thinned). An algebraic ellipsoid fit (linear
 *    least squares on the 9 quadric coefficients) gives the centre h and
 *    shape Q; S = Q^(1/2) normalised to det S = 1, so the field keeps its
 *    geometric-mean strength; then LM on h and the 6 elements of S on the
 *    geometric residual |S (m - h)| - B. Quality: the spread std/mean of
 *    |S (m - h)|; coverage: the smallest eigenvalue of the mean of u u'
 *    over the calibrated directions u (1/3 for a whole sphere, 0 for a
 *    plane) and how many of 26 direction bins (cube faces, edges, corners)
 *    hold >= 0.5 % of the readings.
 * Refusals (calib_imu_fit returns -1 and the reason): too short (less than
 * max(10 s, min_orient x static_s)), moving (no still segment), too few
 * orientations (< min_orient), too little magnetometer coverage (smallest
 * eigenvalue < 0.1, fewer than 13 bins, or no ellipsoid), or a fit that
 * does not converge.
 */
#ifndef UPRIGHT_CALIB_IMU_H
#define UPRIGHT_CALIB_IMU_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "fusion_cal.h"
#include "hal_imu.h"

#define CALIB_IMU_MAX_SEG 128

typedef struct calib_imu_data {
    size_t n, cap;
    double *t;
    double (*gyr)[3], (*acc)[3], (*mag)[3]; /* rad/s, m/s^2, uT */
    uint8_t *magv;
} calib_imu_data_t;

typedef struct calib_imu_opts {
    double gravity;  /* m/s^2 */
    double static_s; /* still time a position needs [s] */
    int min_orient;  /* orientations needed */
    int use_mag;
} calib_imu_opts_t;

typedef struct calib_imu_segment {
    size_t i0, i1; /* samples [i0, i1) */
    double acc[3], gyr[3];
    int orient;
} calib_imu_segment_t;

typedef struct calib_imu_result {
    fusion_cal_t cal;
    double duration, static_time, rate;
    int n_seg, n_orient, misalign;
    calib_imu_segment_t seg[CALIB_IMU_MAX_SEG];
    double gyr_seg_sd[3];                /* spread of the segment mean rates [rad/s] */
    double acc_rms_g, acc_max_g;         /* norm residual after calibration [g] */
    double acc_raw_rms_g, acc_raw_max_g; /* before */
    int acc_iter;
    int have_mag;
    size_t mag_n;
    double mag_field;                  /* mean calibrated |m| [uT] */
    double mag_spread, mag_raw_spread; /* std/mean of |m| after / before */
    double mag_min_eig;
    int mag_bins;
    int mag_iter;
} calib_imu_result_t;

void calib_imu_opts_default(calib_imu_opts_t *o);
/* Appends a sample (keep_mag 0: the magnetometer is dropped). 0, -1 out of memory. */
int calib_imu_add(calib_imu_data_t *d, double t, const hal_imu_sample_t *s, int keep_mag);
void calib_imu_free(calib_imu_data_t *d);

/* 0, or -1 with the reason of the refusal in why ("too short: ...",
 * "moving: ...", "too few orientations: ...", "too little magnetometer
 * coverage: ..."). The result is filled as far as the fit got. */
int calib_imu_fit(const calib_imu_data_t *d, const calib_imu_opts_t *o, calib_imu_result_t *r, char *why,
                  size_t why_len);

/* The human report (segments, orientations, residuals, coverage). */
void calib_imu_report(const calib_imu_data_t *d, const calib_imu_opts_t *o, const calib_imu_result_t *r, FILE *fp);
/* The comment text for the parameter file (lines, without '#'). */
void calib_imu_comment(const calib_imu_result_t *r, char *buf, size_t n);
/* DIR/imu_segments.csv and DIR/imu_mag.csv for plot_calibrate.py. 0 or -1. */
int calib_imu_write_plot_data(const calib_imu_data_t *d, const calib_imu_result_t *r, const char *dir);

#endif
