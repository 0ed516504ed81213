/* SPDX-License-Identifier: Apache-2.0 */
/*
 * trace_bin.c — binary trace files of hal_trace.h (see trace_bin.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "trace_bin.h"

#include "hal_endian.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <string.h>

static void set_err(trace_bin_t *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void set_err(trace_bin_t *b, const char *fmt, ...)
{
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    snprintf(b->err, sizeof b->err, "%s: %s", b->path, what);
}

static size_t rec_bytes(int kind)
{
    return kind == TRACE_BIN_KIND_IN ? HAL_TRACE_IN_RECORD_BYTES : HAL_TRACE_OUT_RECORD_BYTES;
}

static int write_header(trace_bin_t *b)
{
    uint8_t h[HAL_TRACE_HEADER_BYTES];
    /* NOLINTNEXTLINE(bugprone-not-null-terminated-result): the magic is 4 bytes with no terminator */
    memcpy(h, b->kind == TRACE_BIN_KIND_IN ? HAL_TRACE_MAGIC_IN : HAL_TRACE_MAGIC_OUT, 4);
    hal_put_le32(h + 4, HAL_TRACE_VERSION);
    hal_put_le32(h + 8, b->count);
    hal_put_le32(h + 12, b->crc);
    if (fwrite(h, 1, sizeof h, b->fp) != sizeof h) {
        set_err(b, "write error: %s", strerror(errno));
        return -1;
    }
    return 0;
}

int trace_bin_begin(trace_bin_t *b, FILE *fp, const char *name, int kind)
{
    memset(b, 0, sizeof *b);
    snprintf(b->path, sizeof b->path, "%s", name != NULL ? name : "(trace)");
    if (kind != TRACE_BIN_KIND_IN && kind != TRACE_BIN_KIND_OUT) {
        set_err(b, "unknown record kind %d", kind);
        return -1;
    }
    int fl = fp != NULL && fileno(fp) >= 0 ? fcntl(fileno(fp), F_GETFL) : 0;
    if (fp == NULL || fseek(fp, 0, SEEK_SET) != 0 || (fl >= 0 && (fl & O_APPEND))) {
        /* the header is rewritten at the end: appending would put it after the records */
        set_err(b, "a binary trace needs a seekable file, not a pipe, a terminal or an append-only stream");
        return -1;
    }
    b->kind = kind;
    b->writing = 1;
    b->fp = fp;
    return write_header(b);
}

static int write_rec(trace_bin_t *b, const uint8_t *rec, size_t n)
{
    if (b->fp == NULL || !b->writing) {
        set_err(b, "not open for writing");
        return -1;
    }
    if (b->count == UINT32_MAX) {
        set_err(b, "too many records");
        return -1;
    }
    if (fwrite(rec, 1, n, b->fp) != n) {
        set_err(b, "write error: %s", strerror(errno));
        return -1;
    }
    b->crc = hal_trace_crc32(b->crc, rec, n);
    b->count++;
    return 0;
}

int trace_bin_write_in(trace_bin_t *b, const hal_imu_sample_t *x)
{
    uint8_t r[HAL_TRACE_IN_RECORD_BYTES];
    if (b->kind != TRACE_BIN_KIND_IN) {
        set_err(b, "writing an IMU record into a result file");
        return -1;
    }
    hal_put_le32(r, x->t_us);
    for (size_t k = 0; k < 3; k++) {
        hal_put_le_f32(r + 4 + 4 * k, x->gyr[k]);
        hal_put_le_f32(r + 16 + 4 * k, x->acc[k]);
        hal_put_le_f32(r + 28 + 4 * k, x->mag[k]);
    }
    hal_put_le32(r + 40, x->flags);
    return write_rec(b, r, sizeof r);
}

int trace_bin_write_out(trace_bin_t *b, const trace_bin_result_t *x)
{
    uint8_t r[HAL_TRACE_OUT_RECORD_BYTES];
    if (b->kind != TRACE_BIN_KIND_OUT) {
        set_err(b, "writing a result record into an IMU file");
        return -1;
    }
    hal_put_le32(r, x->t_us);
    for (size_t k = 0; k < 4; k++) {
        hal_put_le_f32(r + 4 + 4 * k, x->q[k]);
    }
    hal_put_le_f32(r + 20, x->roll);
    hal_put_le_f32(r + 24, x->pitch);
    hal_put_le_f32(r + 28, x->yaw);
    for (size_t k = 0; k < 3; k++) {
        hal_put_le_f32(r + 32 + 4 * k, x->bias[k]);
    }
    hal_put_le32(r + 44, x->flags);
    hal_put_le32(r + 48, 0u); /* reserved: every byte defined, as the MCU writes it */
    return write_rec(b, r, sizeof r);
}

