/* SPDX-License-Identifier: Apache-2.0 */
/*
 * trace_csv.h — host-only reader of recorded IMU traces in CSV form.
 *
 * What it does
 *   Reads a CSV trace one row at a time: one header line of named columns
 *   in any order, then one line per IMU sample, comma-separated. This is
 *   exactly the format of the BROAD files in ../shared/broad. Input: plain
 *   or gzip-compressed (detected from the gzip magic bytes 1f 8b, inflated
 *   in-process with zlib; concatenated gzip members are read as one
 *   stream), from a file, from standard input (path "-"; gzip on stdin
 *   works too) or from a descriptor the caller opened (trace_csv_open_fd).
 *
 * Columns
 *   required  t_s [s], gyr_x gyr_y gyr_z [rad/s], acc_x acc_y acc_z [m/s^2]
 *   optional  mag_x mag_y mag_z [uT] (all three or none)
 *             wheel_v [m/s]: forward speed of the axle over ground, the mean
 *             of both wheels (from the wheel odometry)
 *   other     ignored, unless asked for by name with trace_csv_want() before
 *             the first row: then each row's value is parsed and can be read
 *             with trace_csv_extra() (the evaluation needs gt_qw..gt_qz and
 *             moving). Unrequested columns are only counted, never parsed.
 *
 * Values
 *   Numbers as strtod/strtof accept them (decimal, exponent, "nan", "inf",
 *   case-insensitive), surrounding spaces allowed. NaN or inf in a sensor
 *   column is data, not a format error: it is passed on for the fusion to
 *   reject. Sensor values are converted with strtof (correctly rounded to
 *   binary32). t_s must lie in 0 .. TRACE_CSV_MAX_T_S; it is converted to
 *   microseconds rounded to nearest, modulo 2^32: t_us is the wrapping
 *   microsecond clock of hal_imu.h, so a trace longer than 4294.967296 s
 *   (71.6 min) wraps t_us exactly as the IMU's own clock does, and the
 *   exact seconds stay in trace_csv_t.t_s. Rows keep their file order, so
 *   time going backwards is passed on, not reordered or refused.
 *   Rows come as trace_csv_sample_t: a hal_imu_sample_t (hal_imu.h) and the
 *   wheel speed.
 *   Magnetometer: a row has HAL_IMU_MAG_VALID when the trace has mag columns and
 *   none of the three values is NaN (sample-and-hold data is fine).
 *   Wheel speed: wheel_v_valid is 1 when the trace has the wheel_v column
 *   and the row's value is finite; an empty cell, NaN or inf gives
 *   wheel_v_valid 0 and wheel_v NaN. Without the column every row has
 *   wheel_v_valid 0.
 *
 * Errors
 *   Every error leaves a message "FILE:LINE: what is wrong" (with the column
 *   name when one is concerned) in trace_csv_error(): missing required
 *   column, duplicate column, empty file, wrong field count (also a row
 *   without its wheel_v field), unparsable token, t_s out of range, a NUL
 *   byte in a line, line longer than TRACE_CSV_MAX_LINE, corrupt or
 *   truncated gzip data, data after the gzip stream that is not gzip. FILE
 *   is the path given, or "<stdin>" for "-".
 *
 * Limits
 *   TRACE_CSV_MAX_COLS columns, TRACE_CSV_MAX_LINE bytes per line,
 *   TRACE_CSV_MAX_EXTRA requested extra columns. No heap: all state lives
 *   in trace_csv_t (about 200 KB: allocate it static or on a large stack),
 *   zlib's inflate state included (it allocates from an arena in the
 *   struct). POSIX read(): host and Linux builds, never the MCU. Do not
 *   copy an open trace_csv_t (zlib's state points into it).
 */
#ifndef UPRIGHT_TRACE_CSV_H
#define UPRIGHT_TRACE_CSV_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>
#include <zlib.h>

#include "hal_imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TRACE_CSV_MAX_COLS  64
#define TRACE_CSV_MAX_LINE  4096
#define TRACE_CSV_MAX_EXTRA 16
#define TRACE_CSV_NAME_MAX  48
#define TRACE_CSV_BUF       65536
#define TRACE_CSV_ZBUF      65536 /* compressed input buffer */
#define TRACE_CSV_ZARENA    65536 /* bytes for zlib's inflate state and window */
#define TRACE_CSV_MAX_T_S   1e9   /* largest t_s [s] (31.7 years) */

