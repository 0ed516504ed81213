/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_paramfile.c — the parameter file format (firmware/app/fw_paramfile.h):
 *   values      the exact decimal -> binary32 conversion against glibc's
 *               correctly rounded strtof on random decimals, and halfway cases
 *   roundtrip   every 65521st float bit pattern and the edges of every binade are
 *               written
 *               and read back to the same bits, in as few digits as strtof
 *               needs (shortest round trip)
 *   file        a whole file written with the writer is parsed back: names,
 *               values (bits), units, line numbers
 *   errors      every parse error: code, line, and the words of the message
 *   units       fw_paramfile_check_unit
 *   paramload   the consumers' binding (tools/calibrate/paramload.h): fusion.*
 *               via replay_config's names and units, cal.*, sys./ctl./sup.;
 *               unknown names, wrong units, out-of-range values name their
 *               line, and a bad file leaves the targets unchanged
 * usage: test_paramfile [CASE] [TMPDIR]
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/tcase.h"
#include "fw_paramfile.h"
#include "fw_params.h"
#include "paramload.h"

static const char *g_tmp = "/tmp";

static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static uint64_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return g_rng;
}

static uint32_t bits(float f)
{
    uint32_t b;
    memcpy(&b, &f, sizeof b);
    return b;
}

static float from_bits(uint32_t b)
{
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static int normal_or_zero(float f)
{
    return f == 0.0f || (isfinite(f) && fabsf(f) >= 1.17549435e-38f);
}

static void t_values(void)
{
    char s[64];
    long checked = 0, refused = 0, mism = 0;
    for (int it = 0; it < 300000; it++) {
        int nd = 1 + (int)(rnd() % 19);
        int e = (int)(rnd() % 90) - 50;
        int k = 0;
        if (rnd() & 1) {
            s[k++] = '-';
        }
        int point = (int)(rnd() % (uint64_t)(nd + 1));
        for (int i = 0; i < nd; i++) {
            if (i == point && point > 0) {
                s[k++] = '.';
            }
            s[k++] = (char)('0' + (i == 0 ? 1 + rnd() % 9 : rnd() % 10));
        }
        k += snprintf(s + k, sizeof s - (size_t)k, "e%d", e);
        errno = 0;
        float ref = strtof(s, NULL);
        float got = 0.0f;
        int rc = fw_paramfile_parse_value(s, strlen(s), &got);
        if (normal_or_zero(ref) && !(errno == ERANGE && ref == 0.0f)) {
            checked++;
            if (rc != FW_PARAMFILE_OK || bits(got) != bits(ref)) {
                if (mism++ < 5) {
                    fprintf(stderr, "'%s': strtof %.9g (%08x), ours rc %d %.9g (%08x)\n", s, (double)ref, bits(ref), rc,
                            (double)got, bits(got));
                }
            }
        } else {
            refused++;
            if (rc != FW_PARAMFILE_E_NONFINITE && mism++ < 5) {
                fprintf(stderr, "'%s': strtof gives %g (not normal), ours rc %d\n", s, (double)ref, rc);
            }
        }
    }
    printf("values: %ld decimals equal to strtof bit for bit, %ld out of range refused, %ld mismatches\n", checked,
           refused, mism);
    CHECK_EQ(mism, 0);
    CHECK(checked > 200000 && refused > 1000);

    /* halfway cases and their neighbours: ties to even */
    static const struct {
        const char *s;
        uint32_t b;
    } k_half[] = {
        {"16777217", 0x4B800000u},           /* 2^24 + 1: between 2^24 and 2^24 + 2 -> even 2^24 */
        {"16777219", 0x4B800002u},           /* 2^24 + 3 -> 2^24 + 4 (even) */
        {"16777217.000000001", 0x4B800001u}, /* just above the tie */
        {"10000000.5", 0x4B189680u},         /* tie between 10000000 and 10000001 -> even */
        {"10000001.5", 0x4B189682u},         /* -> 10000002 */
        {"3.4028235e38", 0x7F7FFFFFu},       /* FLT_MAX */
        {"1.17549435e-38", 0x00800000u},     /* FLT_MIN */
        {"-0", 0x80000000u},
        {"0e999999", 0x00000000u},
        {"0.1", 0x3DCCCCCDu},
        {".5", 0x3F000000u},
        {"5.", 0x40A00000u},
        {"+1E+0", 0x3F800000u},
        {"1.0000000000000000000", 0x3F800000u}, /* trailing zeros are not significant */
        {"000000000000000000000000001", 0x3F800000u},
    };
    for (size_t i = 0; i < sizeof k_half / sizeof k_half[0]; i++) {
        float f = 0.0f;
        int rc = fw_paramfile_parse_value(k_half[i].s, strlen(k_half[i].s), &f);
        if (rc != 0 || bits(f) != k_half[i].b) {
            fprintf(stderr, "'%s': rc %d bits %08x, expected %08x\n", k_half[i].s, rc, bits(f), k_half[i].b);
        }
        CHECK(rc == 0 && bits(f) == k_half[i].b);
    }
    static const char *const k_bad[] = {"",
                                        "-",
                                        ".",
                                        "e5",
                                        "1e",
                                        "1e+",
                                        "1.2.3",
                                        "0x10",
                                        "1,5",
                                        "--1",
                                        "1f",
                                        " 1",
                                        "12345678901234567891" /* 20 significant digits */};
    for (size_t i = 0; i < sizeof k_bad / sizeof k_bad[0]; i++) {
        float f;
        CHECK_EQ(fw_paramfile_parse_value(k_bad[i], strlen(k_bad[i]), &f), FW_PARAMFILE_E_VALUE);
    }
    static const char *const k_range[] = {"nan",  "NaN",   "-inf",          "Infinity", "3.4028236e38",
                                          "1e39", "1e-39", "1.1754942e-38", "-1e-45"};
    for (size_t i = 0; i < sizeof k_range / sizeof k_range[0]; i++) {
        float f;
        CHECK_EQ(fw_paramfile_parse_value(k_range[i], strlen(k_range[i]), &f), FW_PARAMFILE_E_NONFINITE);
    }
}

/* digits of the shortest %.*e that strtof reads back */
static int shortest_digits(float v)
{
    char t[64];
    for (int p = 1; p <= 9; p++) {
        snprintf(t, sizeof t, "%.*e", p - 1, (double)v);
        if (bits(strtof(t, NULL)) == bits(v)) {
            return p;
        }
    }
    return 99;
}

static int sig_digits(const char *s)
{
    int n = 0, started = 0, trail = 0;
    for (; *s != '\0' && *s != 'e'; s++) {
        if (*s >= '1' && *s <= '9') {
            started = 1;
        }
        if (started && *s >= '0' && *s <= '9') {
            n++;
            trail = *s == '0' ? trail + 1 : 0;
        }
    }
    return n - trail;
}

static void t_roundtrip(void)
{
    long n = 0, bad = 0, longer = 0;
    size_t maxlen = 0;
    /* a stride through all patterns, and the binade edges of every exponent
     * (where the rounding interval is asymmetric) */
    static uint32_t pat[70000];
    size_t np = 0;
    for (uint64_t b = 0x00800000u; b < 0x7F800000u; b += 65521u) {
        pat[np++] = (uint32_t)b;
    }
    for (uint32_t e = 1; e < 255; e++) {
        pat[np++] = e << 23;
        pat[np++] = (e << 23) | 1u;
        pat[np++] = (e << 23) | 0x7FFFFEu;
        pat[np++] = (e << 23) | 0x7FFFFFu;
    }
    for (size_t ip = 0; ip < np; ip++) {
        uint32_t b = pat[ip];
        for (int sgn = 0; sgn < 2; sgn++) {
            float v = from_bits(b | (sgn ? 0x80000000u : 0u));
            char buf[FW_PARAMFILE_VALUE_MAX];
            int len = fw_paramfile_format_value(buf, sizeof buf, v);
            float back = 0.0f;
            int rc = len > 0 ? fw_paramfile_parse_value(buf, (size_t)len, &back) : -99;
            n++;
            if (rc != 0 || bits(back) != bits(v) || (size_t)len != strlen(buf)) {
                if (bad++ < 5) {
                    fprintf(stderr, "%08x: '%s' rc %d back %08x\n", bits(v), buf, rc, bits(back));
                }
                continue;
            }
            if ((size_t)len > maxlen) {
                maxlen = (size_t)len;
            }
            if (sig_digits(buf) > shortest_digits(v) && longer++ < 5) {
                fprintf(stderr, "%08x: '%s' longer than strtof needs (%d digits)\n", bits(v), buf, shortest_digits(v));
            }
        }
    }
    printf("roundtrip: %ld floats written and read back, %ld wrong, %ld not shortest, longest %zu chars\n", n, bad,
           longer, maxlen);
    CHECK_EQ(bad, 0);
    CHECK_EQ(longer, 0);
    CHECK(maxlen < FW_PARAMFILE_VALUE_MAX);
    /* the notation */
    static const struct {
        float v;
        const char *s;
    } k_fmt[] = {{1.25e-3f, "1.25e-03"},
                 {1.0021f, "1.0021"},
                 {30000.0f, "30000"},
                 {0.044f, "0.044"},
                 {0.01f, "0.01"},
                 {9999999.0f, "9999999"},
                 {1e7f, "1e+07"},
                 {-0.0f, "-0"},
                 {0.0f, "0"},
                 {3.4028235e38f, "3.4028235e+38"},
                 {1.17549435e-38f, "1.1754944e-38"},
                 {123456792.0f, "1.2345679e+08"},
                 {0.1f, "0.1"},
                 {-2.5f, "-2.5"}};
    for (size_t i = 0; i < sizeof k_fmt / sizeof k_fmt[0]; i++) {
        char buf[FW_PARAMFILE_VALUE_MAX];
        fw_paramfile_format_value(buf, sizeof buf, k_fmt[i].v);
        if (strcmp(buf, k_fmt[i].s) != 0) {
            fprintf(stderr, "format %.9g: '%s', expected '%s'\n", (double)k_fmt[i].v, buf, k_fmt[i].s);
        }
        CHECK(strcmp(buf, k_fmt[i].s) == 0);
    }
    char buf[FW_PARAMFILE_VALUE_MAX];
    CHECK_EQ(fw_paramfile_format_value(buf, sizeof buf, NAN), -1);
    CHECK_EQ(fw_paramfile_format_value(buf, sizeof buf, INFINITY), -1);
    CHECK_EQ(fw_paramfile_format_value(buf, sizeof buf, 1e-40f), -1); /* subnormal: the parser refuses it */
    CHECK_EQ(fw_paramfile_format_value(buf, 3, 1.25e-3f), -1);        /* does not fit */
    CHECK(buf[0] == '\0');
}

typedef struct collect {
    int n;
    char name[64][FW_PARAMFILE_NAME_MAX];
    char unit[64][FW_PARAMFILE_UNIT_MAX];
    float v[64];
    uint32_t line[64];
    int refuse_at; /* entry index to refuse, -1 none */
} collect_t;

static int collect_bind(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    collect_t *c = ctx;
    if (c->n == c->refuse_at) {
        snprintf(why, n, "refused by the test");
        return FW_PARAMFILE_E_RANGE;
    }
    if (c->n < 64) {
        snprintf(c->name[c->n], sizeof c->name[0], "%s", e->name);
        snprintf(c->unit[c->n], sizeof c->unit[0], "%s", e->unit);
        c->v[c->n] = e->value;
        c->line[c->n] = e->line;
    }
    c->n++;
    return 0;
}

static fw_paramfile_t g_pf;

static void t_file(void)
{
    char text[8192];
    size_t len = 0;
    len += (size_t)snprintf(text + len, sizeof text - len, "# written by the test\n\n");
    len += (size_t)fw_paramfile_format_header(text + len, sizeof text - len);
    /* the cal.* rows of the firmware's table: 3 vectors and 2 matrices */
    const fw_param_info_t *rows[64];
    size_t n_cal = 0;
    for (size_t i = 0; i < fw_param_count() && n_cal < 64; i++) {
        if (strncmp(fw_param_at(i)->name, "cal.", 4) == 0) {
            rows[n_cal++] = fw_param_at(i);
        }
    }
    CHECK_EQ(n_cal, 3 * 3 + 2 * 9);
    float vals[64];
    for (size_t i = 0; i < n_cal; i++) {
        const fw_param_info_t *p = rows[i];
        vals[i] = from_bits((uint32_t)(rnd() & 0x3FFFFFFFu) | 0x30000000u) * (i % 2 ? -1.0f : 1.0f);
        int k = fw_paramfile_format_line(text + len, sizeof text - len, p->name, vals[i], p->unit);
        CHECK(k > 0);
        len += (size_t)k;
    }
    len += (size_t)snprintf(text + len, sizeof text - len,
                            "fusion.drift_tau_s_z = 250 s  # trailing comment\r\n"
                            "\t sys.rate_hz\t=\t500\tHz");
    collect_t c;
    memset(&c, 0, sizeof c);
    c.refuse_at = -1;
    int rc = fw_paramfile_parse(&g_pf, "t.params", text, len, collect_bind, &c);
    if (rc != 0) {
        fprintf(stderr, "%s\n", g_pf.err);
    }
    CHECK_EQ(rc, 0);
    CHECK_EQ(c.n, n_cal + 2);
    CHECK_EQ(g_pf.entries, n_cal + 2);
    CHECK_EQ(g_pf.version, 1);
    for (size_t i = 0; i < n_cal && (int)i < c.n; i++) {
        const fw_param_info_t *p = rows[i];
        CHECK(strcmp(c.name[i], p->name) == 0);
        CHECK(strcmp(c.unit[i], p->unit) == 0);
        CHECK_EQ(bits(c.v[i]), bits(vals[i]));
        CHECK_EQ(c.line[i], 4 + i);
    }
    CHECK(strcmp(c.name[n_cal], "fusion.drift_tau_s_z") == 0 && c.v[n_cal] == 250.0f &&
          strcmp(c.unit[n_cal], "s") == 0);
    CHECK(strcmp(c.name[n_cal + 1], "sys.rate_hz") == 0 && c.v[n_cal + 1] == 500.0f &&
          strcmp(c.unit[n_cal + 1], "Hz") == 0 && c.line[n_cal + 1] == 4 + n_cal + 1);
    /* header only: valid, no entries */
    CHECK_EQ(fw_paramfile_parse(&g_pf, "h", "upright-params 1", 16, collect_bind, &c), 0);
    CHECK_EQ(g_pf.entries, 0);
    /* writer refusals */
    char line[128];
    CHECK_EQ(fw_paramfile_format_line(line, sizeof line, "Cal.x", 1.0f, ""), -1);
    CHECK_EQ(fw_paramfile_format_line(line, sizeof line, "cal.x", 1.0f, "rad s"), -1);
    CHECK_EQ(fw_paramfile_format_line(line, sizeof line, "cal.x", NAN, "rad"), -1);
    CHECK_EQ(fw_paramfile_format_line(line, 12, "cal.x", 1.0f, "rad/s"), -1);
    CHECK(fw_paramfile_format_line(line, sizeof line, "cal.acc_m_00", 1.0021f, "") > 0 &&
          strcmp(line, "cal.acc_m_00 = 1.0021\n") == 0);
    CHECK(fw_paramfile_format_line(line, sizeof line, "fusion.drift_c1_x", 1.25e-3f, "rad/s") > 0 &&
          strcmp(line, "fusion.drift_c1_x = 1.25e-03 rad/s\n") == 0);
}

typedef struct ecase {
    const char *text;
    size_t len; /* 0: strlen */
    int code;
    uint32_t line;
    const char *words;
    int refuse_at;
} ecase_t;

static void t_errors(void)
{
    static char longline[400];
    memset(longline, 0, sizeof longline);
    strcpy(longline, "upright-params 1\ncal.gyr_bias_x = 1");
    size_t l0 = strlen(longline);
    memset(longline + l0, '0', 190);
    strcat(longline, " rad/s\n");
    static const ecase_t k[] = {
        {"", 0, FW_PARAMFILE_E_HEADER, 1, "no 'upright-params 1' header", -1},
        {"# only a comment\n\n", 0, FW_PARAMFILE_E_HEADER, 2, "no 'upright-params 1' header", -1},
        {"cal.gyr_bias_x = 1 rad/s\n", 0, FW_PARAMFILE_E_HEADER, 1, "expected the header", -1},
        {"upright-params 2\n", 0, FW_PARAMFILE_E_VERSION, 1, "format version '2' is not supported", -1},
        {"# c\nupright-params 10 # new\n", 0, FW_PARAMFILE_E_VERSION, 2, "version '10'", -1},
        {"upright-params\n", 0, FW_PARAMFILE_E_HEADER, 1, "malformed header", -1},
        {"upright-params one\n", 0, FW_PARAMFILE_E_HEADER, 1, "malformed header", -1},
        {"upright-params 1 x\n", 0, FW_PARAMFILE_E_HEADER, 1, "malformed header", -1},
        {"upright-params 1\nupright-params 1\n", 0, FW_PARAMFILE_E_HEADER, 2, "second header (the first is on line 1)",
         -1},
        {"upright-params 1\na.b = 1\na.c = 2\na.b = 3\n", 0, FW_PARAMFILE_E_DUPLICATE, 4,
         "duplicate parameter 'a.b' (first on line 2)", -1},
        {"upright-params 1\na.b = nan\n", 0, FW_PARAMFILE_E_NONFINITE, 2, "'nan' is not a finite number", -1},
        {"upright-params 1\na.b = -inf rad\n", 0, FW_PARAMFILE_E_NONFINITE, 2, "'-inf' is not a finite", -1},
        {"upright-params 1\na.b = 1e39\n", 0, FW_PARAMFILE_E_NONFINITE, 2, "'1e39'", -1},
        {"upright-params 1\na.b = 1e-40\n", 0, FW_PARAMFILE_E_NONFINITE, 2, "'1e-40'", -1},
        {"upright-params 1\na.b = 1.0x rad\n", 0, FW_PARAMFILE_E_VALUE, 2, "'1.0x' is not a number", -1},
        {"upright-params 1\na.b = 1,5\n", 0, FW_PARAMFILE_E_VALUE, 2, "'1,5' is not a number", -1},
        {"upright-params 1\na.b = 1.0rad/s\n", 0, FW_PARAMFILE_E_VALUE, 2, "'1.0rad/s' is not a number", -1},
        {"upright-params 1\na.b =\n", 0, FW_PARAMFILE_E_SYNTAX, 2, "missing value", -1},
        {"upright-params 1\na.b 1\n", 0, FW_PARAMFILE_E_SYNTAX, 2, "expected '=' after 'a.b'", -1},
        {"upright-params 1\n= 1\n", 0, FW_PARAMFILE_E_NAME, 2, "missing parameter name", -1},
        {"upright-params 1\nCal.X = 1\n", 0, FW_PARAMFILE_E_NAME, 2, "malformed parameter name 'Cal.X'", -1},
        {"upright-params 1\ncal = 1\n", 0, FW_PARAMFILE_E_NAME, 2, "malformed parameter name 'cal'", -1},
        {"upright-params 1\na.b.c = 1\n", 0, FW_PARAMFILE_E_NAME, 2, "malformed parameter name", -1},
        {"upright-params 1\n1a.b = 1\n", 0, FW_PARAMFILE_E_NAME, 2, "malformed parameter name", -1},
        {"upright-params 1\na. = 1\n", 0, FW_PARAMFILE_E_NAME, 2, "malformed parameter name", -1},
        {"upright-params 1\nabcdefghijabcdefghijabcdefghij.abcdefghijabcdefgh = 1\n", 0, FW_PARAMFILE_E_NAME, 2,
         "longer than 47 characters", -1},
        {"upright-params 1\na.b = 1 rad s\n", 0, FW_PARAMFILE_E_JUNK, 2, "unexpected 's' after the unit", -1},
        {"upright-params 1\na.b = 1 rad/s junk junk\n", 0, FW_PARAMFILE_E_JUNK, 2, "unexpected 'junk junk'", -1},
        {"upright-params 1\na.b = 1 = 2\n", 0, FW_PARAMFILE_E_UNIT, 2, "malformed unit '='", -1},
        {"upright-params 1\na.b = 1 \xc2\xb5T\n", 0, FW_PARAMFILE_E_UNIT, 2, "malformed unit '??T'", -1},
        {"upright-params 1\na.b = 1 abcdefghijabcdefghijabcdefghijab\n", 0, FW_PARAMFILE_E_UNIT, 2, "malformed unit",
         -1},
        {"upright-params 1\na.b = 1\0 rad\n", 26, FW_PARAMFILE_E_CHAR, 2, "NUL byte in column 8", -1},
        {"upright-params 1\n# a \0 in a comment\n", 36, FW_PARAMFILE_E_CHAR, 2, "NUL byte", -1},
        {"\0", 1, FW_PARAMFILE_E_CHAR, 1, "NUL byte in column 1", -1},
        {"upright-params 1\na.b = 1\rc.d = 2\n", 0, FW_PARAMFILE_E_CHAR, 2, "control character 0x0d in column 8", -1},
        {"upright-params 1\na.b = 1\x1b[0m\n", 0, FW_PARAMFILE_E_CHAR, 2, "control character 0x1b", -1},
        {longline, 0, FW_PARAMFILE_E_LONG, 2, "line longer than 200 bytes", -1},
        {"upright-params 1\na.b = 1\nc.d = 2 rad\n", 0, FW_PARAMFILE_E_RANGE, 3, "c.d: refused by the test", 1},
    };
    for (size_t i = 0; i < sizeof k / sizeof k[0]; i++) {
        collect_t c;
        memset(&c, 0, sizeof c);
        c.refuse_at = k[i].refuse_at;
        size_t len = k[i].len ? k[i].len : strlen(k[i].text);
        int rc = fw_paramfile_parse(&g_pf, "bad.params", k[i].text, len, collect_bind, &c);
        char prefix[64];
        snprintf(prefix, sizeof prefix, "bad.params:%u: ", (unsigned)k[i].line);
        int ok = rc == k[i].code && g_pf.code == rc && g_pf.err_line == k[i].line &&
                 strncmp(g_pf.err, prefix, strlen(prefix)) == 0 && strstr(g_pf.err, k[i].words) != NULL;
        if (!ok) {
            fprintf(stderr, "case %zu: rc %d (expected %d), message '%s', expected '%s...%s'\n", i, rc, k[i].code,
                    g_pf.err, prefix, k[i].words);
        }
        CHECK(ok);
    }
    /* more than FW_PARAMFILE_MAX_ENTRIES */
    static char many[16384];
    size_t len = (size_t)snprintf(many, sizeof many, "upright-params 1\n");
    for (int i = 0; i <= FW_PARAMFILE_MAX_ENTRIES; i++) {
        len += (size_t)snprintf(many + len, sizeof many - len, "m.p%d = %d\n", i, i);
    }
    collect_t c;
    memset(&c, 0, sizeof c);
    c.refuse_at = -1;
    CHECK_EQ(fw_paramfile_parse(&g_pf, "many", many, len, collect_bind, &c), FW_PARAMFILE_E_TOO_MANY);
    CHECK_EQ(g_pf.err_line, FW_PARAMFILE_MAX_ENTRIES + 2);
    CHECK_EQ(fw_paramfile_parse(&g_pf, "x", NULL, 5, collect_bind, &c), FW_PARAMFILE_E_ARGS);
    CHECK_EQ(fw_paramfile_parse(&g_pf, "x", "", 0, NULL, &c), FW_PARAMFILE_E_ARGS);
    printf("errors: %zu malformed files refused with FILE:LINE: and the reason\n", sizeof k / sizeof k[0] + 3);
}

static void t_units(void)
{
    char why[128];
    fw_paramfile_entry_t e = {"a.b", "rad/s", 1.0f, 3};
    CHECK_EQ(fw_paramfile_check_unit(&e, "rad/s", why, sizeof why), 0);
    CHECK_EQ(fw_paramfile_check_unit(&e, "rad", why, sizeof why), FW_PARAMFILE_E_UNIT_MISMATCH);
    CHECK(strcmp(why, "unit 'rad/s', expected 'rad'") == 0);
    CHECK_EQ(fw_paramfile_check_unit(&e, "", why, sizeof why), FW_PARAMFILE_E_UNIT_MISMATCH);
    CHECK(strstr(why, "dimensionless") != NULL);
    e.unit = "";
    CHECK_EQ(fw_paramfile_check_unit(&e, "", why, sizeof why), 0);
    CHECK_EQ(fw_paramfile_check_unit(&e, "uT", why, sizeof why), FW_PARAMFILE_E_UNIT_MISMATCH);
    CHECK(strcmp(why, "missing unit (expected 'uT')") == 0);
    e.unit = "1";
    CHECK_EQ(fw_paramfile_check_unit(&e, "", why, sizeof why), 0);
    e.unit = "RAD/S";
    CHECK_EQ(fw_paramfile_check_unit(&e, "rad/s", why, sizeof why), FW_PARAMFILE_E_UNIT_MISMATCH);
    CHECK_EQ(fw_paramfile_check_unit(&e, "rad/s", why, 4), FW_PARAMFILE_E_UNIT_MISMATCH);
    CHECK(strlen(why) == 3); /* truncated, terminated */
}

static void t_paramload(void)
{
    fusion_settings_t s, s0;
    fusion_settings_default(&s);
    s0 = s;
    fusion_cal_t cal, cal0;
    fusion_cal_default(&cal);
    cal0 = cal;
    static fw_config_t fw, fw0;
    fw_config_default(&fw);
    fw0 = fw;
    paramload_t pl = {&s, &cal, &fw, NULL, 0, 0};
    char err[512];
    const char *good = "upright-params 1\n"
                       "fusion.drift_c1_x = 1.25e-03 rad/s\n"
                       "fusion.drift_tau_s_z = 250 s\n"
                       "fusion.use_mag = 0\n"
                       "fusion.kf_decimation = 2 samples\n"
                       "fusion.gyr_noise = 0.004 rad/s/sqrt(Hz)\n"
                       "cal.acc_m_00 = 1.0021\n"
                       "cal.mag_hard_y = -12.5 uT\n"
                       "cal.gyr_bias_z = 0.002 rad/s\n"
                       "ctl.kp = 950 N*m/rad\n"
                       "sup.deadline_miss_max = 7 ticks\n";
    int rc = paramload_text(&pl, "good", good, strlen(good), err, sizeof err);
    if (rc != 0) {
        fprintf(stderr, "%s\n", err);
    }
    CHECK_EQ(rc, 0);
    CHECK(s.drift_c1[0] == 1.25e-3f && s.drift_c1[1] == s0.drift_c1[1] && s.drift_tau_s[2] == 250.0f);
    CHECK(s.use_mag == 0 && s.kf_decimation == 2 && s.gyr_noise == 0.004f);
    CHECK(cal.acc_m[0] == 1.0021f && cal.mag_hard[1] == -12.5f && cal.gyr_bias[2] == 0.002f);
    CHECK(fw.ctl.kp == 950.0f && fw.sup.deadline_miss_max == 7u);
    CHECK_EQ(pl.n_entries, 10);
    CHECK(pl.set == (PARAMLOAD_SET_FUSION | PARAMLOAD_SET_CAL | PARAMLOAD_SET_FW));
    CHECK(strcmp(paramload_unit("fusion.drift_c2_y"), "rad/s") == 0);
    CHECK(strcmp(paramload_unit("cal.mag_soft_12"), "") == 0);
    CHECK(strcmp(paramload_unit("ctl.kd"), "N*m*s/rad") == 0);
    CHECK(paramload_unit("fusion.drift_c1") == NULL && paramload_unit("cal.nothing") == NULL);

    /* every bad entry names its line, and nothing changes */
    fusion_settings_t s1 = s;
    fusion_cal_t cal1 = cal;
    static fw_config_t fw1;
    fw1 = fw;
    static const struct {
        const char *line;
        const char *words;
    } k_bad[] = {
        {"fusion.drift_c1_w = 1 rad/s", "unknown parameter"},
        {"fusion.drift_c1 = 1 rad/s", "unknown parameter"}, /* arrays only per axis */
        {"fusion.gyr_noise_x = 1 rad/s/sqrt(Hz)", "unknown parameter"},
        {"fusion.drift_c1_y = 1 deg/s", "unit 'deg/s', expected 'rad/s'"},
        {"fusion.drift_c1_y = 1", "missing unit (expected 'rad/s')"},
        {"fusion.drift_c1_y = 3 rad/s", "outside the accepted range -2 .. 2"},
        {"fusion.drift_tau_s_y = 0 s", "outside the accepted range 0.001 .. 1e+07"},
        {"fusion.use_mag = 2", "2 is outside the accepted range 0 .. 1"},
        {"fusion.kf_decimation = 1.5 samples", "must be a whole number (1 .. 16)"},
        {"fusion.kf_decimation = 17 samples", "17 is outside the accepted range 1 .. 16"},
        {"fusion.kf_decimation = 2", "missing unit (expected 'samples')"},
        {"fusion.rate_hz = 400 Hz", "not a parameter: the fusion runs at the firmware's sys.rate_hz"},
        {"fusion.use_mag = 1 rad", "dimensionless: no unit expected"},
        {"cal.acc_m_00 = 2.5", "outside the accepted range 0.5 .. 2"},
        {"cal.acc_m_01 = 0.3", "outside the accepted range -0.2 .. 0.2"},
        {"cal.mag_hard_x = 1 mT", "unit 'mT', expected 'uT'"},
        {"cal.acc_x = 1 m/s^2", "unknown parameter"},
        {"ctl.kp = -1 N*m/rad", "outside the accepted range 0 .. 10000"},
        {"ctl.kp = 1 N*m/deg", "unit 'N*m/deg'"},
        {"sup.deadline_miss_max = 2.5 ticks", "must be a whole number (1 .. 1000)"},
        {"ctl.nothing = 1", "unknown parameter"},
        {"motor.kp = 1", "unknown module 'motor'"},
    };
    for (size_t i = 0; i < sizeof k_bad / sizeof k_bad[0]; i++) {
        char text[512];
        int n = snprintf(text, sizeof text,
                         "upright-params 1\nfusion.drift_c2_x = 0.01 rad/s\ncal.gyr_bias_x = 0.01 rad/s\n%s\n",
                         k_bad[i].line);
        rc = paramload_text(&pl, "bad", text, (size_t)n, err, sizeof err);
        int ok = rc == -1 && strncmp(err, "bad:4: ", 7) == 0 && strstr(err, k_bad[i].words) != NULL;
        if (!ok) {
            fprintf(stderr, "'%s': rc %d '%s', expected 'bad:4: ...%s'\n", k_bad[i].line, rc, err, k_bad[i].words);
        }
        CHECK(ok);
    }
    /* unchanged by the bad files (each also set fusion.drift_c2_x and cal.gyr_bias_x first) */
    CHECK(memcmp(&s1, &s, sizeof s) == 0 && memcmp(&cal1, &cal, sizeof cal) == 0 && memcmp(&fw1, &fw, sizeof fw) == 0);
    CHECK(s.drift_c2[0] == s0.drift_c2[0] && cal.gyr_bias[0] == cal0.gyr_bias[0] && fw.ctl.kp != fw0.ctl.kp);

    /* the whole-file checks: the joint constraints and the calibration's determinants */
    const char *t5 = "upright-params 1\nctl.kp = 40 N*m/rad\n";
    CHECK_EQ(paramload_text(&pl, "t5", t5, strlen(t5), err, sizeof err), -1);
    CHECK(strstr(err, "t5: the configuration after this file fails UnstableGains") != NULL);
    const char *t6 = "upright-params 1\nfusion.init_time_s = 5 s\nfusion.init_timeout_s = 4 s\n";
    paramload_t p_fw = {&fw.fusion, NULL, &fw, NULL, 0, 0};
    CHECK_EQ(paramload_text(&p_fw, "t6", t6, strlen(t6), err, sizeof err), -1);
    CHECK(strstr(err, "fails Joint.fusion.init_before_timeout") != NULL);
    paramload_t pf_only = {&s, &cal, NULL, "no", 0, 0};
    CHECK_EQ(paramload_text(&pf_only, "t6", t6, strlen(t6), err, sizeof err), -1);
    CHECK(strstr(err, "t6: the fusion settings after this file fail a joint constraint") != NULL);
    const char *t7 = "upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\ncal.acc_m_22 = 0.6\n";
    CHECK_EQ(paramload_text(&pl, "t7", t7, strlen(t7), err, sizeof err), -1);
    CHECK(strstr(err, "t7: the cal.* calibration after this file fails Joint.cal.acc_m_conditioned: det acc_m") !=
          NULL);
    CHECK(memcmp(&s1, &s, sizeof s) == 0 && memcmp(&cal1, &cal, sizeof cal) == 0 && memcmp(&fw1, &fw, sizeof fw) == 0);

    /* a module without a target is refused with the tool's reason */
    paramload_t p2 = {&s, NULL, NULL, "not used by this tool", 0, 0};
    const char *t2 = "upright-params 1\ncal.gyr_bias_x = 0.01 rad/s\n";
    CHECK_EQ(paramload_text(&p2, "t2", t2, strlen(t2), err, sizeof err), -1);
    CHECK(strstr(err, "t2:2: cal.gyr_bias_x: cal.* parameters: not used by this tool") != NULL);
    /* fusion.rate_hz when the fusion lives in a fw_config_t: sys.rate_hz instead */
    paramload_t p3 = {&fw.fusion, NULL, &fw, NULL, 0, 0};
    const char *t3 = "upright-params 1\nfusion.rate_hz = 400 Hz\n";
    CHECK_EQ(paramload_text(&p3, "t3", t3, strlen(t3), err, sizeof err), -1);
    CHECK(strstr(err, "sys.rate_hz") != NULL);
    const char *t4 = "upright-params 1\nfusion.drift_c1_z = -0.5 rad/s\nsys.rate_hz = 400 Hz\n";
    CHECK_EQ(paramload_text(&p3, "t4", t4, strlen(t4), err, sizeof err), 0);
    CHECK(fw.fusion.drift_c1[2] == -0.5f && fw.rate_hz == 400.0f);

    /* files: missing, too large */
    char path[512];
    snprintf(path, sizeof path, "%s/does-not-exist.params", g_tmp);
    CHECK_EQ(paramload_file(&pl, path, err, sizeof err), -1);
    CHECK(strstr(err, "cannot open") != NULL);
    snprintf(path, sizeof path, "%s/big.params", g_tmp);
    FILE *fp = fopen(path, "w");
    CHECK(fp != NULL);
    if (fp != NULL) {
        fputs("upright-params 1\n", fp);
        for (int i = 0; i < 7000; i++) {
            fputs("# padding padding\n", fp);
        }
        fclose(fp);
        CHECK_EQ(paramload_file(&pl, path, err, sizeof err), -1);
        CHECK(strstr(err, "larger than 65536 bytes") != NULL);
    }
}

int main(int argc, char **argv)
{
    static const struct tcase cases[] = {{"values", t_values}, {"roundtrip", t_roundtrip}, {"file", t_file},
                                         {"errors", t_errors}, {"units", t_units},         {"paramload", t_paramload}};
    if (argc > 2) {
        g_tmp = argv[2];
    }
    return tcase_main(cases, sizeof cases / sizeof cases[0], argc, argv);
}
