/* SPDX-License-Identifier: Apache-2.0 */
/*
 * trace_csv.c — host-only CSV trace reader (see trace_csv.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "trace_csv.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *const k_gyr[3] = {"gyr_x", "gyr_y", "gyr_z"};
static const char *const k_acc[3] = {"acc_x", "acc_y", "acc_z"};
static const char *const k_mag[3] = {"mag_x", "mag_y", "mag_z"};

static void set_err(trace_csv_t *r, unsigned long line, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static void set_err(trace_csv_t *r, unsigned long line, const char *fmt, ...)
{
    char what[384];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (line > 0) {
        snprintf(r->err, sizeof r->err, "%s:%lu: %s", r->path, line, what);
    } else {
        snprintf(r->err, sizeof r->err, "%s: %s", r->path, what);
    }
}

int trace_csv_seconds_to_us(double t, uint32_t *us)
{
    if (!(t >= 0.0 && t <= TRACE_CSV_MAX_T_S)) {
        return -1;
    }
    /* t * 1e6 <= 1e15 < 2^53: exact enough, and the cast is defined. */
    uint64_t x = (uint64_t)(t * 1e6 + 0.5);
    *us = (uint32_t)(x & 0xFFFFFFFFu);
    return 0;
}

/* zlib allocates its inflate state and window from the arena in the
 * reader: no heap. inflateReset() keeps both, so the arena is used once. */
static voidpf z_alloc(voidpf opaque, uInt items, uInt size)
{
    trace_csv_t *r = opaque;
    size_t n = ((size_t)items * (size_t)size + 15u) & ~(size_t)15u;
    if (n > sizeof r->zarena - r->zarena_used) {
        return Z_NULL;
    }
    void *p = (unsigned char *)r->zarena + r->zarena_used;
    r->zarena_used += n;
    return p;
}

static void z_free(voidpf opaque, voidpf p)
{
    (void)opaque;
    (void)p;
}

/* Reads raw bytes from the source into DST. >0 bytes, 0 = end, -1 = error. */
static ssize_t read_src(trace_csv_t *r, void *dst, size_t n)
{
    for (;;) {
        ssize_t got = read(r->fd, dst, n);
        if (got < 0 && errno == EINTR) {
            continue;
        }
        if (got < 0) {
            set_err(r, 0, "read error: %s", strerror(errno));
            return -1;
        }
        if (got == 0) {
            r->src_eof = 1;
        }
        r->src_pos += (off_t)got;
        return got;
    }
}

/* Inflates more text into buf. 1 = got bytes, 0 = end of the last gzip
 * member, -1 = error (corrupt, truncated, not gzip after a member). */
static int fill_gzip(trace_csv_t *r)
{
    z_stream *z = &r->zs;
    for (;;) {
        if (z->avail_in == 0 && !r->src_eof) {
            ssize_t n = read_src(r, r->zin, sizeof r->zin);
            if (n < 0) {
                return -1;
            }
            z->next_in = r->zin;
            z->avail_in = (uInt)n;
        }
        if (r->z_member_end) {
            if (z->avail_in == 0 && r->src_eof) {
                return 0;
            }
            if (z->avail_in == 0) {
                continue;
            }
            inflateReset(z); /* another gzip member follows (or junk: inflate says so) */
            r->z_member_end = 0;
        }
        size_t space = sizeof r->buf - r->buf_len;
        z->next_out = (Bytef *)r->buf + r->buf_len;
        z->avail_out = (uInt)space;
        int ret = inflate(z, Z_NO_FLUSH);
        size_t got = space - z->avail_out;
        r->buf_len += got;
        if (ret == Z_STREAM_END) {
            r->z_member_end = 1;
        } else if (ret == Z_BUF_ERROR || (ret == Z_OK && got == 0 && z->avail_in == 0)) {
            if (r->src_eof && z->avail_in == 0) {
                set_err(r, 0, "truncated gzip data (the compressed stream ends early)");
                return -1;
            }
        } else if (ret != Z_OK) {
            set_err(r, 0, "corrupt gzip data (%s)",
                    ret == Z_MEM_ERROR ? "zlib needs more memory than the reader's arena"
                    : z->msg != NULL   ? z->msg
                                       : "inflate failed");
            return -1;
        }
        if (got > 0) {
            return 1;
        }
    }
}

