/* SPDX-License-Identifier: Apache-2.0 */
/*
 * num_parse.c — full-string number parsing (see num_parse.h).
 */
#include "num_parse.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>

static int starts_ok(const char *s)
{
    return s != NULL && s[0] != '\0' && s[0] != ' ' && s[0] != '\t' && s[0] != '\n' && s[0] != '\r' && s[0] != '\f' &&
           s[0] != '\v';
}

int num_parse_double(const char *s, double lo, double hi, double *out)
{
    if (!starts_ok(s)) {
        return NUM_E_SYNTAX;
    }
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || isnan(v)) {
        return NUM_E_SYNTAX;
    }
    /* ERANGE with a tiny result is underflow to (near) 0: a real value. */
    if ((errno == ERANGE && fabs(v) > 1.0) || !isfinite(v) || !(v >= lo && v <= hi)) {
        return NUM_E_RANGE;
    }
    *out = v;
    return NUM_OK;
}

int num_parse_u64(const char *s, uint64_t lo, uint64_t hi, uint64_t *out)
{
    if (!starts_ok(s) || s[0] == '-' || s[0] == '+') {
        return NUM_E_SYNTAX;
    }
    char *end = NULL;
    errno = 0;
    unsigned long long v = strtoull(s, &end, (s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) ? 16 : 10);
    if (end == s || *end != '\0') {
        return NUM_E_SYNTAX;
    }
    if (errno == ERANGE || v < lo || v > hi) {
        return NUM_E_RANGE;
    }
    *out = (uint64_t)v;
    return NUM_OK;
}

const char *num_parse_what(int rc)
{
    return rc == NUM_OK ? "ok" : rc == NUM_E_RANGE ? "out of range" : "not a number";
}
