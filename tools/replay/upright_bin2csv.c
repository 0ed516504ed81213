/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-bin2csv — converts a hal_trace.h binary file back to CSV.
 *
 *   upright-bin2csv IN.bin OUT.csv|-
 *
 * "UPTO" (fusion results, e.g. written by the emulated MCU) becomes exactly
 * the CSV of upright-replay (same header, same formatting function), so the
 * two can be compared byte for byte. "UPTI" (IMU samples) becomes a trace
 * CSV (t_s,gyr_x..z,acc_x..z,mag_x..z; nan mag when not valid) that
 * upright-replay reads. The file is validated (magic, version, count, CRC)
 * before anything is written. OUT.csv is written as tools/common/out_file.h
 * decides (a temporary file renamed on success; a device or FIFO in place;
 * never the input). Exit 0, 2 on a bad input file or a refused output path,
 * 1 on write errors.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <string.h>

#include "out_file.h"
#include "trace_bin.h"

static trace_bin_t g_b;
static out_file_t g_out;

int main(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        puts("usage: upright-bin2csv IN.bin OUT.csv|-\n"
             "Converts a hal_trace.h binary file (UPTO results or UPTI IMU samples) to CSV.\n"
             "OUT.csv is written to a temporary file in its folder and renamed on success\n"
             "(a device or FIFO in place); refused (exit 2): the input itself, a symlink to\n"
             "a file, a directory.");
        return 0;
    }
    if (argc != 3) {
        fputs("usage: upright-bin2csv IN.bin OUT.csv|-\n", stderr);
        return 2;
    }
    if (trace_bin_open(&g_b, argv[1]) != 0) {
        fprintf(stderr, "upright-bin2csv: %s\n", trace_bin_error(&g_b));
        return 2;
    }
    const char *inputs[1] = {argv[1]};
    int orc = out_file_open(&g_out, argv[2], inputs, 1);
    if (orc != OUT_FILE_OK) {
        fprintf(stderr, "upright-bin2csv: %s\n", out_file_error(&g_out));
        trace_bin_close(&g_b);
        return orc == OUT_FILE_REFUSED ? 2 : 1;
    }
    FILE *out = g_out.fp;
    char line[512];
    int rc;
    if (g_b.kind == TRACE_BIN_KIND_OUT) {
        fputs(TRACE_BIN_RESULT_CSV_HEADER, out);
        trace_bin_result_t x;
        while ((rc = trace_bin_read_out(&g_b, &x)) == 1) {
            int n = trace_bin_format_result(line, sizeof line, &x);
            fwrite(line, 1, (size_t)n, out);
        }
    } else {
        fputs(TRACE_BIN_INPUT_CSV_HEADER, out);
        hal_imu_sample_t x;
        while ((rc = trace_bin_read_in(&g_b, &x)) == 1) {
            int n = trace_bin_format_input(line, sizeof line, &x);
            fwrite(line, 1, (size_t)n, out);
        }
    }
    trace_bin_close(&g_b);
    if (rc < 0) {
        fprintf(stderr, "upright-bin2csv: %s\n", trace_bin_error(&g_b));
        out_file_abort(&g_out);
        return 2;
    }
    if (out_file_commit(&g_out) != OUT_FILE_OK) {
        fprintf(stderr, "upright-bin2csv: %s\n", out_file_error(&g_out));
        return 1;
    }
    return 0;
}
