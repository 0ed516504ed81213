/* SPDX-License-Identifier: Apache-2.0 */
/*
 * out_file.h — how every host tool writes an output file without losing
 * data (upright-replay, upright-trace2bin, upright-bin2csv, upright-canmon).
 *
 * What it does
 *   out_file_open() decides, from what the path names, how the output is
 *   written, and refuses what would lose data:
 *
 *   "-"                      standard output, written in place.
 *   a path that does not exist, or an existing regular file
 *                            written to a new temporary file in the same
 *                            directory, "NAME.tmp-XXXXXX" (mkstemp: O_EXCL,
 *                            a unique name, so no existing file is ever
 *                            opened or removed by mistake), with the mode of
 *                            the file it replaces (else 0666 & ~umask).
 *                            out_file_commit() flushes, fsyncs, closes and
 *                            renames it over NAME (atomically: NAME is
 *                            either the old or the complete new file), then
 *                            fsyncs the directory. out_file_abort() or any
 *                            error removes the temporary file and leaves
 *                            NAME as it was.
 *   a character device or a FIFO, directly or through a symlink
 *                            (-o /dev/null, -o /dev/stdout on a terminal or
 *                            pipe, a named pipe): written in place, opened
 *                            without O_CREAT or O_TRUNC. The node itself is
 *                            never replaced (as root, `-o /dev/full` fails
 *                            with "No space left on device").
 *   the file standard output already is (-o /dev/stdout, /proc/self/fd/1
 *   when stdout is redirected to a file)
 *                            standard output, in place.
 *   refused (OUT_FILE_REFUSED, nothing is created or changed):
 *     - any input of the same run, compared by device and inode, not by
 *       name (hard links, symlinks, "./x" and "x" are the same file), also
 *       when the output is standard output (`tool IN >> IN`);
 *     - the output of another out_file_t of this process that is still open
 *       (same directory and name, or the same device/FIFO, or standard
 *       output twice);
 *     - a symlink to a regular file or to nothing (give the real path), a
 *       directory, a block device, a socket.
 *
 * Errors
 *   "PATH: what is wrong" in out_file_error(). OUT_FILE_REFUSED is a usage
 *   error (tools exit 2), OUT_FILE_IO an I/O error (tools exit 1).
 *
 * Signals
 *   out_file_remove_temps() is async-signal-safe: a tool's signal handler
 *   calls it to leave no temporary file behind. A process killed by SIGKILL
 *   leaves its data in NAME.tmp-XXXXXX next to NAME.
 *
 * Limits
 *   OUT_FILE_MAX_OPEN outputs open at a time, OUT_FILE_PATH_MAX bytes per
 *   path. Host and Linux only (POSIX).
 */
#ifndef UPRIGHT_OUT_FILE_H
#define UPRIGHT_OUT_FILE_H

#include <stdio.h>
#include <sys/types.h>

#define OUT_FILE_PATH_MAX 1024
#define OUT_FILE_MAX_OPEN 8

#define OUT_FILE_OK      0
#define OUT_FILE_IO      (-1) /* cannot create / write / rename: exit 1 */
#define OUT_FILE_REFUSED (-2) /* the path names something that must not be written: exit 2 */

#define OUT_FILE_STDOUT   1 /* standard output, in place */
#define OUT_FILE_RENAME   2 /* temporary file renamed over the path on commit */
#define OUT_FILE_IN_PLACE 3 /* character device or FIFO, written in place */

typedef struct out_file {
    FILE *fp;  /* write here after a successful out_file_open() */
    int kind;  /* OUT_FILE_STDOUT / _RENAME / _IN_PLACE, 0 when not open */
    int slot;  /* index in the process's table of open outputs */
    dev_t dev; /* RENAME: the directory's device and inode; IN_PLACE: the node's */
    ino_t ino;
    char path[OUT_FILE_PATH_MAX];
    char tmp[OUT_FILE_PATH_MAX + 16];
    char err[OUT_FILE_PATH_MAX + 200];
} out_file_t;

/* Opens PATH for writing as described above. INPUTS are the paths this run
 * reads ("-" = standard input; paths that do not exist are skipped), N_INPUTS
 * of them. OUT_FILE_OK, OUT_FILE_IO or OUT_FILE_REFUSED (message in o->err). */
int out_file_open(out_file_t *o, const char *path, const char *const *inputs, int n_inputs);

/* Finishes the output: flush (and for a temporary file fsync, close, rename,
 * fsync of the directory). OUT_FILE_OK or OUT_FILE_IO (then the temporary
 * file is removed and PATH is untouched). Standard output stays open. */
int out_file_commit(out_file_t *o);

/* Gives up: flushes standard output (the complete lines written so far stay),
 * closes anything else and removes the temporary file. Safe on a closed o. */
void out_file_abort(out_file_t *o);

/* 1 when the stream can seek (a temporary file; /dev/null), else 0. */
int out_file_seekable(const out_file_t *o);

const char *out_file_error(const out_file_t *o);

/* Removes every temporary file of the outputs still open. Async-signal-safe. */
void out_file_remove_temps(void);

#endif
