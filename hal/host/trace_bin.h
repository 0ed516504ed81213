/* SPDX-License-Identifier: Apache-2.0 */
/*
 * trace_bin.h — host-only reader/writer of the binary trace files of
 * hal_trace.h ("UPTI" IMU input records, "UPTO" fusion result records),
 * and the one CSV formatting of a result row shared by upright-replay and
 * upright-bin2csv (so both print bit-identical text).
 *
 * Files are little-endian whatever the host (hal_endian.h); floats are
 * IEEE-754 binary32 copied bit for bit; the reserved word of a result record
 * is written as 0, so every byte of a file is defined (the host's and the
 * emulated MCU's files compare equal byte for byte). A writer writes a
 * provisional header, the records, then seeks back to fill in count and
 * CRC-32, so it needs a seekable stream; it writes into a stream the caller
 * opened (host tools open it with tools/common/out_file.h, which decides
 * how a path is written safely) and never closes it.
 * A reader checks magic, version, count against the file size and the CRC
 * of all records before handing out the first record: a corrupted file is
 * an error (message "FILE: what is wrong"), never a shorter trace.
 *
 * Units: as hal_trace.h — t_us microseconds, gyro rad/s, acc m/s^2, mag uT,
 * q unit quaternion (w, x, y, z) body-to-earth ENU, roll/pitch/yaw rad,
 * bias rad/s. No heap; POSIX stdio.
 */
#ifndef UPRIGHT_TRACE_BIN_H
#define UPRIGHT_TRACE_BIN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "hal_imu.h"
#include "hal_trace.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TRACE_BIN_KIND_IN  1 /* "UPTI": hal_imu_sample_t records */
#define TRACE_BIN_KIND_OUT 2 /* "UPTO": trace_bin_result_t records */

/* One fusion result (an "UPTO" record). */
typedef struct trace_bin_result {
    uint32_t t_us;
    float q[4];
    float roll, pitch, yaw; /* rad */
    float bias[3];          /* rad/s */
    uint32_t flags;         /* FUSION_FLAG_* */
} trace_bin_result_t;

typedef struct trace_bin {
    FILE *fp;
    int kind;
    int writing;
    uint32_t count; /* records in the file (reading) or written so far */
    uint32_t index; /* next record to read */
    uint32_t crc;
    char path[256];
    char err[640];
} trace_bin_t;

/* Starts a file of KIND records on FP (at its current position 0, seekable:
 * a pipe is refused here, not at the end), NAME for messages. 0 or -1 (see
 * trace_bin_error). */
int trace_bin_begin(trace_bin_t *b, FILE *fp, const char *name, int kind);
int trace_bin_write_in(trace_bin_t *b, const hal_imu_sample_t *x);
int trace_bin_write_out(trace_bin_t *b, const trace_bin_result_t *x);
/* Fills in the header and flushes; FP stays open (the caller closes it).
 * 0 or -1. */
int trace_bin_end(trace_bin_t *b);

/* Opens and validates PATH; b->kind tells which records it holds. 0 or -1. */
int trace_bin_open(trace_bin_t *b, const char *path);
/* The same on a stream opened by the caller (seekable; e.g. fmemopen), NAME
 * for messages; trace_bin_close() closes it (an error closes it at once). */
int trace_bin_open_fp(trace_bin_t *b, FILE *fp, const char *name);
/* Next record: 1 = read, 0 = end, -1 = error (wrong kind, I/O). */
int trace_bin_read_in(trace_bin_t *b, hal_imu_sample_t *x);
int trace_bin_read_out(trace_bin_t *b, trace_bin_result_t *x);
/* Closes a reader's stream (a writer's stream belongs to the caller). */
void trace_bin_close(trace_bin_t *b);

const char *trace_bin_error(const trace_bin_t *b);

/* The result CSV of upright-replay: header line (with newline) and one row
 * "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags".
 * t_s is printed from t_us as "%u.%06u" (exact), floats as "%.9g" (each
 * binary32 value round-trips), angles converted to degrees in float,
 * flags in decimal. Returns the length written (< n), newline included. */
#define TRACE_BIN_RESULT_CSV_HEADER "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags\n"
int trace_bin_format_result(char *buf, size_t n, const trace_bin_result_t *x);

/* The input-trace CSV written by upright-bin2csv for "UPTI" files:
 * header "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z" and
 * rows with "%.9g"; a sample without HAL_IMU_MAG_VALID gets nan mag. */
#define TRACE_BIN_INPUT_CSV_HEADER "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
int trace_bin_format_input(char *buf, size_t n, const hal_imu_sample_t *x);

#ifdef __cplusplus
}
#endif
#endif