int trace_bin_end(trace_bin_t *b)
{
    if (b->fp == NULL || !b->writing) {
        set_err(b, "not open for writing");
        return -1;
    }
    int rc = 0;
    if (fseek(b->fp, 0, SEEK_SET) != 0) {
        set_err(b, "cannot seek back to the header: %s", strerror(errno));
        rc = -1;
    } else if (write_header(b) != 0) {
        rc = -1;
    } else if (fflush(b->fp) != 0 || ferror(b->fp)) {
        set_err(b, "write error: %s", strerror(errno));
        rc = -1;
    }
    b->fp = NULL;
    b->writing = 0;
    return rc;
}

int trace_bin_open(trace_bin_t *b, const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (fp == NULL) {
        memset(b, 0, sizeof *b);
        snprintf(b->path, sizeof b->path, "%s", path);
        set_err(b, "cannot open: %s", strerror(errno));
        return -1;
    }
    return trace_bin_open_fp(b, fp, path);
}

/* The header: magic (the kind), version, record count; *crc_hdr the
 * records' CRC it holds. */
static int read_header(trace_bin_t *b, uint32_t *crc_hdr)
{
    uint8_t h[HAL_TRACE_HEADER_BYTES];
    if (fread(h, 1, sizeof h, b->fp) != sizeof h) {
        set_err(b, "shorter than the %u-byte header", HAL_TRACE_HEADER_BYTES);
        return -1;
    }
    if (memcmp(h, HAL_TRACE_MAGIC_IN, 4) == 0) {
        b->kind = TRACE_BIN_KIND_IN;
    } else if (memcmp(h, HAL_TRACE_MAGIC_OUT, 4) == 0) {
        b->kind = TRACE_BIN_KIND_OUT;
    } else {
        set_err(b, "bad magic (expected \"%s\" or \"%s\")", HAL_TRACE_MAGIC_IN, HAL_TRACE_MAGIC_OUT);
        return -1;
    }
    uint32_t version = hal_get_le32(h + 4);
    if (version != HAL_TRACE_VERSION) {
        set_err(b, "unsupported version %u (expected %u)", version, HAL_TRACE_VERSION);
        return -1;
    }
    b->count = hal_get_le32(h + 8);
    *crc_hdr = hal_get_le32(h + 12);
    return 0;
}

/* Every record byte after the header: exactly count records whose CRC is
 * CRC_HDR; then back to the first record. */
static int check_records(trace_bin_t *b, uint32_t crc_hdr)
{
    uint64_t expect = (uint64_t)b->count * rec_bytes(b->kind);
    uint64_t got = 0;
    uint32_t crc = 0;
    uint8_t chunk[4096];
    size_t n;
    while ((n = fread(chunk, 1, sizeof chunk, b->fp)) > 0) {
        crc = hal_trace_crc32(crc, chunk, n);
        got += n;
    }
    if (ferror(b->fp)) {
        set_err(b, "read error: %s", strerror(errno));
        return -1;
    }
    if (got != expect) {
        set_err(b, "header says %u records (%llu bytes) but the file has %llu record bytes", b->count,
                (unsigned long long)expect, (unsigned long long)got);
        return -1;
    }
    if (crc != crc_hdr) {
        set_err(b, "CRC mismatch (header 0x%08x, records 0x%08x): corrupted", crc_hdr, crc);
        return -1;
    }
    if (fseek(b->fp, (long)HAL_TRACE_HEADER_BYTES, SEEK_SET) != 0) {
        set_err(b, "cannot seek: %s", strerror(errno));
        return -1;
    }
    return 0;
}

int trace_bin_open_fp(trace_bin_t *b, FILE *fp, const char *name)
{
    memset(b, 0, sizeof *b);
    snprintf(b->path, sizeof b->path, "%s", name != NULL ? name : "(trace)");
    b->fp = fp;
    if (fp == NULL) {
        set_err(b, "cannot open");
        return -1;
    }
    uint32_t crc_hdr = 0;
    if (read_header(b, &crc_hdr) != 0 || check_records(b, crc_hdr) != 0) {
        (void)fclose(b->fp); /* read only, and the read already failed: its error is the one reported */
        b->fp = NULL;
        return -1;
    }
    return 0;
}

