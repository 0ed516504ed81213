/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_paramfile.h — the parameter FILE: text, versioned, with units. A
 * generic parser (name, value, unit tuples handed to the consumer's bind
 * callback, which maps names to its own table) and a writer.
 *
 * Format, version 1
 *     # written by upright-calibrate drift trace.csv 2026-12-21
 *     upright-params 1
 *     fusion.drift_c1_x = 1.25e-03 rad/s
 *     cal.acc_m_00 = 1.0021
 *   - '#' starts a comment that runs to the end of the line, on a line of
 *     its own or after an entry; blank lines are ignored.
 *   - The first line that is not blank or a comment is the header: the magic
 *     "upright-params" and the format version (FW_PARAMFILE_VERSION).
 *   - Then one parameter per line: NAME = VALUE [UNIT].
 *     NAME   <module>.<field>: module [a-z][a-z0-9_]*, field [a-z0-9_]+, one
 *            dot, at most FW_PARAMFILE_NAME_MAX - 1 characters. By the
 *            project's convention 3-vectors are <name>_x/_y/_z and 3x3
 *            matrices <name>_00 .. _22, row-major (the consumers' rule: the
 *            parser only checks the syntax).
 *     VALUE  a decimal number: [+-] digits [. digits] [e|E [+-] digits]
 *            (a digit before or after the point), at most 19 significant
 *            digits. It is converted exactly: the binary32 nearest to the
 *            decimal, ties to even, found by integer arithmetic (no strtod:
 *            newlib's allocates and is double; this gives the same bits on
 *            every target). The result must be 0 or a normal float:
 *            "nan", "inf", 1e39 and 1e-39 are refused.
 *     UNIT   the SI unit the consumer expects, 1..FW_PARAMFILE_UNIT_MAX - 1
 *            characters: letters, digits and _ / * ^ ( ) . % + -, e.g.
 *            rad/s, m/s^2, uT, rad/s/sqrt(Hz), N*m/rad. A dimensionless
 *            parameter has no unit (or "1"). fw_paramfile_check_unit() is
 *            the comparison.
 *   - Spaces and tabs separate; lines end with LF or CR LF (the last one
 *     may lack it); a line is at most FW_PARAMFILE_LINE_MAX bytes without
 *     its line end.
 *
 * Errors: the first stops the parse with the message "FILE:LINE: what"
 * (fw_paramfile_t.err) and a code: no header or an unknown version, a line
 * too long, a NUL byte or another control character, a malformed name, a
 * missing '=', an unparsable value, a value that is not finite or not
 * normal after rounding, a malformed unit, trailing junk, a duplicate name
 * (both lines named), more than FW_PARAMFILE_MAX_ENTRIES entries, and
 * whatever the consumer's bind callback refuses (unknown name, a unit that
 * differs from the one it expects, a value out of its range). Entries bound
 * before an error stay bound: a consumer binds into a scratch copy and
 * commits it only when the whole file parsed (nothing is lost on bad input).
 *
 * Writer: fw_paramfile_format_*() produce the header and entry lines; values
 * are written as the shortest decimal (1..9 significant digits) that this
 * parser reads back to the same bits, fixed notation for 1e-2 <= |v| < 1e7,
 * otherwise d.ddde-05 style.
 *
 * Firmware-grade: C11, no heap, no stdio, no floating-point arithmetic in
 * the conversions (integers only: the same bits on host and MCU), bounded
 * stack (the conversions use a 384-bit integer, about 200 bytes). All parse
 * state lives in fw_paramfile_t (about 2.3 KB: static storage).
 */
#ifndef UPRIGHT_FW_PARAMFILE_H
#define UPRIGHT_FW_PARAMFILE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FW_PARAMFILE_MAGIC       "upright-params"
#define FW_PARAMFILE_VERSION     1
#define FW_PARAMFILE_LINE_MAX    200 /* bytes per line, without the line end */
#define FW_PARAMFILE_NAME_MAX    48  /* name buffer, NUL included */
#define FW_PARAMFILE_UNIT_MAX    32  /* unit buffer, NUL included */
#define FW_PARAMFILE_MAX_ENTRIES 256 /* parameters per file */
#define FW_PARAMFILE_ERR_MAX     256 /* message buffer, NUL included */
#define FW_PARAMFILE_VALUE_MAX   16  /* fw_paramfile_format_value(): longest text + NUL */

/* Result codes (fw_paramfile_t.code). The bind callback returns 0 or one of
 * FW_PARAMFILE_E_UNKNOWN .. FW_PARAMFILE_E_BIND. */