/* Return codes. */
#define TRACE_CSV_ROW 1    /* trace_csv_next(): a row was read */
#define TRACE_CSV_EOF 0    /* trace_csv_next(): no more rows */
#define TRACE_CSV_ERR (-1) /* error: see trace_csv_error() */

/* One row. */
typedef struct trace_csv_sample {
    hal_imu_sample_t imu;  /* flags: HAL_IMU_MAG_VALID */
    float wheel_v;         /* [m/s] forward speed of the axle over ground, mean of both wheels; NaN when not valid */
    uint8_t wheel_v_valid; /* 1: wheel_v is a finite measurement */
} trace_csv_sample_t;

typedef struct trace_csv {
    /* input */
    int fd;      /* what we read: the file, stdin, or the caller's descriptor */
    int owns_fd; /* 1: trace_csv_close() closes fd */
    int is_gzip;
    int src_eof;             /* read() returned 0 */
    off_t src_size;          /* size of the source file, 0 when unknown */
    off_t src_pos;           /* bytes of the source consumed (compressed bytes for gzip) */
    char buf[TRACE_CSV_BUF]; /* text (inflated when gzip) */
    size_t buf_len, buf_pos;
    int eof; /* no more text */

    /* gzip */
    z_stream zs;
    int z_open, z_member_end;
    unsigned char zin[TRACE_CSV_ZBUF];
    uint64_t zarena[TRACE_CSV_ZARENA / 8];
    size_t zarena_used;

    /* header */
    char path[256];
    int ncols;
    char names[TRACE_CSV_MAX_COLS][TRACE_CSV_NAME_MAX];
    int col_t, col_gyr[3], col_acc[3], col_mag[3], col_wheel_v; /* -1 when absent */
    int has_mag;
    int nextra;
    int extra_col[TRACE_CSV_MAX_EXTRA];

    /* current row */
    unsigned long line_no; /* 1 = header */
    unsigned long rows;    /* rows read so far */
    char line[TRACE_CSV_MAX_LINE + 2];
    trace_csv_sample_t sample;
    double t_s; /* t_s exactly as parsed */
    double extra[TRACE_CSV_MAX_EXTRA];

    char err[768];
} trace_csv_t;

/* Opens PATH ("-" = stdin) and reads the header. 0, or TRACE_CSV_ERR. */
int trace_csv_open(trace_csv_t *r, const char *path);

/* The same on a descriptor the caller opened and keeps (trace_csv_close
 * does not close it); NAME is used in messages. */
int trace_csv_open_fd(trace_csv_t *r, int fd, const char *name);

/* Index (0..TRACE_CSV_MAX_EXTRA-1) under which the column NAME will be
 * parsed on every row, or -1 when the trace has no such column (or too
 * many were asked for). Call after open, before the first trace_csv_next. */
int trace_csv_want(trace_csv_t *r, const char *name);

/* Reads the next row into r->sample (and the requested extras).
 * TRACE_CSV_ROW, TRACE_CSV_EOF or TRACE_CSV_ERR. */
int trace_csv_next(trace_csv_t *r);

/* The current row: the IMU sample alone, or with the wheel speed. */
const hal_imu_sample_t *trace_csv_sample(const trace_csv_t *r);
const trace_csv_sample_t *trace_csv_row(const trace_csv_t *r);
/* The current row's value of requested extra column K. */
double trace_csv_extra(const trace_csv_t *r, int k);

/* 1 when the trace has magnetometer columns / the wheel_v column. */
int trace_csv_has_mag(const trace_csv_t *r);
int trace_csv_has_wheel_v(const trace_csv_t *r);

/* Line number of the current row (header = 1), and rows read so far. */
unsigned long trace_csv_line(const trace_csv_t *r);

/* Fraction of the source consumed, 0..1, or -1 when unknown (pipe). */
double trace_csv_progress(const trace_csv_t *r);

/* The last error, "FILE:LINE: what is wrong". */
const char *trace_csv_error(const trace_csv_t *r);

/* Closes the input (unless the caller owns it). Returns 0 (every read
 * error, gzip included, is reported by trace_csv_next). Safe to call twice. */
int trace_csv_close(trace_csv_t *r);

/* Converts seconds to the wrapping microsecond clock: round(t * 1e6)
 * modulo 2^32. 0 on success, -1 when T is NaN or outside
 * 0..TRACE_CSV_MAX_T_S. */
int trace_csv_seconds_to_us(double t, uint32_t *us);

#ifdef __cplusplus
}
#endif
#endif
