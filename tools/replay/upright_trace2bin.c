/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-trace2bin — converts an IMU trace CSV (trace_csv.h: plain or gz,
 * '-' = stdin) into the binary "UPTI" IMU record file of hal_trace.h that
 * the emulated MCU reads through semihosting.
 *
 *   upright-trace2bin IN.csv[.gz]|- OUT.bin
 *
 * Every row becomes one record: t_us (t_s rounded to microseconds, wrapping
 * as the IMU clock does), gyr, acc, mag as binary32, flags
 * HAL_IMU_MAG_VALID when the trace has mag columns and the row's mag is not
 * NaN. A wheel_v column is not carried: the record holds what the IMU
 * delivers (hal_imu_sample_t). OUT.bin is written as tools/common/out_file.h
 * decides (a temporary file renamed on success; never the input; a device
 * in place if it can seek, e.g. /dev/null). Exit 0, 2 on bad input
 * ("FILE:LINE: ...") or a refused output path, 1 on write errors.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <string.h>

#include "out_file.h"
#include "trace_bin.h"
#include "trace_csv.h"

static trace_csv_t g_rd;
static trace_bin_t g_b;
static out_file_t g_out;

static int stop(int status, const char *msg)
{
    fprintf(stderr, "upright-trace2bin: %s\n", msg);
    out_file_abort(&g_out);
    trace_csv_close(&g_rd);
    return status;
}

int main(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        puts("usage: upright-trace2bin IN.csv[.gz]|- OUT.bin\n"
             "Converts an IMU trace CSV into a hal_trace.h \"UPTI\" binary file.\n"
             "OUT.bin is written to a temporary file in its folder and renamed on success;\n"
             "refused (exit 2): the input itself, a pipe, a symlink to a file, a directory.");
        return 0;
    }
    if (argc != 3) {
        fputs("usage: upright-trace2bin IN.csv[.gz]|- OUT.bin\n", stderr);
        return 2;
    }
    if (trace_csv_open(&g_rd, argv[1]) != 0) {
        return stop(2, trace_csv_error(&g_rd));
    }
    const char *inputs[1] = {argv[1]};
    int orc = out_file_open(&g_out, argv[2], inputs, 1);
    if (orc != OUT_FILE_OK) {
        return stop(orc == OUT_FILE_REFUSED ? 2 : 1, out_file_error(&g_out));
    }
    if (trace_bin_begin(&g_b, g_out.fp, argv[2], TRACE_BIN_KIND_IN) != 0) {
        return stop(2, trace_bin_error(&g_b));
    }
    int rc;
    while ((rc = trace_csv_next(&g_rd)) == TRACE_CSV_ROW) {
        if (trace_bin_write_in(&g_b, trace_csv_sample(&g_rd)) != 0) {
            return stop(1, trace_bin_error(&g_b));
        }
    }
    if (rc == TRACE_CSV_ERR) {
        return stop(2, trace_csv_error(&g_rd));
    }
    trace_csv_close(&g_rd);
    if (trace_bin_end(&g_b) != 0) {
        return stop(1, trace_bin_error(&g_b));
    }
    if (out_file_commit(&g_out) != OUT_FILE_OK) {
        fprintf(stderr, "upright-trace2bin: %s\n", out_file_error(&g_out));
        return 1;
    }
    return 0;
}
