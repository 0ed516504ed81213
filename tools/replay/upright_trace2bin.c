/*
 * upright-trace2bin — converts an IMU trace CSV (trace_csv.h: plain or gz,
 * '-' = stdin) into the binary "UPTI" IMU record file of hal_trace.h that
 * the emulated MCU reads through semihosting.
 *
 *   upright-trace2bin IN.csv[.gz]|- OUT.bin
 *
 * Every row becomes one record: t_us (t_s rounded to microseconds), gyr,
 * acc, mag as binary32, flags HAL_IMU_MAG_VALID when the trace has mag
 * columns and the row's mag is not NaN. OUT.bin is written as OUT.bin.tmp
 * and renamed on success. Exit 0, 2 on bad input ("FILE:LINE: ..."), 1 on
 * write errors.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "trace_bin.h"
#include "trace_csv.h"

static trace_csv_t g_rd;

int main(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        puts("usage: upright-trace2bin IN.csv[.gz]|- OUT.bin\n"
             "Converts an IMU trace CSV into a hal_trace.h \"UPTI\" binary file.");
        return 0;
    }
    if (argc != 3) {
        fputs("usage: upright-trace2bin IN.csv[.gz]|- OUT.bin\n", stderr);
        return 2;
    }
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", argv[2]);
    if (trace_csv_open(&g_rd, argv[1]) != 0) {
        fprintf(stderr, "upright-trace2bin: %s\n", trace_csv_error(&g_rd));
        trace_csv_close(&g_rd);
        return 2;
    }
    static trace_bin_t b;
    if (trace_bin_create(&b, tmp, TRACE_BIN_KIND_IN) != 0) {
        fprintf(stderr, "upright-trace2bin: %s\n", trace_bin_error(&b));
        trace_csv_close(&g_rd);
        return 1;
    }
    int rc;
    while ((rc = trace_csv_next(&g_rd)) == TRACE_CSV_ROW) {
        if (trace_bin_write_in(&b, trace_csv_sample(&g_rd)) != 0) {
            fprintf(stderr, "upright-trace2bin: %s\n", trace_bin_error(&b));
            trace_bin_finish(&b);
            unlink(tmp);
            trace_csv_close(&g_rd);
            return 1;
        }
    }
    if (rc == TRACE_CSV_ERR || trace_csv_close(&g_rd) != 0) {
        fprintf(stderr, "upright-trace2bin: %s\n", trace_csv_error(&g_rd));
        trace_bin_finish(&b);
        unlink(tmp);
        trace_csv_close(&g_rd);
        return 2;
    }
    if (trace_bin_finish(&b) != 0) {
        fprintf(stderr, "upright-trace2bin: %s\n", trace_bin_error(&b));
        unlink(tmp);
        return 1;
    }
    if (rename(tmp, argv[2]) != 0) {
        perror("upright-trace2bin: rename");
        unlink(tmp);
        return 1;
    }
    return 0;
}
