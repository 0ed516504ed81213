/*
 * trace_csv.c — host-only CSV trace reader (see trace_csv.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "trace_csv.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *const k_gyr[3] = {"gyr_x", "gyr_y", "gyr_z"};
static const char *const k_acc[3] = {"acc_x", "acc_y", "acc_z"};
static const char *const k_mag[3] = {"mag_x", "mag_y", "mag_z"};

static void set_err(trace_csv_t *r, unsigned long line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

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
    if (!(t >= 0.0 && t <= 4294.967295)) {
        return -1;
    }
    double x = t * 1e6 + 0.5;
    if (x >= 4294967295.0) {
        *us = 4294967295u;
    } else {
        *us = (uint32_t)x;
    }
    return 0;
}

/* Reads more bytes into buf after the unread part. 1 = got bytes, 0 = EOF,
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
    for (;;) {
        ssize_t n = read(r->fd, r->buf + r->buf_len, sizeof r->buf - r->buf_len);
        if (n > 0) {
            r->buf_len += (size_t)n;
            if (!r->is_gzip) {
                r->src_pos += (off_t)n;
            }
            return 1;
        }
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n < 0) {
            set_err(r, 0, "read error: %s", strerror(errno));
            return -1;
        }
        r->eof = 1;
        if (r->is_gzip && r->pid_gzip > 0) {
            int st = 0;
            pid_t p;
            do {
                p = waitpid(r->pid_gzip, &st, 0);
            } while (p < 0 && errno == EINTR);
            r->pid_gzip = 0;
            if (p < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
                set_err(r, 0, "gzip -dc failed: corrupt or truncated gzip data (or gzip missing)");
                return -1;
            }
        }
        return 0;
    }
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

/* Starts `gzip -dc` reading the source. The bytes already in buf were
 * read from fd: if fd can seek back, gzip reads fd from the start; else a
 * feeder child writes those bytes, then the rest of fd, into gzip's stdin. */
static int start_gzip(trace_csv_t *r)
{
    int out[2], in[2] = {-1, -1};
    int seekable = lseek(r->fd, 0, SEEK_SET) == 0;
    if (pipe(out) != 0 || (!seekable && pipe(in) != 0)) {
        set_err(r, 0, "pipe: %s", strerror(errno));
        return -1;
    }
    fflush(NULL);
    pid_t g = fork();
    if (g < 0) {
        set_err(r, 0, "fork: %s", strerror(errno));
        return -1;
    }
    if (g == 0) {
        int src = seekable ? r->fd : in[0];
        if (dup2(src, 0) < 0 || dup2(out[1], 1) < 0) {
            _exit(126);
        }
        close(out[0]);
        close(out[1]);
        if (!seekable) {
            close(in[0]);
            close(in[1]);
        }
        if (r->fd > 2) {
            close(r->fd);
        }
        execlp("gzip", "gzip", "-dc", (char *)NULL);
        _exit(127);
    }
    r->pid_gzip = g;
    if (!seekable) {
        pid_t f = fork();
        if (f < 0) {
            set_err(r, 0, "fork: %s", strerror(errno));
            return -1;
        }
        if (f == 0) {
            close(out[0]);
            close(out[1]);
            close(in[0]);
            const char *p = r->buf;
            size_t n = r->buf_len;
            for (;;) {
                while (n > 0) {
                    ssize_t w = write(in[1], p, n);
                    if (w < 0 && errno == EINTR) {
                        continue;
                    }
                    if (w <= 0) {
                        _exit(1);
                    }
                    p += w;
                    n -= (size_t)w;
                }
                ssize_t m = read(r->fd, r->buf, sizeof r->buf);
                if (m < 0 && errno == EINTR) {
                    continue;
                }
                if (m <= 0) {
                    _exit(m < 0 ? 1 : 0);
                }
                p = r->buf;
                n = (size_t)m;
            }
        }
        r->pid_feed = f;
        close(in[0]);
        close(in[1]);
    }
    close(out[1]);
    if (!seekable) {
        if (r->fd > 2) {
            close(r->fd);
        }
        r->src_fd = -1;
    }
    r->fd = out[0];
    r->is_gzip = 1;
    r->buf_len = 0;
    r->buf_pos = 0;
    return 0;
}

