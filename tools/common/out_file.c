/* SPDX-License-Identifier: Apache-2.0 */
/*
 * out_file.c — writing an output file without losing data (see out_file.h).
 */
#define _GNU_SOURCE

#include "out_file.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The outputs open in this process. tmp[] is what a signal handler removes;
 * has_tmp is set after tmp[] is complete and cleared before it changes. */
static struct {
    const out_file_t *o;
    volatile sig_atomic_t has_tmp;
    char tmp[OUT_FILE_PATH_MAX + 16];
} g_open[OUT_FILE_MAX_OPEN];

static int fail(out_file_t *o, int code, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static int fail(out_file_t *o, int code, const char *fmt, ...)
{
    char what[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    snprintf(o->err, sizeof o->err, "%s: %s", o->path, what);
    return code;
}

static const char *base_name(const char *p)
{
    const char *s = strrchr(p, '/');
    return s != NULL ? s + 1 : p;
}

/* The directory part of P ("." when none). 0, or -1 when it does not fit. */
static int dir_name(const char *p, char *out, size_t n)
{
    const char *s = strrchr(p, '/');
    if (s == NULL) {
        snprintf(out, n, ".");
        return 0;
    }
    size_t len = s == p ? 1u : (size_t)(s - p);
    if (len >= n) {
        return -1;
    }
    memcpy(out, p, len);
    out[len] = '\0';
    return 0;
}

static void release(out_file_t *o)
{
    /* Only this output's own slot (a never-opened, zeroed o owns none). */
    if (o->slot >= 0 && o->slot < OUT_FILE_MAX_OPEN && g_open[o->slot].o == o) {
        g_open[o->slot].has_tmp = 0;
        g_open[o->slot].o = NULL;
    }
    o->slot = -1;
    o->kind = 0;
    o->fp = NULL;
}

/* 1 when ST is the same file as a regular-file input. */
static int is_input(const struct stat *st, const char *const *inputs, int n, const char **which)
{
    for (int i = 0; i < n; i++) {
        struct stat in;
        int r = strcmp(inputs[i], "-") == 0 ? fstat(0, &in) : stat(inputs[i], &in);
        if (r == 0 && S_ISREG(in.st_mode) && in.st_dev == st->st_dev && in.st_ino == st->st_ino) {
            *which = strcmp(inputs[i], "-") == 0 ? "standard input" : inputs[i];
            return 1;
        }
    }
    return 0;
}

/* Another open output of the same kind on the same (dev, ino[, name]). */
static int taken(const out_file_t *o)
{
    for (int i = 0; i < OUT_FILE_MAX_OPEN; i++) {
        const out_file_t *p = g_open[i].o;
        if (p == NULL || p == o || p->kind != o->kind) {
            continue;
        }
        if (o->kind == OUT_FILE_STDOUT) {
            return 1;
        }
        if (p->dev == o->dev && p->ino == o->ino &&
            (o->kind == OUT_FILE_IN_PLACE || strcmp(base_name(p->path), base_name(o->path)) == 0)) {
            return 1;
        }
    }
    return 0;
}

static int open_stdout(out_file_t *o, const char *const *inputs, int n_inputs)
{
    struct stat st;
    const char *which = NULL;
    if (fstat(1, &st) == 0 && is_input(&st, inputs, n_inputs, &which)) {
        return fail(o, OUT_FILE_REFUSED, "standard output is the input file %s: refused", which);
    }
    o->kind = OUT_FILE_STDOUT;
    if (taken(o)) {
        o->kind = 0;
        return fail(o, OUT_FILE_REFUSED, "standard output is already another output of this run");
    }
    o->fp = stdout;
    return OUT_FILE_OK;
}

static int open_in_place(out_file_t *o, const struct stat *st)
{
    o->kind = OUT_FILE_IN_PLACE;
    o->dev = st->st_dev;
    o->ino = st->st_ino;
    if (taken(o)) {
        o->kind = 0;
        return fail(o, OUT_FILE_REFUSED, "is already another output of this run");
    }
    int fd = open(o->path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        o->kind = 0;
        return fail(o, OUT_FILE_IO, "cannot open: %s", strerror(errno));
    }
    struct stat now;
    if (fstat(fd, &now) != 0 || now.st_dev != st->st_dev || now.st_ino != st->st_ino ||
        !(S_ISCHR(now.st_mode) || S_ISFIFO(now.st_mode))) {
        close(fd);
        o->kind = 0;
        return fail(o, OUT_FILE_REFUSED, "changed while it was being opened: refused");
    }
    o->fp = fdopen(fd, "w");
    if (o->fp == NULL) {
        int e = errno;
        close(fd);
        o->kind = 0;
        return fail(o, OUT_FILE_IO, "%s", strerror(e));
    }
    return OUT_FILE_OK;
}

static int open_rename(out_file_t *o, const struct stat *existing)
{
    char dir[OUT_FILE_PATH_MAX];
    struct stat dst;
    if (base_name(o->path)[0] == '\0') {
        return fail(o, OUT_FILE_REFUSED, "names a directory, not a file");
    }
    if (dir_name(o->path, dir, sizeof dir) != 0 || stat(dir, &dst) != 0) {
        return fail(o, OUT_FILE_IO, "cannot use its directory: %s", strerror(errno));
    }
    o->kind = OUT_FILE_RENAME;
    o->dev = dst.st_dev;
    o->ino = dst.st_ino;
    if (taken(o)) {
        o->kind = 0;
        return fail(o, OUT_FILE_REFUSED, "is already another output of this run");
    }
    mode_t mode;
    if (existing != NULL) {
        mode = existing->st_mode & 0777;
    } else {
        mode_t mask = umask(0);
        umask(mask);
        mode = 0666 & ~mask;
    }
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp-XXXXXX", o->path);
    int fd = mkostemp(o->tmp, O_CLOEXEC);
    if (fd < 0) {
        o->kind = 0;
        return fail(o, OUT_FILE_IO, "cannot create a temporary file in %s: %s", dir, strerror(errno));
    }
    memcpy(g_open[o->slot].tmp, o->tmp, sizeof o->tmp);
    g_open[o->slot].has_tmp = 1;
    if (fchmod(fd, mode) != 0) {
        /* keeps mkstemp's 0600: safe, only less readable */
    }
    if (existing != NULL && geteuid() == 0 && fchown(fd, existing->st_uid, existing->st_gid) != 0) {
        /* root replacing another user's file: that user keeps it if possible */
    }
    o->fp = fdopen(fd, "w");
    if (o->fp == NULL) {
        int e = errno;
        close(fd);
        unlink(o->tmp);
        g_open[o->slot].has_tmp = 0;
        o->kind = 0;
        return fail(o, OUT_FILE_IO, "%s", strerror(e));
    }
    return OUT_FILE_OK;
}

int out_file_open(out_file_t *o, const char *path, const char *const *inputs, int n_inputs)
{
    memset(o, 0, sizeof *o);
    o->slot = -1;
    if (path == NULL || path[0] == '\0') {
        snprintf(o->err, sizeof o->err, "empty output path");
        return OUT_FILE_REFUSED;
    }
    if (strlen(path) >= sizeof o->path) {
        snprintf(o->err, sizeof o->err, "%.60s...: output path longer than %d bytes", path, OUT_FILE_PATH_MAX - 1);
        return OUT_FILE_REFUSED;
    }
    memcpy(o->path, path, strlen(path) + 1);
    for (int i = 0; i < OUT_FILE_MAX_OPEN && o->slot < 0; i++) {
        if (g_open[i].o == NULL) {
            o->slot = i;
        }
    }
    if (o->slot < 0) {
        return fail(o, OUT_FILE_IO, "more than %d outputs open at once", OUT_FILE_MAX_OPEN);
    }
    g_open[o->slot].o = o;
    g_open[o->slot].has_tmp = 0;

    int rc;
    struct stat lst, st, out1;
    int have_out1 = fstat(1, &out1) == 0;
    const char *which = NULL;
    if (strcmp(path, "-") == 0) {
        rc = open_stdout(o, inputs, n_inputs);
    } else if (lstat(path, &lst) != 0) {
        rc = errno == ENOENT ? open_rename(o, NULL) : fail(o, OUT_FILE_IO, "%s", strerror(errno));
    } else if (stat(path, &st) != 0) {
        rc = fail(o, OUT_FILE_REFUSED, "is a symbolic link to nothing (%s): give a real path", strerror(errno));
    } else if (is_input(&st, inputs, n_inputs, &which)) {
        rc = fail(o, OUT_FILE_REFUSED, "is the input file %s: refused (it would be replaced)", which);
    } else if (have_out1 && st.st_dev == out1.st_dev && st.st_ino == out1.st_ino) {
        rc = open_stdout(o, inputs, n_inputs); /* -o /dev/stdout, /proc/self/fd/1 */
    } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
        rc = open_in_place(o, &st);
    } else if (S_ISLNK(lst.st_mode)) {
        rc = fail(o, OUT_FILE_REFUSED, "is a symbolic link to %s: give the path it points to",
                  S_ISREG(st.st_mode) ? "a regular file" : "something that is not a file");
    } else if (S_ISREG(st.st_mode)) {
        rc = access(path, W_OK) != 0 ? fail(o, OUT_FILE_IO, "not writable: %s", strerror(errno)) : open_rename(o, &st);
    } else {
        rc = fail(o, OUT_FILE_REFUSED, "is %s: refused",
                  S_ISDIR(st.st_mode)    ? "a directory"
                  : S_ISBLK(st.st_mode)  ? "a block device"
                  : S_ISSOCK(st.st_mode) ? "a socket"
                                         : "not a regular file");
    }
    if (rc != OUT_FILE_OK) {
        release(o);
    }
    return rc;
}

int out_file_commit(out_file_t *o)
{
    int rc = OUT_FILE_OK;
    if (o->kind == OUT_FILE_STDOUT) {
        if (fflush(stdout) != 0 || ferror(stdout)) {
            rc = fail(o, OUT_FILE_IO, "write error: %s", strerror(errno));
        }
    } else if (o->kind == OUT_FILE_IN_PLACE) {
        int bad = fflush(o->fp) != 0 || ferror(o->fp);
        int e = errno;
        if (fclose(o->fp) != 0 && !bad) {
            bad = 1;
            e = errno;
        }
        if (bad) {
            rc = fail(o, OUT_FILE_IO, "write error: %s", strerror(e));
        }
    } else if (o->kind == OUT_FILE_RENAME) {
        int bad = fflush(o->fp) != 0 || ferror(o->fp) || fsync(fileno(o->fp)) != 0;
        int e = errno;
        if (fclose(o->fp) != 0 && !bad) {
            bad = 1;
            e = errno;
        }
        if (bad) {
            rc = fail(o, OUT_FILE_IO, "write error: %s", strerror(e));
        } else if (rename(o->tmp, o->path) != 0) {
            rc = fail(o, OUT_FILE_IO, "cannot rename %s to it: %s", o->tmp, strerror(errno));
        } else {
            g_open[o->slot].has_tmp = 0;
            char dir[OUT_FILE_PATH_MAX];
            if (dir_name(o->path, dir, sizeof dir) == 0) {
                int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
                if (dfd >= 0) {
                    (void)fsync(dfd); /* the rename is durable (best effort) */
                    close(dfd);
                }
            }
        }
        if (rc != OUT_FILE_OK) {
            unlink(o->tmp);
        }
    } else {
        snprintf(o->err, sizeof o->err, "%s: not open", o->path);
        return OUT_FILE_IO;
    }
    release(o);
    return rc;
}

void out_file_abort(out_file_t *o)
{
    if (o->kind == OUT_FILE_STDOUT) {
        fflush(stdout);
    } else if (o->kind == OUT_FILE_IN_PLACE) {
        fclose(o->fp);
    } else if (o->kind == OUT_FILE_RENAME) {
        g_open[o->slot].has_tmp = 0;
        fclose(o->fp);
        unlink(o->tmp);
    } else {
        return; /* not open */
    }
    release(o);
}

int out_file_seekable(const out_file_t *o)
{
    if (o->kind == OUT_FILE_RENAME) {
        return 1;
    }
    if (o->kind == OUT_FILE_IN_PLACE) {
        struct stat st;
        return fstat(fileno(o->fp), &st) == 0 && S_ISCHR(st.st_mode) && lseek(fileno(o->fp), 0, SEEK_CUR) >= 0;
    }
    return 0;
}

const char *out_file_error(const out_file_t *o)
{
    return o->err;
}

void out_file_remove_temps(void)
{
    for (int i = 0; i < OUT_FILE_MAX_OPEN; i++) {
        if (g_open[i].has_tmp) {
            unlink(g_open[i].tmp);
            g_open[i].has_tmp = 0;
        }
    }
}