/* Reads more text into buf after the unread part. 1 = got bytes, 0 = EOF,
 * -1 = error. */
static int fill(trace_csv_t *r)
{
    if (r->eof) {
        return 0;
    }
    if (r->buf_pos > 0) {
        memmove(r->buf, r->buf + r->buf_pos, r->buf_len - r->buf_pos);
        r->buf_len -= r->buf_pos;
        r->buf_pos = 0;
    }
    if (r->buf_len >= sizeof r->buf) {
        return 1; /* full; caller handles over-long lines */
    }
    int f;
    if (r->is_gzip) {
        f = fill_gzip(r);
    } else {
        ssize_t n = read_src(r, r->buf + r->buf_len, sizeof r->buf - r->buf_len);
        if (n > 0) {
            r->buf_len += (size_t)n;
        }
        f = n > 0 ? 1 : (int)n;
    }
    if (f == 0) {
        r->eof = 1;
    }
    return f;
}

/* Next line into r->line (without the newline / CR). 1 = line, 0 = EOF,
 * -1 = error. */
static int get_line(trace_csv_t *r)
{
    for (;;) {
        char *start = r->buf + r->buf_pos;
        size_t avail = r->buf_len - r->buf_pos;
        char *nl = memchr(start, '\n', avail);
        size_t len;
        if (nl != NULL) {
            len = (size_t)(nl - start);
        } else if (r->eof) {
            if (avail == 0) {
                return 0;
            }
            len = avail; /* last line without newline */
        } else if (avail > TRACE_CSV_MAX_LINE) {
            set_err(r, r->line_no + 1, "line longer than %d bytes", TRACE_CSV_MAX_LINE);
            return -1;
        } else {
            int f = fill(r);
            if (f < 0) {
                return -1;
            }
            continue;
        }
        if (len > TRACE_CSV_MAX_LINE) {
            set_err(r, r->line_no + 1, "line longer than %d bytes", TRACE_CSV_MAX_LINE);
            return -1;
        }
        const char *nul = memchr(start, '\0', len);
        if (nul != NULL) {
            set_err(r, r->line_no + 1, "NUL byte at byte %zu of the line (not a text file?)",
                    (size_t)(nul - start) + 1u);
            return -1;
        }
        memcpy(r->line, start, len);
        if (len > 0 && r->line[len - 1] == '\r') {
            len--;
        }
        r->line[len] = '\0';
        r->buf_pos += (size_t)(nl != NULL ? (size_t)(nl - start) + 1u : avail);
        r->line_no++;
        return 1;
    }
}

/* Splits r->line in place at commas. Returns the field count (may exceed
 * max: then only max pointers are stored). */
static int split(char *line, char **fields, int max)
{
    int n = 0;
    char *p = line;
    for (;;) {
        if (n < max) {
            fields[n] = p;
        }
        n++;
        char *c = strchr(p, ',');
        if (c == NULL) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    return n;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) {
        s[--n] = '\0';
    }
    return s;
}

static int find_col(const trace_csv_t *r, const char *name)
{
    for (int i = 0; i < r->ncols; i++) {
        if (strcmp(r->names[i], name) == 0) {
            return i;
        }
    }
    return -1;
}

/* The source starts with the gzip magic: the bytes read so far are
 * compressed input. */
static int start_gzip(trace_csv_t *r)
{
    memcpy(r->zin, r->buf, r->buf_len);
    memset(&r->zs, 0, sizeof r->zs);
    r->zs.zalloc = z_alloc;
    r->zs.zfree = z_free;
    r->zs.opaque = r;
    r->zs.next_in = r->zin;
    r->zs.avail_in = (uInt)r->buf_len;
    if (inflateInit2(&r->zs, 16 + MAX_WBITS) != Z_OK) { /* 16: gzip wrapper only */
        set_err(r, 0, "gzip: cannot start zlib's inflate");
        return -1;
    }
    r->z_open = 1;
    r->is_gzip = 1;
    r->buf_len = 0;
    r->buf_pos = 0;
    return 0;
}