int trace_csv_open(trace_csv_t *r, const char *path)
{
    memset(r, 0, sizeof *r);
    r->fd = -1;
    r->src_fd = -1;
    r->col_t = -1;
    for (int k = 0; k < 3; k++) {
        r->col_gyr[k] = r->col_acc[k] = r->col_mag[k] = -1;
    }
    if (path == NULL) {
        snprintf(r->err, sizeof r->err, "trace_csv_open: no path");
        return TRACE_CSV_ERR;
    }
    int is_stdin = strcmp(path, "-") == 0;
    const char *shown = is_stdin ? "<stdin>" : path;
    snprintf(r->path, sizeof r->path, "%s", shown);
    if (is_stdin) {
        r->fd = 0;
    } else {
        r->fd = open(path, O_RDONLY);
        if (r->fd < 0) {
            set_err(r, 0, "cannot open: %s", strerror(errno));
            return TRACE_CSV_ERR;
        }
    }
    struct stat st;
    if (fstat(r->fd, &st) == 0 && S_ISREG(st.st_mode)) {
        r->src_size = st.st_size;
        r->src_fd = r->fd;
    }
    /* Sniff the gzip magic. */
    while (r->buf_len < 2 && !r->eof) {
        if (fill(r) < 0) {
            return TRACE_CSV_ERR;
        }
    }
    if (r->buf_len >= 2 && (unsigned char)r->buf[0] == 0x1f && (unsigned char)r->buf[1] == 0x8b) {
        if (start_gzip(r) != 0) {
            return TRACE_CSV_ERR;
        }
    }

    /* Header. */
    int g = get_line(r);
    if (g < 0) {
        return TRACE_CSV_ERR;
    }
    if (g == 0) {
        set_err(r, 1, "empty file: no header line");
        return TRACE_CSV_ERR;
    }
    char *line = r->line;
    if ((unsigned char)line[0] == 0xEF && (unsigned char)line[1] == 0xBB &&
        (unsigned char)line[2] == 0xBF) {
        line += 3; /* UTF-8 byte order mark */
    }
    char *f[TRACE_CSV_MAX_COLS];
    int n = split(line, f, TRACE_CSV_MAX_COLS);
    if (n > TRACE_CSV_MAX_COLS) {
        set_err(r, 1, "header has %d columns, at most %d supported", n, TRACE_CSV_MAX_COLS);
        return TRACE_CSV_ERR;
    }
    for (int i = 0; i < n; i++) {
        char *name = trim(f[i]);
        if (name[0] == '\0') {
            set_err(r, 1, "header: column %d has an empty name", i + 1);
            return TRACE_CSV_ERR;
        }
        if (strlen(name) >= TRACE_CSV_NAME_MAX) {
            set_err(r, 1, "header: column %d name longer than %d characters", i + 1,
                    TRACE_CSV_NAME_MAX - 1);
            return TRACE_CSV_ERR;
        }
        r->ncols = i;
        if (find_col(r, name) >= 0) {
            set_err(r, 1, "header: duplicate column '%s'", name);
            return TRACE_CSV_ERR;
        }
        snprintf(r->names[i], TRACE_CSV_NAME_MAX, "%s", name);
    }
    r->ncols = n;
    r->col_t = find_col(r, "t_s");
    if (r->col_t < 0) {
        set_err(r, 1, "missing required column 't_s'");
        return TRACE_CSV_ERR;
    }
    for (int k = 0; k < 3; k++) {
        r->col_gyr[k] = find_col(r, k_gyr[k]);
        if (r->col_gyr[k] < 0) {
            set_err(r, 1, "missing required column '%s'", k_gyr[k]);
            return TRACE_CSV_ERR;
        }
    }
    for (int k = 0; k < 3; k++) {
        r->col_acc[k] = find_col(r, k_acc[k]);
        if (r->col_acc[k] < 0) {
            set_err(r, 1, "missing required column '%s'", k_acc[k]);
            return TRACE_CSV_ERR;
        }
    }
    int nm = 0;
    for (int k = 0; k < 3; k++) {
        r->col_mag[k] = find_col(r, k_mag[k]);
        nm += r->col_mag[k] >= 0;
    }
    if (nm != 0 && nm != 3) {
        for (int k = 0; k < 3; k++) {
            if (r->col_mag[k] < 0) {
                set_err(r, 1, "incomplete magnetometer columns: missing '%s' (give all three or none)",
                        k_mag[k]);
                return TRACE_CSV_ERR;
            }
        }
    }
    r->has_mag = nm == 3;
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
    hal_imu_sample_t *x = &r->sample;
    double t = 0.0;
    if (parse_num(r, f[r->col_t], r->col_t, 0, NULL, &t) != 0) {
        return TRACE_CSV_ERR;
    }
    if (trace_csv_seconds_to_us(t, &x->t_us) != 0) {
        set_err(r, r->line_no, "t_s = %.40s out of range (0 .. 4294.967295 s)", trim(f[r->col_t]));
        return TRACE_CSV_ERR;
    }
    r->t_s = t;
    for (int k = 0; k < 3; k++) {
        if (parse_num(r, f[r->col_gyr[k]], r->col_gyr[k], 1, &x->gyr[k], NULL) != 0 ||
            parse_num(r, f[r->col_acc[k]], r->col_acc[k], 1, &x->acc[k], NULL) != 0) {
            return TRACE_CSV_ERR;
        }
    }
    x->flags = 0;
    if (r->has_mag) {
        int ok = 1;
        for (int k = 0; k < 3; k++) {
            if (parse_num(r, f[r->col_mag[k]], r->col_mag[k], 1, &x->mag[k], NULL) != 0) {
                return TRACE_CSV_ERR;
            }
            ok = ok && !isnan(x->mag[k]);
        }
        if (ok) {
            x->flags |= HAL_IMU_MAG_VALID;
        }
    } else {
        x->mag[0] = x->mag[1] = x->mag[2] = 0.0f;
    }
    for (int k = 0; k < r->nextra; k++) {
        int c = r->extra_col[k];
        if (parse_num(r, f[c], c, 0, NULL, &r->extra[k]) != 0) {
            return TRACE_CSV_ERR;
        }
    }
    r->rows++;
    return TRACE_CSV_ROW;
}