#define FW_PARAMFILE_OK              0
#define FW_PARAMFILE_E_HEADER        (-1)  /* no "upright-params N" header first, or a second one */
#define FW_PARAMFILE_E_VERSION       (-2)  /* a format version this build does not read */
#define FW_PARAMFILE_E_LONG          (-3)  /* line longer than FW_PARAMFILE_LINE_MAX */
#define FW_PARAMFILE_E_CHAR          (-4)  /* NUL byte or other control character */
#define FW_PARAMFILE_E_NAME          (-5)  /* malformed parameter name */
#define FW_PARAMFILE_E_SYNTAX        (-6)  /* no '=' after the name, or no value */
#define FW_PARAMFILE_E_VALUE         (-7)  /* unparsable number */
#define FW_PARAMFILE_E_NONFINITE     (-8)  /* nan/inf, or out of the normal float range */
#define FW_PARAMFILE_E_UNIT          (-9)  /* malformed unit */
#define FW_PARAMFILE_E_JUNK          (-10) /* something after the unit */
#define FW_PARAMFILE_E_DUPLICATE     (-11)
#define FW_PARAMFILE_E_TOO_MANY      (-12) /* more than FW_PARAMFILE_MAX_ENTRIES */
#define FW_PARAMFILE_E_ARGS          (-13) /* NULL text with len > 0, NULL bind */
#define FW_PARAMFILE_E_UNKNOWN       (-20) /* bind: no such parameter */
#define FW_PARAMFILE_E_UNIT_MISMATCH (-21) /* bind: not the unit the consumer expects */
#define FW_PARAMFILE_E_RANGE         (-22) /* bind: outside the consumer's range */
#define FW_PARAMFILE_E_BIND          (-23) /* bind: any other refusal */

/* One parameter as the bind callback sees it (valid during the call). */
typedef struct fw_paramfile_entry {
    const char *name; /* NUL-terminated, syntax checked */
    const char *unit; /* "" when the line has none */
    float value;      /* finite: 0 or normal */
    uint32_t line;    /* 1-based line number */
} fw_paramfile_entry_t;

/* Binds one entry to the consumer's table: returns 0, or a
 * FW_PARAMFILE_E_* code with a reason in why (NUL-terminated, at most
 * why_len bytes, e.g. "unknown parameter"); the parse then stops with
 * "FILE:LINE: NAME: why". */
typedef int (*fw_paramfile_bind_fn)(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t why_len);

typedef struct fw_paramfile {
    /* the names bound so far (duplicate check): offset in the text, length, line */
    uint32_t seen_off[FW_PARAMFILE_MAX_ENTRIES];
    uint32_t seen_line[FW_PARAMFILE_MAX_ENTRIES];
    uint8_t seen_len[FW_PARAMFILE_MAX_ENTRIES];
    uint32_t entries;               /* parameters bound */
    uint32_t version;               /* format version read from the header (0: none yet) */
    uint32_t err_line;              /* line of the error, 0 when none */
    int code;                       /* FW_PARAMFILE_OK or FW_PARAMFILE_E_* */
    char err[FW_PARAMFILE_ERR_MAX]; /* "FILE:LINE: what", "" when ok */
} fw_paramfile_t;

/* Parses text[0..len) (the whole file; NUL bytes in it are errors), named
 * FILE in the messages (NULL: "<params>"), calling bind for every entry in
 * file order. Returns FW_PARAMFILE_OK or the code of the first error (also
 * in p->code, the message in p->err). An empty text or one with only
 * comments is an error (no header); a header without entries is valid. */
int fw_paramfile_parse(fw_paramfile_t *p, const char *file, const char *text, size_t len, fw_paramfile_bind_fn bind,
                       void *ctx);

/* For bind callbacks: 0 when the entry's unit is the expected one ("" or
 * "1" for a dimensionless parameter, expected ""), else
 * FW_PARAMFILE_E_UNIT_MISMATCH with the reason in why ("unit 'deg', expected
 * 'rad'", "missing unit 'rad/s'"). */
int fw_paramfile_check_unit(const fw_paramfile_entry_t *e, const char *expected, char *why, size_t why_len);

/* Exact decimal -> binary32 (the parser's conversion) of s[0..len): 0 and
 * *out, or FW_PARAMFILE_E_VALUE / FW_PARAMFILE_E_NONFINITE. */
int fw_paramfile_parse_value(const char *s, size_t len, float *out);

/* 1 when NAME is a well-formed parameter name (syntax above), else 0. */
int fw_paramfile_name_ok(const char *name);
/* 1 when UNIT is "" or a well-formed unit, else 0. */
int fw_paramfile_unit_ok(const char *unit);

/* Writer. Each returns the length written (without the NUL), or -1 when
 * the buffer is too small, the value not finite, or name / unit malformed;
 * the buffer always ends with a NUL when n > 0. */
int fw_paramfile_format_header(char *buf, size_t n);         /* "upright-params 1\n" */
int fw_paramfile_format_value(char *buf, size_t n, float v); /* shortest round trip */
int fw_paramfile_format_line(char *buf, size_t n, const char *name, float v,
                             const char *unit); /* "NAME = VALUE UNIT\n" ("NAME = VALUE\n" for "") */

#ifdef __cplusplus
}
#endif
#endif
