/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_trace_bin — libFuzzer target: the binary trace reader and writer
 * (hal/host/trace_bin.h, format hal/hal_trace.h).
 *
 * Input: byte 0 is the mode, the rest the file. Mode bit 0 set: the harness
 * first writes the true record count and CRC into the header (when the file
 * has one), so the reader gets past its checks to the records.
 * Invariants (abort on failure): an error has a message naming the file;
 * a file that opens yields exactly its header's count of records of its
 * kind, and reading the other kind is an error; writing the records back
 * (trace_bin_begin/write/end) gives the same bytes: all of them for UPTI,
 * everything but the reserved word (written 0) for UPTO; the CSV
 * formatting of every record fits and ends in a newline.
 */
#define _GNU_SOURCE
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "hal_endian.h"
#include "trace_bin.h"

static trace_bin_t g_b, g_w;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 20)) {
        return 0;
    }
    uint8_t mode = data[0];
    size--;
    static uint8_t *in, *out;
    static size_t cap;
    if (size + 64 > cap) {
        free(in);
        free(out);
        cap = size + 64;
        in = malloc(cap);
        out = malloc(cap);
        FUZZ_CHECK(in && out);
    }
    memcpy(in, data + 1, size);
    if ((mode & 1u) && size >= HAL_TRACE_HEADER_BYTES) {
        size_t rb = memcmp(in, HAL_TRACE_MAGIC_OUT, 4) == 0 ? HAL_TRACE_OUT_RECORD_BYTES : HAL_TRACE_IN_RECORD_BYTES;
        size_t n = (size - HAL_TRACE_HEADER_BYTES) / rb;
        size = HAL_TRACE_HEADER_BYTES + n * rb;
        hal_put_le32(in + 8, (uint32_t)n);
        hal_put_le32(in + 12, hal_trace_crc32(0, in + HAL_TRACE_HEADER_BYTES, n * rb));
    }
    if (size == 0) {
        return 0; /* fmemopen needs a byte; short files are covered from 1 byte on */
    }
    FILE *f = fmemopen(in, size, "rb");
    FUZZ_CHECK(f != NULL);
    if (trace_bin_open_fp(&g_b, f, "fuzz.bin") != 0) {
        FUZZ_CHECK(strncmp(trace_bin_error(&g_b), "fuzz.bin: ", 10) == 0);
        return 0;
    }
    FILE *o = fmemopen(out, cap, "w+b");
    FUZZ_CHECK(o != NULL);
    FUZZ_CHECK(trace_bin_begin(&g_w, o, "out.bin", g_b.kind) == 0);
    uint32_t n = 0;
    char line[512];
    if (g_b.kind == TRACE_BIN_KIND_IN) {
        hal_imu_sample_t x;
        trace_bin_result_t y;
        int rc;
        while ((rc = trace_bin_read_in(&g_b, &x)) == 1) {
            n++;
            FUZZ_CHECK(trace_bin_write_in(&g_w, &x) == 0);
            int len = trace_bin_format_input(line, sizeof line, &x);
            FUZZ_CHECK(len > 0 && (size_t)len < sizeof line && line[len - 1] == '\n');
        }
        FUZZ_CHECK(rc == 0 && trace_bin_read_out(&g_b, &y) == -1);
    } else {
        trace_bin_result_t y;
        hal_imu_sample_t x;
        int rc;
        while ((rc = trace_bin_read_out(&g_b, &y)) == 1) {
            n++;
            FUZZ_CHECK(trace_bin_write_out(&g_w, &y) == 0);
            int len = trace_bin_format_result(line, sizeof line, &y);
            FUZZ_CHECK(len > 0 && (size_t)len < sizeof line && line[len - 1] == '\n');
        }
        FUZZ_CHECK(rc == 0 && trace_bin_read_in(&g_b, &x) == -1);
    }
    FUZZ_CHECK(n == g_b.count);
    FUZZ_CHECK(trace_bin_end(&g_w) == 0);
    fclose(o);
    trace_bin_close(&g_b);
    size_t rb = g_b.kind == TRACE_BIN_KIND_IN ? HAL_TRACE_IN_RECORD_BYTES : HAL_TRACE_OUT_RECORD_BYTES;
    FUZZ_CHECK(size == HAL_TRACE_HEADER_BYTES + (size_t)n * rb); /* the reader checked the length */
    FUZZ_CHECK(memcmp(out, in, 12) == 0);                        /* magic, version, count */
    for (uint32_t k = 0; k < n; k++) {
        const uint8_t *a = in + HAL_TRACE_HEADER_BYTES + (size_t)k * rb,
                      *b = out + HAL_TRACE_HEADER_BYTES + (size_t)k * rb;
        FUZZ_CHECK(memcmp(a, b, g_b.kind == TRACE_BIN_KIND_IN ? rb : 48u) == 0);
        if (g_b.kind == TRACE_BIN_KIND_OUT) {
            FUZZ_CHECK(b[48] == 0 && b[49] == 0 && b[50] == 0 && b[51] == 0);
        }
    }
    if (g_b.kind == TRACE_BIN_KIND_IN) {
        FUZZ_CHECK(memcmp(out + 12, in + 12, 4) == 0); /* the same records, the same CRC */
    }
    return 0;
}