static int read_rec(trace_bin_t *b, int kind, uint8_t *r)
{
    if (b->fp == NULL || b->writing) {
        set_err(b, "not open for reading");
        return -1;
    }
    if (b->kind != kind) {
        set_err(b, "holds %s records, not %s", b->kind == TRACE_BIN_KIND_IN ? "IMU (UPTI)" : "result (UPTO)",
                kind == TRACE_BIN_KIND_IN ? "IMU (UPTI)" : "result (UPTO)");
        return -1;
    }
    if (b->index >= b->count) {
        return 0;
    }
    size_t rb = rec_bytes(kind);
    if (fread(r, 1, rb, b->fp) != rb) {
        set_err(b, "record %u: read error (file changed while reading?)", b->index);
        return -1;
    }
    b->index++;
    return 1;
}

int trace_bin_read_in(trace_bin_t *b, hal_imu_sample_t *x)
{
    uint8_t r[HAL_TRACE_IN_RECORD_BYTES];
    int rc = read_rec(b, TRACE_BIN_KIND_IN, r);
    if (rc != 1) {
        return rc;
    }
    x->t_us = hal_get_le32(r);
    for (size_t k = 0; k < 3; k++) {
        x->gyr[k] = hal_get_le_f32(r + 4 + 4 * k);
        x->acc[k] = hal_get_le_f32(r + 16 + 4 * k);
        x->mag[k] = hal_get_le_f32(r + 28 + 4 * k);
    }
    x->flags = hal_get_le32(r + 40);
    return 1;
}

int trace_bin_read_out(trace_bin_t *b, trace_bin_result_t *x)
{
    uint8_t r[HAL_TRACE_OUT_RECORD_BYTES];
    int rc = read_rec(b, TRACE_BIN_KIND_OUT, r);
    if (rc != 1) {
        return rc;
    }
    x->t_us = hal_get_le32(r);
    for (size_t k = 0; k < 4; k++) {
        x->q[k] = hal_get_le_f32(r + 4 + 4 * k);
    }
    x->roll = hal_get_le_f32(r + 20);
    x->pitch = hal_get_le_f32(r + 24);
    x->yaw = hal_get_le_f32(r + 28);
    for (size_t k = 0; k < 3; k++) {
        x->bias[k] = hal_get_le_f32(r + 32 + 4 * k);
    }
    x->flags = hal_get_le32(r + 44);
    return 1;
}

void trace_bin_close(trace_bin_t *b)
{
    if (b->fp != NULL && !b->writing) {
        (void)fclose(b->fp); /* read only: nothing to lose */
        b->fp = NULL;
    }
}

const char *trace_bin_error(const trace_bin_t *b)
{
    return b->err;
}

#define RAD2DEG 57.2957795130823208768f

int trace_bin_format_result(char *buf, size_t n, const trace_bin_result_t *x)
{
    int len = snprintf(buf, n, "%u.%06u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u\n",
                       (unsigned)(x->t_us / 1000000u), (unsigned)(x->t_us % 1000000u), (double)x->q[0], (double)x->q[1],
                       (double)x->q[2], (double)x->q[3], (double)(x->roll * RAD2DEG), (double)(x->pitch * RAD2DEG),
                       (double)(x->yaw * RAD2DEG), (double)x->bias[0], (double)x->bias[1], (double)x->bias[2],
                       (unsigned)x->flags);
    return len;
}

int trace_bin_format_input(char *buf, size_t n, const hal_imu_sample_t *x)
{
    int mv = (x->flags & HAL_IMU_MAG_VALID) != 0;
    if (mv) {
        return snprintf(buf, n, "%u.%06u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                        (unsigned)(x->t_us / 1000000u), (unsigned)(x->t_us % 1000000u), (double)x->gyr[0],
                        (double)x->gyr[1], (double)x->gyr[2], (double)x->acc[0], (double)x->acc[1], (double)x->acc[2],
                        (double)x->mag[0], (double)x->mag[1], (double)x->mag[2]);
    }
    return snprintf(buf, n, "%u.%06u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,nan,nan,nan\n", (unsigned)(x->t_us / 1000000u),
                    (unsigned)(x->t_us % 1000000u), (double)x->gyr[0], (double)x->gyr[1], (double)x->gyr[2],
                    (double)x->acc[0], (double)x->acc[1], (double)x->acc[2]);
}
