/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_paramfile — libFuzzer target: the parameter file (fw_paramfile.h:
 * parser, number conversion, writer) and its binding to the firmware
 * configuration (store_params.h, what upright-store, upright-linux
 * --params and canmon --upload read).
 *
 * Input: byte 0 says how to read the rest:
 *   bit 0      unused (was store_params' table_only; every name is a table row now);
 *   bit 1      the rest is one VALUE (fw_paramfile_parse_value), not a file;
 *   bit 2      with bit 1: the rest's first 4 bytes are a float's raw bits
 *              for the writer (fw_paramfile_format_value).
 * Invariants (abort on failure):
 *   file     the parse's code is OK or a documented error; an error's
 *            message names the file ("f.params:"), NUL-terminated in its
 *            buffer; every entry the bind callback sees has a well-formed
 *            name and unit, a value that is 0 or a normal float and a line
 *            number after the previous entry's; no name twice; on success
 *            p.entries is the number of entries, and the entries formatted
 *            back (fw_paramfile_format_header/_line) parse to the same
 *            names, units and value bits (the writer's round trip);
 *   binding  store_params_text over the defaults (every name a table row,
 *            cal.* included): on success the set
 *            passes fw_config_check and fusion_cal_check (the schema) and
 *            every table entry reads back from the configuration with its
 *            bits (an integer row: its number, so -0 is 0); the set encoded as a store block (fw_store_encode)
 *            decodes to the same values; on failure the configuration is
 *            byte for byte unchanged and the message names the file;
 *   value    an accepted VALUE has the bits glibc's strtof (correctly
 *            rounded, ties to even) gives for the same text, and is 0 or
 *            normal; the writer gives a text of at most
 *            FW_PARAMFILE_VALUE_MAX - 1 characters for every finite 0 or
 *            normal float, which parses back to its bits (strtof agrees),
 *            and refuses NaN, inf and subnormals.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fusion_cal.h"
#include "fuzz_check.h"
#include "fuzz_param.h"
#include "fw_app.h"
#include "fw_paramfile.h"
#include "fw_params.h"
#include "fw_store.h"
#include "store_params.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_TEXT 8192u

typedef struct {
    uint32_t n;
    uint32_t last_line;
    char name[FW_PARAMFILE_MAX_ENTRIES][FW_PARAMFILE_NAME_MAX];
    char unit[FW_PARAMFILE_MAX_ENTRIES][FW_PARAMFILE_UNIT_MAX];
    uint32_t bits[FW_PARAMFILE_MAX_ENTRIES];
} collect_t;

static collect_t g_a, g_b;
static fw_paramfile_t g_pf;
static store_params_t g_sp;
static fw_config_t g_def, g_c, g_d;
static char g_text[MAX_TEXT + 1], g_out[FW_PARAMFILE_MAX_ENTRIES * 128 + 64];
static uint8_t g_blk[FW_STORE_MAX_BYTES];
static int g_ready;

static uint32_t f2u(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static int zero_or_normal(float v)
{
    return v == 0.0f || isnormal(v);
}

/* Records every entry; checks what the parser promises its consumer. Names
 * starting "x." are refused, so the consumer-refusal path is fuzzed too. */
static int collect_bind(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t wl)
{
    collect_t *c = ctx;
    FUZZ_CHECK(e->name && e->unit && fw_paramfile_name_ok(e->name) && fw_paramfile_unit_ok(e->unit));
    FUZZ_CHECK(strlen(e->name) < FW_PARAMFILE_NAME_MAX && strlen(e->unit) < FW_PARAMFILE_UNIT_MAX);
    FUZZ_CHECK(isfinite(e->value) && zero_or_normal(e->value));
    FUZZ_CHECK(e->line > c->last_line);
    for (uint32_t i = 0; i < c->n; i++) {
        FUZZ_CHECK(strcmp(c->name[i], e->name) != 0); /* a duplicate is an error, never bound */
    }
    FUZZ_CHECK(c->n < FW_PARAMFILE_MAX_ENTRIES);
    c->last_line = e->line;
    if (strncmp(e->name, "x.", 2) == 0) {
        snprintf(why, wl, "refused by the harness");
        return FW_PARAMFILE_E_UNKNOWN;
    }
    strcpy(c->name[c->n], e->name);
    strcpy(c->unit[c->n], e->unit);
    c->bits[c->n] = f2u(e->value);
    c->n++;
    return 0;
}

static int known_code(int rc)
{
    return (rc <= FW_PARAMFILE_OK && rc >= FW_PARAMFILE_E_ARGS) ||
           (rc <= FW_PARAMFILE_E_UNKNOWN && rc >= FW_PARAMFILE_E_BIND);
}

static int parse(collect_t *c, const char *text, size_t len)
{
    memset(c, 0, sizeof *c);
    int rc = fw_paramfile_parse(&g_pf, "f.params", text, len, collect_bind, c);
    FUZZ_CHECK(rc == g_pf.code && known_code(rc));
    FUZZ_CHECK(memchr(g_pf.err, '\0', sizeof g_pf.err) != NULL);
    if (rc == FW_PARAMFILE_OK) {
        FUZZ_CHECK(g_pf.err[0] == '\0' && g_pf.entries == c->n);
    } else {
        FUZZ_CHECK(strncmp(g_pf.err, "f.params:", 9) == 0);
    }
    return rc;
}

/* The parsed entries written back by the writer and parsed again. */
static void round_trip(void)
{
    size_t o = 0;
    int w = fw_paramfile_format_header(g_out, sizeof g_out);
    FUZZ_CHECK(w > 0);
    o += (size_t)w;
    for (uint32_t i = 0; i < g_a.n; i++) {
        float v;
        memcpy(&v, &g_a.bits[i], sizeof v);
        w = fw_paramfile_format_line(g_out + o, sizeof g_out - o, g_a.name[i], v, g_a.unit[i]);
        FUZZ_CHECK(w > 0 && (size_t)w <= FW_PARAMFILE_LINE_MAX + 1u);
        o += (size_t)w;
    }
    FUZZ_CHECK(parse(&g_b, g_out, o) == FW_PARAMFILE_OK);
    FUZZ_CHECK(g_b.n == g_a.n);
    for (uint32_t i = 0; i < g_a.n; i++) {
        FUZZ_CHECK(strcmp(g_a.name[i], g_b.name[i]) == 0 && strcmp(g_a.unit[i], g_b.unit[i]) == 0);
        FUZZ_CHECK(g_a.bits[i] == g_b.bits[i]);
    }
}

/* The file bound to the configuration over the defaults. */
static void binding(const char *text, size_t len)
{
    char err[512];
    memcpy(&g_c, &g_def, sizeof g_c);
    memset(&g_sp, 0, sizeof g_sp);
    int rc = store_params_text(&g_sp, "f.params", text, len, &g_c, err, sizeof err);
    if (rc != 0) {
        FUZZ_CHECK(rc == -1 && strncmp(err, "f.params:", 9) == 0);
        FUZZ_CHECK(memcmp(&g_c, &g_def, sizeof g_c) == 0);
        return;
    }
    FUZZ_CHECK(fw_config_check(&g_c) == FW_PARAM_OK && fusion_cal_check(&g_c.cal) == FUSION_OK);
    FUZZ_CHECK(g_sp.n_table == g_sp.n); /* every name the binding takes is a table row */
    for (size_t i = 0; i < g_sp.n_table; i++) {
        const fw_param_info_t *p = fw_param_find(g_sp.id[i]);
        FUZZ_CHECK(p != NULL);
        FUZZ_CHECK(fuzz_param_reads_back(p, fw_config_param_get(&g_c, p), f2u(g_sp.value[i])));
    }
    /* the same set through the store's block */
    size_t bl = fw_store_encode(&g_c, 7u, g_blk, sizeof g_blk);
    FUZZ_CHECK(bl > 0);
    memcpy(&g_d, &g_def, sizeof g_d);
    uint32_t seq = 0, ent = 0;
    FUZZ_CHECK(fw_store_decode(g_blk, bl, &g_d, &seq, &ent) == FW_STORE_COPY_VALID);
    FUZZ_CHECK(seq == 7u && ent == fw_param_count());
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        FUZZ_CHECK(f2u(fw_config_param_get(&g_d, p)) == f2u(fw_config_param_get(&g_c, p)));
    }
}

static float strtof_all(const char *s, int *whole)
{
    char *end;
    float v = strtof(s, &end);
    *whole = *end == '\0' && end != s;
    return v;
}

static void value(const uint8_t *d, size_t n, int raw)
{
    char s[64], t[FW_PARAMFILE_VALUE_MAX + 8];
    if (raw) {
        if (n < 4) {
            return;
        }
        float v;
        memcpy(&v, d, sizeof v);
        int w = fw_paramfile_format_value(t, sizeof t, v);
        if (!isfinite(v) || !zero_or_normal(v)) {
            FUZZ_CHECK(w == -1);
            return;
        }
        FUZZ_CHECK(w > 0 && w <= FW_PARAMFILE_VALUE_MAX - 1 && strlen(t) == (size_t)w);
        float back = 0.0f;
        FUZZ_CHECK(fw_paramfile_parse_value(t, (size_t)w, &back) == 0 && f2u(back) == f2u(v));
        int whole;
        FUZZ_CHECK(f2u(strtof_all(t, &whole)) == f2u(v) && whole);
        /* the buffer that is one too short is refused, never overrun */
        FUZZ_CHECK(fw_paramfile_format_value(t, (size_t)w, v) == -1 && t[0] == '\0');
        return;
    }
    if (n >= sizeof s || memchr(d, '\0', n)) {
        return;
    }
    memcpy(s, d, n);
    s[n] = '\0';
    float v = 0.0f;
    int rc = fw_paramfile_parse_value(s, n, &v);
    FUZZ_CHECK(rc == 0 || rc == FW_PARAMFILE_E_VALUE || rc == FW_PARAMFILE_E_NONFINITE);
    if (rc == 0) {
        FUZZ_CHECK(isfinite(v) && zero_or_normal(v));
        int whole;
        float ref = strtof_all(s, &whole);
        FUZZ_CHECK(whole && f2u(ref) == f2u(v));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        fw_config_default(&g_def);
        g_ready = 1;
    }
    if (size < 1 || size > MAX_TEXT + 1u) {
        return 0;
    }
    uint8_t mode = data[0];
    const uint8_t *d = data + 1;
    size_t n = size - 1;
    if (mode & 2u) {
        value(d, n, (mode & 4u) != 0);
        return 0;
    }
    memcpy(g_text, d, n);
    g_text[n] = '\0';
    if (parse(&g_a, g_text, n) == FW_PARAMFILE_OK) {
        round_trip();
    }
    binding(g_text, n);
    return 0;
}
