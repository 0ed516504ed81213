/*
 * trace_csv.h — host-only reader of recorded IMU traces in CSV form.
 *
 * What it does
 *   Reads a CSV trace one row at a time: one header line of named columns
 *   in any order, then one line per IMU sample, comma-separated. This is
 *   exactly the format of the BROAD files in ../shared/broad. Input: plain
 *   or gzip-compressed (detected from the gzip magic bytes 1f 8b, decompressed
 *   by a `gzip -dc` child process through a pipe), from a file or from
 *   standard input (path "-"; gzip on stdin works too).
 *
 * Columns
 *   required  t_s [s], gyr_x gyr_y gyr_z [rad/s], acc_x acc_y acc_z [m/s^2]
 *   optional  mag_x mag_y mag_z [uT] (all three or none)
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
 *   binary32). t_s is converted to microseconds rounded to nearest
 *   (uint32, so 0 <= t_s <= 4294.967295 s); rows keep their file order, so
 *   time going backwards is passed on, not reordered or refused.
 *   Rows come as hal_imu_sample_t (hal_imu.h).
 *   Magnetometer: a row has HAL_IMU_MAG_VALID when the trace has mag columns and
 *   none of the three values is NaN (sample-and-hold data is fine).
 *
 * Errors
 *   Every error leaves a message "FILE:LINE: what is wrong" (with the column
 *   name when one is concerned) in trace_csv_error(): missing required
 *   column, duplicate column, empty file, wrong field count, unparsable
 *   token, t_s out of range, line longer than TRACE_CSV_MAX_LINE, gzip
 *   failure. FILE is the path given, or "<stdin>" for "-".
 *
 * Limits
 *   TRACE_CSV_MAX_COLS columns, TRACE_CSV_MAX_LINE bytes per line,
 *   TRACE_CSV_MAX_EXTRA requested extra columns. No heap: all state lives
 *   in trace_csv_t (about 70 KB: allocate it static or on a large stack).
 *   POSIX only (fork/exec/pipe): host and Linux builds, never the MCU.
 */
#ifndef UPRIGHT_TRACE_CSV_H
#define UPRIGHT_TRACE_CSV_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "hal_imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TRACE_CSV_MAX_COLS 64
#define TRACE_CSV_MAX_LINE 4096
#define TRACE_CSV_MAX_EXTRA 16
#define TRACE_CSV_NAME_MAX 48
#define TRACE_CSV_BUF 65536

/* Return codes. */
#define TRACE_CSV_ROW 1     /* trace_csv_next(): a row was read */
#define TRACE_CSV_EOF 0     /* trace_csv_next(): no more rows */
#define TRACE_CSV_ERR (-1)  /* error: see trace_csv_error() */

typedef struct trace_csv {
    /* input */
    int fd;                   /* what we read: the file, stdin, or gzip's pipe */
    int src_fd;               /* the file itself (for progress), -1 when stdin pipe */
    pid_t pid_gzip, pid_feed; /* child processes when decompressing, else 0 */
    int is_gzip;
    off_t src_size;           /* size of the source file, 0 when unknown */
    off_t src_pos;            /* bytes of an uncompressed source consumed */
    char buf[TRACE_CSV_BUF];
    size_t buf_len, buf_pos;
    int eof;

    /* header */
    char path[256];
    int ncols;
    char names[TRACE_CSV_MAX_COLS][TRACE_CSV_NAME_MAX];
    int col_t, col_gyr[3], col_acc[3], col_mag[3]; /* -1 when absent */
    int has_mag;
    int nextra;
    int extra_col[TRACE_CSV_MAX_EXTRA];

    /* current row */
    unsigned long line_no;    /* 1 = header */
    unsigned long rows;       /* rows read so far */
    char line[TRACE_CSV_MAX_LINE + 2];
    hal_imu_sample_t sample;  /* flags: HAL_IMU_MAG_VALID */
    double t_s;               /* t_s exactly as parsed */
    double extra[TRACE_CSV_MAX_EXTRA];

    char err[768];
} trace_csv_t;

/* Opens PATH ("-" = stdin) and reads the header. 0, or TRACE_CSV_ERR. */
int trace_csv_open(trace_csv_t *r, const char *path);

/* Index (0..TRACE_CSV_MAX_EXTRA-1) under which the column NAME will be
 * parsed on every row, or -1 when the trace has no such column (or too
 * many were asked for). Call after open, before the first trace_csv_next. */
int trace_csv_want(trace_csv_t *r, const char *name);

/* Reads the next row into r->sample (hal_imu_sample_t) (and the requested extras).
 * TRACE_CSV_ROW, TRACE_CSV_EOF or TRACE_CSV_ERR. */
int trace_csv_next(trace_csv_t *r);

/* The current row's sample, and its value of requested extra column K. */
const hal_imu_sample_t *trace_csv_sample(const trace_csv_t *r);
double trace_csv_extra(const trace_csv_t *r, int k);

/* 1 when the trace has magnetometer columns. */
int trace_csv_has_mag(const trace_csv_t *r);

/* Line number of the current row (header = 1), and rows read so far. */
unsigned long trace_csv_line(const trace_csv_t *r);

/* Fraction of the source consumed, 0..1, or -1 when unknown (pipe). */
double trace_csv_progress(const trace_csv_t *r);

/* The last error, "FILE:LINE: what is wrong". */
const char *trace_csv_error(const trace_csv_t *r);

/* Closes the input and reaps the child processes. Returns TRACE_CSV_ERR
 * (with a message) when a gzip child failed and no earlier error was
 * reported, else 0. Safe to call twice. */
int trace_csv_close(trace_csv_t *r);

/* Converts seconds to microseconds rounded to nearest. 0 on success, -1
 * when T is NaN or outside 0..4294.967295. */
int trace_csv_seconds_to_us(double t, uint32_t *us);

#ifdef __cplusplus
}
#endif
#endif
