/* SPDX-License-Identifier: Apache-2.0 */
/*
 * num_parse.h — numbers from command lines and text files, checked in full.
 *
 * What it does
 *   Converts a whole string (no leading or trailing text; surrounding blanks
 *   are not allowed either) to a number and checks it against [lo, hi]:
 *   - num_parse_double: strtod syntax (decimal, exponent, hex float); NaN
 *     and inf are never accepted, overflow (1e999) is out of range;
 *   - num_parse_u64: decimal, or hexadecimal with 0x; no sign, no fraction.
 *   A value that passes is finite and inside [lo, hi], so a later cast to an
 *   integer type wide enough for lo..hi is defined.
 *
 * Returns NUM_OK, NUM_E_SYNTAX (empty, not a number, trailing text, NaN) or
 * NUM_E_RANGE (outside [lo, hi], inf, overflow); num_parse_what() names
 * them for messages.
 */
#ifndef UPRIGHT_NUM_PARSE_H
#define UPRIGHT_NUM_PARSE_H

#include <stdint.h>

#define NUM_OK       0
#define NUM_E_SYNTAX (-1)
#define NUM_E_RANGE  (-2)

int num_parse_double(const char *s, double lo, double hi, double *out);
int num_parse_u64(const char *s, uint64_t lo, uint64_t hi, uint64_t *out);

/* "not a number" / "out of range" / "ok". */
const char *num_parse_what(int rc);

#endif
