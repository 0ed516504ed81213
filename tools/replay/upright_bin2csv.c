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
 * before anything is written. OUT.csv is written as OUT.csv.tmp and renamed
 * on success. Exit 0, 2 on a bad input file, 1 on write errors.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "trace_bin.h"

int main(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        puts("usage: upright-bin2csv IN.bin OUT.csv|-\n"
             "Converts a hal_trace.h binary file (UPTO results or UPTI IMU samples) to CSV.");
        return 0;
    }
    if (argc != 3) {
        fputs("usage: upright-bin2csv IN.bin OUT.csv|-\n", stderr);
        return 2;
    }
    static trace_bin_t b;
    if (trace_bin_open(&b, argv[1]) != 0) {
        fprintf(stderr, "upright-bin2csv: %s\n", trace_bin_error(&b));
        return 2;
    }
    int to_stdout = strcmp(argv[2], "-") == 0;
    char tmp[1100];
    FILE *out = stdout;
    if (!to_stdout) {
        snprintf(tmp, sizeof tmp, "%s.tmp", argv[2]);
        out = fopen(tmp, "w");
        if (out == NULL) {
            perror("upright-bin2csv: create");
            trace_bin_close(&b);
            return 1;
        }
    }
    char line[512];
    int rc;
    if (b.kind == TRACE_BIN_KIND_OUT) {
        fputs(TRACE_BIN_RESULT_CSV_HEADER, out);
        trace_bin_result_t x;
        while ((rc = trace_bin_read_out(&b, &x)) == 1) {
            int n = trace_bin_format_result(line, sizeof line, &x);
            fwrite(line, 1, (size_t)n, out);
        }
    } else {
        fputs(TRACE_BIN_INPUT_CSV_HEADER, out);
        hal_imu_sample_t x;
        while ((rc = trace_bin_read_in(&b, &x)) == 1) {
            int n = trace_bin_format_input(line, sizeof line, &x);
            fwrite(line, 1, (size_t)n, out);
        }
    }
    trace_bin_close(&b);
    int werr = ferror(out) || fflush(out) != 0;
    if (!to_stdout) {
        werr = fclose(out) != 0 || werr;
    }
    if (rc < 0 || werr) {
        fprintf(stderr, "upright-bin2csv: %s\n", rc < 0 ? trace_bin_error(&b) : "write error");
        if (!to_stdout) {
            unlink(tmp);
        }
        return rc < 0 ? 2 : 1;
    }
    if (!to_stdout && rename(tmp, argv[2]) != 0) {
        perror("upright-bin2csv: rename");
        unlink(tmp);
        return 1;
    }
    return 0;
}
