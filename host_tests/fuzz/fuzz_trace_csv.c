/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_trace_csv — libFuzzer target: the CSV trace reader (hal/host/
 * trace_csv.h), plain and gzip.
 *
 * Input: byte 0 is the mode, the rest the file.
 *   mode bit 0 = 0  the rest is the file as it is (it may start with the
 *                   gzip magic: raw bytes into the inflate path);
 *   mode bit 0 = 1  the rest is gzip-compressed by the harness (level from
 *                   bits 4..5) and the reader reads that: it must give
 *                   exactly what it gives for the plain text (same rows,
 *                   same status, same message), unless bit 1 is set, then
 *                   the stream is cut or one byte flipped (bits 2..7 say
 *                   where) and only the other invariants hold.
 * Invariants (abort on failure): every error names the file and is not
 * empty; every row: t_us is t_s in microseconds mod 2^32, 0 <= t_s <= max,
 * only the MAG_VALID flag, MAG_VALID only with three non-NaN values,
 * wheel_v finite exactly when valid (NaN otherwise), line numbers grow,
 * progress in [0, 1].
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>
#include <zlib.h>

#include "fuzz_check.h"
#include "trace_csv.h"

static trace_csv_t g_r;

typedef struct result {
    int rc;
    unsigned long rows;
    uint64_t hash;
    char err[768];
} result_t;

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        h = (h ^ b[i]) * 0x100000001b3ull;
    }
    return h;
}

static void read_fd(int fd, result_t *out)
{
    memset(out, 0, sizeof *out);
    out->hash = 0xcbf29ce484222325ull;
    int rc = trace_csv_open_fd(&g_r, fd, "fuzz.csv");
    if (rc == 0) {
        int kx = trace_csv_want(&g_r, "gt_qw");
        unsigned long last_line = trace_csv_line(&g_r);
        while ((rc = trace_csv_next(&g_r)) == TRACE_CSV_ROW) {
            const trace_csv_sample_t *x = trace_csv_row(&g_r);
            out->rows++;
            FUZZ_CHECK(&x->imu == trace_csv_sample(&g_r));
            FUZZ_CHECK(g_r.t_s >= 0.0 && g_r.t_s <= TRACE_CSV_MAX_T_S);
            uint32_t us = 0;
            FUZZ_CHECK(trace_csv_seconds_to_us(g_r.t_s, &us) == 0 && us == x->imu.t_us);
            FUZZ_CHECK((x->imu.flags & ~HAL_IMU_MAG_VALID) == 0u);
            if (x->imu.flags & HAL_IMU_MAG_VALID) {
                FUZZ_CHECK(!isnan(x->imu.mag[0]) && !isnan(x->imu.mag[1]) && !isnan(x->imu.mag[2]));
            }
            FUZZ_CHECK(x->wheel_v_valid ? isfinite(x->wheel_v) : isnan(x->wheel_v));
            FUZZ_CHECK(!x->wheel_v_valid || trace_csv_has_wheel_v(&g_r));
            FUZZ_CHECK(trace_csv_line(&g_r) > last_line);
            last_line = trace_csv_line(&g_r);
            double p = trace_csv_progress(&g_r);
            FUZZ_CHECK(p == -1.0 || (p >= 0.0 && p <= 1.0));
            double e = trace_csv_extra(&g_r, kx);
            out->hash = fnv(out->hash, &x->imu, sizeof x->imu); /* 44 bytes, no padding */
            out->hash = fnv(out->hash, &x->wheel_v, sizeof x->wheel_v);
            out->hash = fnv(out->hash, &x->wheel_v_valid, sizeof x->wheel_v_valid);
            out->hash = fnv(out->hash, &e, sizeof e);
        }
    }
    out->rc = rc;
    if (rc == TRACE_CSV_ERR) {
        const char *msg = trace_csv_error(&g_r);
        FUZZ_CHECK(strncmp(msg, "fuzz.csv", 8) == 0 && strlen(msg) > 10);
        snprintf(out->err, sizeof out->err, "%s", msg);
    }
    FUZZ_CHECK(trace_csv_close(&g_r) == 0);
}

static int g_fd = -1;

static void load(const uint8_t *p, size_t n)
{
    FUZZ_CHECK(ftruncate(g_fd, 0) == 0 && lseek(g_fd, 0, SEEK_SET) == 0);
    while (n > 0) {
        ssize_t w = write(g_fd, p, n);
        FUZZ_CHECK(w > 0);
        p += w;
        n -= (size_t)w;
    }
    FUZZ_CHECK(lseek(g_fd, 0, SEEK_SET) == 0);
}

/* gzip of P (zlib's gzip wrapper); the length, 0 when it failed. */
static size_t gzip(const uint8_t *p, size_t n, int level, uint8_t **out)
{
    static uint8_t *buf;
    static size_t cap;
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, level, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
        return 0;
    }
    size_t need = deflateBound(&z, (uLong)n) + 32;
    if (need > cap) {
        free(buf);
        buf = malloc(need);
        cap = need;
    }
    z.next_in = (Bytef *)(uintptr_t)p;
    z.avail_in = (uInt)n;
    z.next_out = buf;
    z.avail_out = (uInt)cap;
    int rc = deflate(&z, Z_FINISH);
    size_t len = cap - z.avail_out;
    deflateEnd(&z);
    *out = buf;
    return rc == Z_STREAM_END ? len : 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 20)) {
        return 0;
    }
    if (g_fd < 0) {
        g_fd = memfd_create("fuzz_trace_csv", 0);
        FUZZ_CHECK(g_fd >= 0);
    }
    uint8_t mode = data[0];
    data++;
    size--;
    static result_t plain, packed;
    load(data, size);
    read_fd(g_fd, &plain);
    if (!(mode & 1u)) {
        return 0;
    }
    uint8_t *z = NULL;
    size_t zn = gzip(data, size, 1 + 4 * ((mode >> 4) & 3u) % 10, &z);
    if (zn == 0) {
        return 0;
    }
    int damaged = (mode & 2u) != 0;
    if (damaged) {
        size_t at = (zn * (size_t)(mode >> 2)) / 64u;
        if (mode & 4u) {
            zn = at; /* cut */
        } else if (at < zn) {
            z[at] ^= 0x5Au; /* flip */
        }
    }
    load(z, zn);
    read_fd(g_fd, &packed);
    if (!damaged && !(size >= 2 && data[0] == 0x1f && data[1] == 0x8b)) {
        /* the same text through gzip: the same rows, the same status and message */
        FUZZ_CHECK(packed.rc == plain.rc && packed.rows == plain.rows && packed.hash == plain.hash);
        FUZZ_CHECK(strcmp(packed.err, plain.err) == 0);
    }
    return 0;
}