static void reset(trace_csv_t *r)
{
    memset(r, 0, sizeof *r);
    r->fd = -1;
    r->col_t = -1;
    r->col_wheel_v = -1;
    for (int k = 0; k < 3; k++) {
        r->col_gyr[k] = r->col_acc[k] = r->col_mag[k] = -1;
    }
    r->sample.wheel_v = NAN;
}

static int open_header(trace_csv_t *r);

int trace_csv_open(trace_csv_t *r, const char *path)
{
    reset(r);
    if (path == NULL) {
        snprintf(r->err, sizeof r->err, "trace_csv_open: no path");
        return TRACE_CSV_ERR;
    }
    int is_stdin = strcmp(path, "-") == 0;
    snprintf(r->path, sizeof r->path, "%s", is_stdin ? "<stdin>" : path);
    if (is_stdin) {
        r->fd = 0;
    } else {
        r->fd = open(path, O_RDONLY | O_CLOEXEC);
        if (r->fd < 0) {
            set_err(r, 0, "cannot open: %s", strerror(errno));
            return TRACE_CSV_ERR;
        }
        r->owns_fd = 1;
    }
    return open_header(r);
}

int trace_csv_open_fd(trace_csv_t *r, int fd, const char *name)
{
    reset(r);
    snprintf(r->path, sizeof r->path, "%s", name != NULL ? name : "<fd>");
    if (fd < 0) {
        set_err(r, 0, "cannot open: bad descriptor");
        return TRACE_CSV_ERR;
    }
    r->fd = fd;
    return open_header(r);
}

/* The file's size when it is one, then the gzip magic: a compressed source
 * goes through zlib from the first byte. */
static int sniff_source(trace_csv_t *r)
{
    struct stat st;
    if (fstat(r->fd, &st) == 0 && S_ISREG(st.st_mode)) {
        r->src_size = st.st_size;
    }
    while (r->buf_len < 2 && !r->eof) {
        if (fill(r) < 0) {
            return -1;
        }
    }
    if (r->buf_len >= 2 && (unsigned char)r->buf[0] == 0x1f && (unsigned char)r->buf[1] == 0x8b) {
        r->eof = 0;
        if (start_gzip(r) != 0) {
            return -1;
        }
    }
    return 0;
}

/* Line 1: the column names (a UTF-8 byte order mark skipped), each
 * non-empty, short enough and given once. */
static int read_column_names(trace_csv_t *r)
{
    int g = get_line(r);
    if (g < 0) {
        return -1;
    }
    if (g == 0) {
        set_err(r, 1, "empty file: no header line");
        return -1;
    }
    char *line = r->line;
    if ((unsigned char)line[0] == 0xEF && (unsigned char)line[1] == 0xBB && (unsigned char)line[2] == 0xBF) {
        line += 3; /* UTF-8 byte order mark */
    }
    char *f[TRACE_CSV_MAX_COLS];
    int n = split(line, f, TRACE_CSV_MAX_COLS);
    if (n > TRACE_CSV_MAX_COLS) {
        set_err(r, 1, "header has %d columns, at most %d supported", n, TRACE_CSV_MAX_COLS);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        char *name = trim(f[i]);
        if (name[0] == '\0') {
            set_err(r, 1, "header: column %d has an empty name", i + 1);
            return -1;
        }
        if (strlen(name) >= TRACE_CSV_NAME_MAX) {
            set_err(r, 1, "header: column %d name longer than %d characters", i + 1, TRACE_CSV_NAME_MAX - 1);
            return -1;
        }
        r->ncols = i;
        if (find_col(r, name) >= 0) {
            set_err(r, 1, "header: duplicate column '%s'", name);
            return -1;
        }
        snprintf(r->names[i], TRACE_CSV_NAME_MAX, "%s", name);
    }
    r->ncols = n;
    return 0;
}

