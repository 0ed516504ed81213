/* SPDX-License-Identifier: Apache-2.0 */
/*
 * candump.h — the candump -L log format of can-utils, as upright-canmon
 * reads (--replay, --play) and writes (--log) it.
 *
 *   (1700000000.123456) can0 123#DEADBEEF       11-bit data frame
 *   (1700000000.123456) can0 12345678#00        29-bit data frame
 *   (1700000000.123456) can0 123#R   123#R4     remote frame (with its DLC)
 *   (1700000000.123456) can0 20000004#0004...   error frame (CAN_ERR_FLAG)
 *   (1700000000.123456) can0 123##1DEAD         CAN FD: recognised, refused
 *
 * Ids are in SocketCAN form (linux/can.h: CAN_EFF_FLAG, CAN_RTR_FLAG,
 * CAN_ERR_FLAG). Timestamps 0 .. 1e11 s. A parsed line formats back to a
 * line that parses to the same frame (id, flags, length, bytes; the time to
 * the microsecond): the fuzz target fuzz_candump checks exactly that.
 * Lines are read with a bound, and a NUL byte or an overlong line is
 * reported, never cut into a shorter line.
 */
#ifndef UPRIGHT_CANDUMP_H
#define UPRIGHT_CANDUMP_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define CANDUMP_OK        0
#define CANDUMP_MALFORMED (-1)
#define CANDUMP_FD        (-2) /* a CAN FD frame ("##"): not supported */

#define CANDUMP_T_MAX 1e11 /* largest timestamp [s] */

/* Parses one line (NUL-terminated, trailing blanks and CR allowed).
 * CANDUMP_OK fills t [s], canid, len (0..8) and data[0..len-1]. */
int candump_parse_line(const char *line, double *t, uint32_t *canid, uint8_t *len, uint8_t data[8]);

/* Formats one frame as a line with its newline, like candump -L; t in
 * 0..CANDUMP_T_MAX. Returns the length (< n), or -1 when it does not fit. */
int candump_format_line(char *buf, size_t n, double t, const char *ifname, uint32_t canid, uint8_t len,
                        const uint8_t *data);

/* One line of F into BUF without the newline, NUL-terminated, at most
 * CAP - 1 bytes kept (*len of them). A last line without a newline counts. */
#define CANDUMP_LINE_EOF  0
#define CANDUMP_LINE_OK   1
#define CANDUMP_LINE_LONG 2 /* longer than CAP - 1: the rest was skipped */
#define CANDUMP_LINE_NUL  3 /* holds a NUL byte: a C string would show only part of it */
int candump_read_line(FILE *f, char *buf, size_t cap, size_t *len);

#endif