const hal_imu_sample_t *trace_csv_sample(const trace_csv_t *r)
{
    return &r->sample;
}

double trace_csv_extra(const trace_csv_t *r, int k)
{
    if (k < 0 || k >= r->nextra) {
        return NAN;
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
    off_t pos = r->src_pos;
    if (r->is_gzip) {
        if (r->src_fd < 0) {
            return -1.0;
        }
        pos = lseek(r->src_fd, 0, SEEK_CUR); /* shared with gzip's stdin */
        if (pos < 0) {
            return -1.0;
        }
    }
    double p = (double)pos / (double)r->src_size;
    return p > 1.0 ? 1.0 : p;
}

const char *trace_csv_error(const trace_csv_t *r)
{
    return r->err;
}

int trace_csv_close(trace_csv_t *r)
{
    int rc = 0;
    int reached_eof = r->eof;
    if (r->fd >= 0 && r->fd != 0) {
        close(r->fd);
    }
    if (r->src_fd >= 0 && r->src_fd != r->fd && r->src_fd != 0) {
        close(r->src_fd);
    }
    r->fd = -1;
    r->src_fd = -1;
    pid_t pids[2] = {r->pid_gzip, r->pid_feed};
    for (int i = 0; i < 2; i++) {
        if (pids[i] <= 0) {
            continue;
        }
        if (!reached_eof) {
            kill(pids[i], SIGTERM); /* stopped early: our own children, don't wait on their input */
        }
        int st = 0;
        pid_t p;
        do {
            p = waitpid(pids[i], &st, 0);
        } while (p < 0 && errno == EINTR);
        /* A child killed because we stopped early is fine. */
        if (reached_eof && i == 0 && (p < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) &&
            r->err[0] == '\0') {
            set_err(r, 0, "gzip -dc failed");
            rc = TRACE_CSV_ERR;
        }
    }
    r->pid_gzip = r->pid_feed = 0;
    return rc;
}