/* The three columns NAMES[0..2], each required: 0, or -1 naming the first missing. */
static int find_required3(trace_csv_t *r, const char *const names[3], int col[3])
{
    for (int k = 0; k < 3; k++) {
        col[k] = find_col(r, names[k]);
        if (col[k] < 0) {
            set_err(r, 1, "missing required column '%s'", names[k]);
            return -1;
        }
    }
    return 0;
}

/* t_s, gyr_*, acc_* are required; mag_* all three or none; wheel_v optional. */
static int find_columns(trace_csv_t *r)
{
    r->col_t = find_col(r, "t_s");
    if (r->col_t < 0) {
        set_err(r, 1, "missing required column 't_s'");
        return -1;
    }
    if (find_required3(r, k_gyr, r->col_gyr) != 0 || find_required3(r, k_acc, r->col_acc) != 0) {
        return -1;
    }
    int nm = 0;
    for (int k = 0; k < 3; k++) {
        r->col_mag[k] = find_col(r, k_mag[k]);
        nm += r->col_mag[k] >= 0;
    }
    for (int k = 0; k < 3 && nm != 0 && nm != 3; k++) {
        if (r->col_mag[k] < 0) {
            set_err(r, 1, "incomplete magnetometer columns: missing '%s' (give all three or none)", k_mag[k]);
            return -1;
        }
    }
    r->has_mag = nm == 3;
    r->col_wheel_v = find_col(r, "wheel_v");
    return 0;
}

static int open_header(trace_csv_t *r)
{
    if (sniff_source(r) != 0 || read_column_names(r) != 0 || find_columns(r) != 0) {
        return TRACE_CSV_ERR;
    }
    return 0;
}

int trace_csv_want(trace_csv_t *r, const char *name)
{
    int c = find_col(r, name);
    if (c < 0 || r->nextra >= TRACE_CSV_MAX_EXTRA) {
        return -1;
    }
    for (int k = 0; k < r->nextra; k++) {
        if (r->extra_col[k] == c) {
            return k;
        }
    }
    r->extra_col[r->nextra] = c;
    return r->nextra++;
}

/* Parses one number; 0 or -1 (message set). */
static int parse_num(trace_csv_t *r, char *field, int col, int as_float, float *fv, double *dv)
{
    char *s = trim(field);
    if (s[0] == '\0') {
        set_err(r, r->line_no, "empty value in column '%s'", r->names[col]);
        return -1;
    }
    char *end = NULL;
    if (as_float) {
        *fv = strtof(s, &end);
    } else {
        *dv = strtod(s, &end);
    }
    if (end == s || *end != '\0') {
        set_err(r, r->line_no, "bad number '%.40s' in column '%s'", s, r->names[col]);
        return -1;
    }
    return 0;
}

/* t_s: seconds, 0 .. TRACE_CSV_MAX_T_S, into the sample's microseconds. */
static int parse_time(trace_csv_t *r, char **f)
{
    double t = 0.0;
    if (parse_num(r, f[r->col_t], r->col_t, 0, NULL, &t) != 0) {
        return -1;
    }
    if (trace_csv_seconds_to_us(t, &r->sample.imu.t_us) != 0) {
        set_err(r, r->line_no, "t_s = %.40s out of range (0 .. %.0f s)", trim(f[r->col_t]), TRACE_CSV_MAX_T_S);
        return -1;
    }
    r->t_s = t;
    return 0;
}

/* Gyro and accelerometer, then the magnetometer: valid when all three of
 * its cells are numbers (NaN: no reading), zero without its columns. */
