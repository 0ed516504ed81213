/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_candump — libFuzzer target: the candump -L log parser of
 * upright-canmon (tools/canmon/candump.h), with its bounded line reader.
 *
 * Input: a log file. Every line is read as canmon --replay reads it.
 * Invariants (abort on failure): a line holding a NUL or longer than the
 * bound is never parsed (it is one bad line); a parsed frame has 0..8 bytes,
 * an 11-bit id or the EFF/ERR flag, a time in 0..1e11 s; formatting it gives
 * a line that parses to the same frame (id, flags, length, bytes; the time
 * within half a microsecond plus rounding), and formatting that again gives
 * the same text (the writer is a fixed point after one round).
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <string.h>

#include <linux/can.h>

#include "candump.h"
#include "fuzz_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0 || size > (1u << 20)) {
        return 0;
    }
    FILE *f = fmemopen((void *)(uintptr_t)data, size, "r");
    FUZZ_CHECK(f != NULL);
    char line[512], a[128], b[128];
    size_t len;
    int lr;
    while ((lr = candump_read_line(f, line, sizeof line, &len)) != CANDUMP_LINE_EOF) {
        FUZZ_CHECK(len < sizeof line && line[len] == '\0');
        if (lr == CANDUMP_LINE_OK) {
            FUZZ_CHECK(memchr(line, '\0', len) == NULL);
        }
        if (lr != CANDUMP_LINE_OK) {
            continue;
        }
        double t;
        uint32_t id;
        uint8_t n, d[8];
        if (candump_parse_line(line, &t, &id, &n, d) != CANDUMP_OK) {
            continue;
        }
        FUZZ_CHECK(n <= 8 && t >= 0.0 && t <= CANDUMP_T_MAX);
        FUZZ_CHECK((id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) || (id & ~CAN_RTR_FLAG) <= CAN_SFF_MASK);
        int la = candump_format_line(a, sizeof a, t, "can0", id, n, d);
        FUZZ_CHECK(la > 0 && a[la - 1] == '\n');
        double t2;
        uint32_t id2;
        uint8_t n2, d2[8];
        a[la - 1] = '\0';
        FUZZ_CHECK(candump_parse_line(a, &t2, &id2, &n2, d2) == CANDUMP_OK);
        FUZZ_CHECK(id2 == id && n2 == n);
        if (!(id & CAN_RTR_FLAG)) {
            FUZZ_CHECK(memcmp(d, d2, n) == 0);
        }
        FUZZ_CHECK(fabs(t2 - t) <= 0.5e-6 + 8.0 * t * 2.3e-16);
        int lb = candump_format_line(b, sizeof b, t2, "can0", id2, n2, d2);
        FUZZ_CHECK(lb == la && memcmp(a, b, (size_t)la - 1) == 0);
    }
    fclose(f);
    return 0;
}
