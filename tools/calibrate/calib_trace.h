/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_trace.h — reads a recorded trace for upright-calibrate: the replay
 * CSV format (hal/host/trace_csv.h: plain, .gz or "-") or, recognised by its
 * magic, a hal_trace.h "UPTI" binary file (upright-trace2bin; much faster for
 * hour-long recordings). Times are returned in seconds, unwrapped (the
 * binary's uint32 microseconds wrap at 4295 s; the CSV's t_s as parsed).
 *
 * Every sample must have finite gyro and accelerometer values and a time
 * after the previous one: otherwise the reader stops with
 * "FILE:LINE: what" (CSV) or "FILE: record N: what" (binary). A
 * magnetometer reading that is missing or not finite only clears mag_valid.
 */
#ifndef UPRIGHT_CALIB_TRACE_H
#define UPRIGHT_CALIB_TRACE_H

#include <stddef.h>

#include "hal_imu.h"
#include "trace_bin.h"
#include "trace_csv.h"

typedef struct calib_trace {
    int is_bin;
    trace_csv_t csv;
    trace_bin_t bin;
    unsigned long index; /* samples read */
    double t;            /* seconds of the current sample */
    double t_prev;
    unsigned long long t_us_acc; /* binary: unwrapped microseconds */
    uint32_t t_us_last;
    int has_mag;
    hal_imu_sample_t s; /* current sample (flags: HAL_IMU_MAG_VALID) */
    char path[256];
    char err[900];
} calib_trace_t;

/* 0, or -1 with the message in err. */
int calib_trace_open(calib_trace_t *r, const char *path);
/* 1 a sample, 0 the end, -1 an error (message in err). */
int calib_trace_next(calib_trace_t *r);
/* Where the current sample is, for messages: "FILE:LINE" or "FILE: record N". */
void calib_trace_where(const calib_trace_t *r, char *buf, size_t n);
/* 0, or -1 when a gzip child failed (message in err). */
int calib_trace_close(calib_trace_t *r);

#endif