static int parse_imu(trace_csv_t *r, char **f)
{
    hal_imu_sample_t *x = &r->sample.imu;
    for (int k = 0; k < 3; k++) {
        if (parse_num(r, f[r->col_gyr[k]], r->col_gyr[k], 1, &x->gyr[k], NULL) != 0 ||
            parse_num(r, f[r->col_acc[k]], r->col_acc[k], 1, &x->acc[k], NULL) != 0) {
            return -1;
        }
    }
    x->flags = 0;
    if (!r->has_mag) {
        x->mag[0] = x->mag[1] = x->mag[2] = 0.0f;
        return 0;
    }
    int ok = 1;
    for (int k = 0; k < 3; k++) {
        if (parse_num(r, f[r->col_mag[k]], r->col_mag[k], 1, &x->mag[k], NULL) != 0) {
            return -1;
        }
        ok = ok && !isnan(x->mag[k]);
    }
    if (ok) {
        x->flags |= HAL_IMU_MAG_VALID;
    }
    return 0;
}

/* wheel_v: a finite number is a measurement; empty, NaN and inf are none. */
static int parse_wheel_v(trace_csv_t *r, char **f)
{
    r->sample.wheel_v = NAN;
    r->sample.wheel_v_valid = 0;
    if (r->col_wheel_v < 0) {
        return 0;
    }
    char *cell = f[r->col_wheel_v];
    float v = NAN;
    if (trim(cell)[0] != '\0' && parse_num(r, cell, r->col_wheel_v, 1, &v, NULL) != 0) {
        return -1;
    }
    if (isfinite(v)) {
        r->sample.wheel_v = v;
        r->sample.wheel_v_valid = 1;
    }
    return 0;
}

/* The columns asked for with trace_csv_want, as doubles. */
static int parse_extra(trace_csv_t *r, char **f)
{
    for (int k = 0; k < r->nextra; k++) {
        int c = r->extra_col[k];
        if (parse_num(r, f[c], c, 0, NULL, &r->extra[k]) != 0) {
            return -1;
        }
    }
    return 0;
}

int trace_csv_next(trace_csv_t *r)
{
    if (r->err[0] != '\0') {
        return TRACE_CSV_ERR;
    }
    int g = get_line(r);
    if (g < 0) {
        return TRACE_CSV_ERR;
    }
    if (g == 0) {
        if (r->rows == 0) {
            set_err(r, r->line_no + 1, "no data rows after the header");
            return TRACE_CSV_ERR;
        }
        return TRACE_CSV_EOF;
    }
    char *f[TRACE_CSV_MAX_COLS];
    int n = split(r->line, f, TRACE_CSV_MAX_COLS);
    if (n != r->ncols) {
        set_err(r, r->line_no, "wrong field count: %d fields, the header has %d", n, r->ncols);
        return TRACE_CSV_ERR;
    }
    if (parse_time(r, f) != 0 || parse_imu(r, f) != 0 || parse_wheel_v(r, f) != 0 || parse_extra(r, f) != 0) {
        return TRACE_CSV_ERR;
    }
    r->rows++;
    return TRACE_CSV_ROW;
}

const hal_imu_sample_t *trace_csv_sample(const trace_csv_t *r)
{
    return &r->sample.imu;
}

const trace_csv_sample_t *trace_csv_row(const trace_csv_t *r)
{
    return &r->sample;
}

int trace_csv_has_wheel_v(const trace_csv_t *r)
{
    return r->col_wheel_v >= 0;
}

double trace_csv_extra(const trace_csv_t *r, int k)
{
    if (k < 0 || k >= r->nextra) {
        return (double)NAN;
    }
    return r->extra[k];
}

int trace_csv_has_mag(const trace_csv_t *r)
{
    return r->has_mag;
}

unsigned long trace_csv_line(const trace_csv_t *r)
{
    return r->line_no;
}

double trace_csv_progress(const trace_csv_t *r)
{
    if (r->src_size <= 0) {
        return -1.0;
    }
    double p = (double)r->src_pos / (double)r->src_size;
    return p > 1.0 ? 1.0 : p;
}

const char *trace_csv_error(const trace_csv_t *r)
{
    return r->err;
}

int trace_csv_close(trace_csv_t *r)
{
    if (r->z_open) {
        inflateEnd(&r->zs);
        r->z_open = 0;
    }
    if (r->fd >= 0 && r->owns_fd) {
        close(r->fd);
    }
    r->fd = -1;
    r->owns_fd = 0;
    return 0;
}
