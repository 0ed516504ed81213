/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_paramfile.c — the parameter file parser and writer (fw_paramfile.h).
 *
 * Number conversion. A decimal M * 10^E (M < 10^19) is compared exactly
 * with a candidate float m * 2^e as integers: with L = M * 5^max(E,0) and
 * R = m * 5^max(-E,0), M * 10^E <> m * 2^e  <=>  L * 2^(E-e) <> R (the side
 * with the negative power of two is shifted instead). E is limited to
 * [-56, 38] by the range check and e to [-149, 104], so both sides stay
 * below 2^342: a fixed 384-bit integer suffices. A binary search over the
 * float bit patterns (monotonic for positive values) finds the largest
 * float <= the decimal; the comparison with the midpoint to the next one
 * rounds to nearest, ties to even. The writer prints the exact decimal
 * expansion of m * 2^e (integer arithmetic again), rounds it to 1, 2, ...
 * 9 significant digits and keeps the first that the parser maps back to
 * the same bits (9 always does).
 */
#include "fw_paramfile.h"

#include <string.h>

/* ---- 384-bit unsigned integers ---------------------------------------- */

#define BN_WORDS 12

typedef struct bn {
    uint32_t w[BN_WORDS]; /* little-endian words */
} bn_t;

static void bn_set(bn_t *a, uint64_t v)
{
    memset(a, 0, sizeof *a);
    a->w[0] = (uint32_t)v;
    a->w[1] = (uint32_t)(v >> 32);
}

/* a *= m; 1 on overflow (cannot happen within the documented bounds). */
static int bn_mul(bn_t *a, uint32_t m)
{
    uint64_t carry = 0;
    for (int i = 0; i < BN_WORDS; i++) {
        uint64_t t = (uint64_t)a->w[i] * m + carry;
        a->w[i] = (uint32_t)t;
        carry = t >> 32;
    }
    return carry != 0;
}

/* a <<= k; 1 on overflow. */
static int bn_shl(bn_t *a, unsigned k)
{
    unsigned words = k / 32u, bits = k % 32u;
    if (k >= 32u * BN_WORDS) {
        for (int i = 0; i < BN_WORDS; i++) {
            if (a->w[i] != 0u) {
                return 1;
            }
        }
        return 0;
    }
    for (unsigned i = BN_WORDS - words; i < BN_WORDS; i++) {
        if (a->w[i] != 0u) {
            return 1;
        }
    }
    if (bits != 0u && (a->w[BN_WORDS - 1u - words] >> (32u - bits)) != 0u) {
        return 1;
    }
    for (int i = BN_WORDS - 1; i >= 0; i--) {
        int src = i - (int)words;
        uint32_t hi = src >= 0 ? a->w[src] : 0u;
        uint32_t lo = src >= 1 ? a->w[src - 1] : 0u;
        a->w[i] = bits != 0u ? (hi << bits) | (lo >> (32u - bits)) : hi;
    }
    return 0;
}

static int bn_cmp(const bn_t *a, const bn_t *b)
{
    for (int i = BN_WORDS - 1; i >= 0; i--) {
        if (a->w[i] != b->w[i]) {
            return a->w[i] > b->w[i] ? 1 : -1;
        }
    }
    return 0;
}

/* a += b; 1 on overflow. */
static int bn_add(bn_t *a, const bn_t *b)
{
    uint64_t carry = 0;
    for (int i = 0; i < BN_WORDS; i++) {
        uint64_t t = (uint64_t)a->w[i] + b->w[i] + carry;
        a->w[i] = (uint32_t)t;
        carry = t >> 32;
    }
    return carry != 0;
}

/* a *= m (64-bit); 1 on overflow. */
static int bn_mul64(bn_t *a, uint64_t m)
{
    bn_t hi = *a;
    int ov = bn_mul(a, (uint32_t)m);
    ov |= bn_mul(&hi, (uint32_t)(m >> 32));
    ov |= bn_shl(&hi, 32u);
    ov |= bn_add(a, &hi);
    return ov;
}

static int bn_zero(const bn_t *a)
{
    for (int i = 0; i < BN_WORDS; i++) {
        if (a->w[i] != 0u) {
            return 0;
        }
    }
    return 1;
}

/* a /= d, returns the remainder. */
static uint32_t bn_divmod(bn_t *a, uint32_t d)
{
    uint64_t r = 0;
    for (int i = BN_WORDS - 1; i >= 0; i--) {
        uint64_t cur = (r << 32) | a->w[i];
        a->w[i] = (uint32_t)(cur / d);
        r = cur % d;
    }
    return (uint32_t)r;
}

/* a = 5^k (k <= 160 fits). */
static int bn_pow5(bn_t *a, int k)
{
    bn_set(a, 1u);
    for (; k >= 13; k -= 13) {
        if (bn_mul(a, 1220703125u)) { /* 5^13 */
            return 1;
        }
    }
    uint32_t r = 1u;
    for (; k > 0; k--) {
        r *= 5u;
    }
    return bn_mul(a, r);
}

/* ---- decimal -> binary32 --------------------------------------------- */

typedef struct dec {
    int neg;
    uint64_t m; /* significant digits */
    int e10;    /* value = m * 10^e10 */
} dec_t;

#define DEC_MAX_DIGITS 19

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

static char lower(char c)
{
    return (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c;
}

static int word_is(const char *s, size_t n, const char *w)
{
    size_t k = strlen(w);
    if (n != k) {
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        if (lower(s[i]) != w[i]) {
            return 0;
        }
    }
    return 1;
}

/* The digits of a decimal from s[*i] (with at most one '.'): into d->m
 * (at most DEC_MAX_DIGITS significant digits) and *e10 (the power of ten
 * of its last digit); *i after them. */
static int dec_mantissa(const char *s, size_t n, size_t *i, dec_t *d, long *e10)
{
    int ndig = 0, nsig = 0, frac = 0;
    long pending = 0; /* zeros after the last non-zero significant digit */
    for (; *i < n; (*i)++) {
        char c = s[*i];
        if (c == '.' && !frac) {
            frac = 1;
            continue;
        }
        if (!is_digit(c)) {
            break;
        }
        ndig++;
        if (frac) {
            (*e10)--;
        }
        if (c == '0') {
            if (nsig > 0) {
                pending++;
            }
            continue;
        }
        if (nsig + pending + 1 > DEC_MAX_DIGITS) {
            return FW_PARAMFILE_E_VALUE;
        }
        for (; pending > 0; pending--) {
            d->m *= 10u;
            nsig++;
        }
        d->m = d->m * 10u + (uint64_t)(c - '0');
        nsig++;
    }
    *e10 += pending;
    return ndig == 0 ? FW_PARAMFILE_E_VALUE : FW_PARAMFILE_OK;
}

/* An exponent part "e[+-]digits" at s[*i], if any, added to *e10 (its
 * magnitude saturating at 100000); *i after it. */
static int dec_exponent(const char *s, size_t n, size_t *i, long *e10)
{
    if (*i >= n || (s[*i] != 'e' && s[*i] != 'E')) {
        return FW_PARAMFILE_OK;
    }
    (*i)++;
    int eneg = 0;
    if (*i < n && (s[*i] == '+' || s[*i] == '-')) {
        eneg = s[*i] == '-';
        (*i)++;
    }
    if (*i >= n || !is_digit(s[*i])) {
        return FW_PARAMFILE_E_VALUE;
    }
    long x = 0;
    for (; *i < n && is_digit(s[*i]); (*i)++) {
        if (x < 100000) {
            x = x * 10 + (s[*i] - '0');
        }
    }
    *e10 += eneg ? -x : x;
    return FW_PARAMFILE_OK;
}

/* Syntax of a decimal number: the whole of s[0..n). */
static int dec_scan(const char *s, size_t n, dec_t *d)
{
    size_t i = 0;
    d->neg = 0;
    d->m = 0;
    d->e10 = 0;
    if (i < n && (s[i] == '+' || s[i] == '-')) {
        d->neg = s[i] == '-';
        i++;
    }
    if (word_is(s + i, n - i, "nan") || word_is(s + i, n - i, "inf") || word_is(s + i, n - i, "infinity")) {
        return FW_PARAMFILE_E_NONFINITE;
    }
    long e10 = 0;
    int r = dec_mantissa(s, n, &i, d, &e10);
    if (r == FW_PARAMFILE_OK) {
        r = dec_exponent(s, n, &i, &e10);
    }
    if (r != FW_PARAMFILE_OK || i != n) {
        return FW_PARAMFILE_E_VALUE;
    }
    if (e10 > 200000) {
        e10 = 200000;
    } else if (e10 < -200000) {
        e10 = -200000;
    }
    d->e10 = (int)e10;
    return FW_PARAMFILE_OK;
}

/* The comparison context of one decimal: L = M * 5^max(E,0), P5 = 5^max(-E,0). */
typedef struct cmpctx {
    bn_t L, P5;
    int E;
} cmpctx_t;

/* sign(M * 10^E - mm * 2^e) */
static int dec_cmp(const cmpctx_t *c, uint32_t mm, int e)
{
    bn_t L = c->L, R = c->P5;
    (void)bn_mul(&R, mm);
    int k = c->E - e;
    if (k >= 0) {
        (void)bn_shl(&L, (unsigned)k);
    } else {
        (void)bn_shl(&R, (unsigned)-k);
    }
    return bn_cmp(&L, &R);
}

static void f32_decode(uint32_t p, uint32_t *mm, int *e)
{
    uint32_t ex = p >> 23, fr = p & 0x7FFFFFu;
    if (ex == 0u) {
        *mm = fr;
        *e = -149;
    } else {
        *mm = fr | 0x800000u;
        *e = (int)ex - 150;
    }
}

/* Bits of the binary32 nearest to d (ties to even), or an error when the
 * result is not 0 or a normal float. */
static int dec_to_bits(const dec_t *d, uint32_t *bits)
{
    uint32_t sign = d->neg ? 0x80000000u : 0u;
    if (d->m == 0u) {
        *bits = sign;
        return FW_PARAMFILE_OK;
    }
    int nd = 0;
    for (uint64_t t = d->m; t != 0u; t /= 10u) {
        nd++;
    }
    int mag = nd - 1 + d->e10; /* decimal exponent of the leading digit */
    if (mag > 38 || mag < -38) {
        return FW_PARAMFILE_E_NONFINITE;
    }
    cmpctx_t c;
    c.E = d->e10;
    if (c.E > 0) {
        (void)bn_pow5(&c.L, c.E);
        (void)bn_mul64(&c.L, d->m);
    } else {
        bn_set(&c.L, d->m);
    }
    (void)bn_pow5(&c.P5, c.E < 0 ? -c.E : 0);

    /* largest pattern lo in [0, 0x7F7FFFFF] with float(lo) <= value */
    uint32_t lo = 0u, hi = 0x7F800000u;
    while (hi - lo > 1u) {
        uint32_t mid = lo + (hi - lo) / 2u;
        uint32_t mm;
        int e;
        f32_decode(mid, &mm, &e);
        if (dec_cmp(&c, mm, e) >= 0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    uint32_t mm;
    int e;
    f32_decode(lo, &mm, &e);
    /* midpoint to the next pattern: (2 mm + 1) * 2^(e - 1); for the last
     * finite pattern the next is 2^128, and the same formula holds */
    int cm = dec_cmp(&c, 2u * mm + 1u, e - 1);
    uint32_t r = cm > 0 ? lo + 1u : cm < 0 ? lo : ((lo & 1u) ? lo + 1u : lo);
    if (r >= 0x7F800000u || (r >> 23) == 0u) {
        return FW_PARAMFILE_E_NONFINITE; /* overflow, or below the normal range */
    }
    *bits = r | sign;
    return FW_PARAMFILE_OK;
}

static float bits_to_f32(uint32_t b)
{
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static uint32_t f32_to_bits(float f)
{
    uint32_t b;
    memcpy(&b, &f, sizeof b);
    return b;
}

int fw_paramfile_parse_value(const char *s, size_t len, float *out)
{
    dec_t d;
    uint32_t b;
    if (s == NULL || out == NULL) {
        return FW_PARAMFILE_E_ARGS;
    }
    int rc = dec_scan(s, len, &d);
    if (rc == FW_PARAMFILE_OK) {
        rc = dec_to_bits(&d, &b);
    }
    if (rc == FW_PARAMFILE_OK) {
        *out = bits_to_f32(b);
    }
    return rc;
}

/* ---- binary32 -> shortest decimal ------------------------------------ */

/* Exact decimal digits of a positive finite float: digits[0..*nd) with
 * value = 0.d1d2... * 10^(*x10 + 1) (x10: exponent of the first digit). */
static void f32_digits(uint32_t bits, char *digits, int *nd, int *x10)
{
    uint32_t mm;
    int e;
    f32_decode(bits & 0x7FFFFFFFu, &mm, &e);
    bn_t n;
    int dexp = 0;
    if (e >= 0) {
        bn_set(&n, mm);
        (void)bn_shl(&n, (unsigned)e);
    } else {
        (void)bn_pow5(&n, -e);
        (void)bn_mul(&n, mm);
        dexp = e;
    }
    /* digits, least significant first, in chunks of 9 */
    char rev[128];
    int k = 0;
    while (!bn_zero(&n) && k < 118) {
        uint32_t r = bn_divmod(&n, 1000000000u);
        for (int i = 0; i < 9; i++) {
            rev[k++] = (char)('0' + r % 10u);
            r /= 10u;
        }
    }
    while (k > 1 && rev[k - 1] == '0') {
        k--;
    }
    int lead_trim = 0; /* trailing zeros (least significant) */
    while (lead_trim < k - 1 && rev[lead_trim] == '0') {
        lead_trim++;
    }
    int count = k - lead_trim;
    for (int i = 0; i < count; i++) {
        digits[i] = rev[k - 1 - i];
    }
    *nd = count;
    *x10 = k - 1 + dexp;
}

/* The first p digits of the exact digit string dig[0..nd) rounded half
 * to even, into cand[0..p); *cx: the exponent of its first digit (one more
 * when 99.. rounds to 100..). */
static void round_digits(const char *dig, int nd, int p, char *cand, int *cx)
{
    int q = p < nd ? p : nd;
    memcpy(cand, dig, (size_t)q);
    for (int i = q; i < p; i++) {
        cand[i] = '0';
    }
    if (p >= nd) {
        return;
    }
    int up = 0;
    if (dig[p] > '5') {
        up = 1;
    } else if (dig[p] == '5') {
        int rest = 0;
        for (int i = p + 1; i < nd; i++) {
            rest |= dig[i] != '0';
        }
        up = rest || ((cand[p - 1] - '0') & 1);
    }
    if (up) {
        int i = p - 1;
        while (i >= 0 && cand[i] == '9') {
            cand[i--] = '0';
        }
        if (i >= 0) {
            cand[i]++;
        } else {
            cand[0] = '1'; /* 99.. -> 100.. : one more decimal place */
            (*cx)++;
        }
    }
}

/* The shortest digit string (1 to 9 digits) that reads back (dec_to_bits)
 * as the positive normal float of bits: best[0..*bp) without trailing
 * zeros, *bx the exponent of its first digit. -1 when there is none (not
 * reached for normal floats). */
static int shortest_digits(uint32_t bits, char *best, int *bp, int *bx)
{
    char dig[128];
    int nd, x10;
    f32_digits(bits, dig, &nd, &x10);
    for (int p = 1; p <= 9; p++) {
        int cx = x10;
        round_digits(dig, nd, p, best, &cx);
        dec_t d;
        d.neg = 0;
        d.m = 0;
        for (int i = 0; i < p; i++) {
            d.m = d.m * 10u + (uint64_t)(best[i] - '0');
        }
        d.e10 = cx - (p - 1);
        uint32_t back;
        if (dec_to_bits(&d, &back) == FW_PARAMFILE_OK && back == (bits & 0x7FFFFFFFu)) {
            *bp = p;
            *bx = cx;
            while (*bp > 1 && best[*bp - 1] == '0') {
                (*bp)--;
            }
            return 0;
        }
    }
    return -1;
}

/* best[0..bp) with first-digit exponent bx as text into out: positional
 * for 1e-2 <= |v| < 1e7 ("0.0125", "1250000", "2.5"), else with an
 * exponent ("1.25e-05", "3e+07"). Returns the length. */
static size_t put_digits(char *out, const char *best, int bp, int bx)
{
    size_t len = 0;
    if (bx >= -2 && bx < 7) {
        if (bx < 0) {
            out[len++] = '0';
            out[len++] = '.';
            for (int i = 0; i < -bx - 1; i++) {
                out[len++] = '0';
            }
            for (int i = 0; i < bp; i++) {
                out[len++] = best[i];
            }
            return len;
        }
        for (int i = 0; i <= bx; i++) {
            out[len++] = i < bp ? best[i] : '0';
        }
        if (bp > bx + 1) {
            out[len++] = '.';
            for (int i = bx + 1; i < bp; i++) {
                out[len++] = best[i];
            }
        }
        return len;
    }
    out[len++] = best[0];
    if (bp > 1) {
        out[len++] = '.';
        for (int i = 1; i < bp; i++) {
            out[len++] = best[i];
        }
    }
    out[len++] = 'e';
    out[len++] = bx < 0 ? '-' : '+';
    int ax = bx < 0 ? -bx : bx;
    out[len++] = (char)('0' + ax / 10);
    out[len++] = (char)('0' + ax % 10);
    return len;
}

int fw_paramfile_format_value(char *buf, size_t n, float v)
{
    if (buf == NULL || n == 0u) {
        return -1;
    }
    buf[0] = '\0';
    uint32_t bits = f32_to_bits(v);
    uint32_t ex = (bits >> 23) & 0xFFu;
    char out[FW_PARAMFILE_VALUE_MAX];
    size_t len = 0;
    if (bits & 0x80000000u) {
        out[len++] = '-';
    }
    if ((bits & 0x7FFFFFFFu) == 0u) {
        out[len++] = '0';
    } else {
        if (ex == 0xFFu || ex == 0u) {
            return -1; /* nan, inf, subnormal: the parser refuses them */
        }
        char best[10];
        int bp = 0, bx = 0;
        if (shortest_digits(bits, best, &bp, &bx) != 0) {
            return -1;
        }
        len += put_digits(out + len, best, bp, bx);
    }
    if (len + 1u > n) {
        return -1;
    }
    memcpy(buf, out, len);
    buf[len] = '\0';
    return (int)len;
}

/* ---- names and units -------------------------------------------------- */

static int name_ok_n(const char *s, size_t n)
{
    if (n == 0u || n >= FW_PARAMFILE_NAME_MAX || !(s[0] >= 'a' && s[0] <= 'z')) {
        return 0;
    }
    size_t dots = 0, dot_at = 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (c == '.') {
            dots++;
            dot_at = i;
        } else if (!((c >= 'a' && c <= 'z') || is_digit(c) || c == '_')) {
            return 0;
        }
    }
    return dots == 1u && dot_at + 1u < n;
}

static int unit_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c) || c == '_' || c == '/' || c == '*' ||
           c == '^' || c == '(' || c == ')' || c == '.' || c == '%' || c == '+' || c == '-';
}

static int unit_ok_n(const char *s, size_t n)
{
    if (n >= FW_PARAMFILE_UNIT_MAX) {
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        if (!unit_char(s[i])) {
            return 0;
        }
    }
    return 1;
}

int fw_paramfile_name_ok(const char *name)
{
    return name != NULL && name_ok_n(name, strlen(name));
}

int fw_paramfile_unit_ok(const char *unit)
{
    return unit != NULL && unit_ok_n(unit, strlen(unit));
}

/* ---- messages (no stdio) ---------------------------------------------- */

typedef struct msg {
    char *b;
    size_t n, len;
} msg_t;

static void m_char(msg_t *m, char c)
{
    if (m->len + 1u < m->n) {
        m->b[m->len++] = c;
        m->b[m->len] = '\0';
    }
}

static void m_str(msg_t *m, const char *s)
{
    for (; *s != '\0'; s++) {
        m_char(m, *s);
    }
}

/* 'text' quoted, at most 40 bytes, non-printable bytes as '?' */
static void m_quote(msg_t *m, const char *s, size_t n)
{
    m_char(m, '\'');
    for (size_t i = 0; i < n && i < 40u; i++) {
        unsigned char c = (unsigned char)s[i];
        m_char(m, (c >= 0x20u && c < 0x7Fu) ? (char)c : '?');
    }
    if (n > 40u) {
        m_str(m, "...");
    }
    m_char(m, '\'');
}

static void m_u32(msg_t *m, uint32_t v)
{
    char t[10];
    int k = 0;
    do {
        t[k++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u);
    while (k > 0) {
        m_char(m, t[--k]);
    }
}

static void m_hex8(msg_t *m, unsigned v)
{
    static const char hx[] = "0123456789abcdef";
    m_str(m, "0x");
    m_char(m, hx[(v >> 4) & 15u]);
    m_char(m, hx[v & 15u]);
}

/* ---- the parser ------------------------------------------------------- */

typedef struct pstate {
    fw_paramfile_t *p;
    const char *file;
    const char *text;
    uint32_t line;
    uint32_t header_line;
    fw_paramfile_bind_fn bind;
    void *ctx;
    msg_t m;
} pstate_t;

/* Starts the error message "FILE:LINE: " and records the code. */
static msg_t *fail(pstate_t *st, int code)
{
    st->p->code = code;
    st->p->err_line = st->line;
    st->m.b = st->p->err;
    st->m.n = sizeof st->p->err;
    st->m.len = 0;
    st->p->err[0] = '\0';
    m_str(&st->m, st->file);
    m_char(&st->m, ':');
    m_u32(&st->m, st->line);
    m_str(&st->m, ": ");
    return &st->m;
}

static int is_ws(char c)
{
    return c == ' ' || c == '\t';
}

static size_t skip_ws(const char *s, size_t i, size_t n)
{
    while (i < n && is_ws(s[i])) {
        i++;
    }
    return i;
}

static size_t token_end(const char *s, size_t i, size_t n, int stop_at_eq)
{
    while (i < n && !is_ws(s[i]) && !(stop_at_eq && s[i] == '=')) {
        i++;
    }
    return i;
}

static int parse_header(pstate_t *st, const char *s, size_t n)
{
    size_t t0 = 0, t1 = token_end(s, 0, n, 0);
    size_t magic_len = sizeof FW_PARAMFILE_MAGIC - 1u;
    if (t1 - t0 != magic_len || memcmp(s, FW_PARAMFILE_MAGIC, magic_len) != 0) {
        msg_t *m = fail(st, FW_PARAMFILE_E_HEADER);
        m_str(m, "expected the header '" FW_PARAMFILE_MAGIC " 1' before any parameter, got ");
        m_quote(m, s, n);
        return st->p->code;
    }
    size_t v0 = skip_ws(s, t1, n), v1 = token_end(s, v0, n, 0);
    size_t rest = skip_ws(s, v1, n);
    int digits = v1 > v0 && v1 - v0 <= 9u;
    for (size_t i = v0; i < v1; i++) {
        digits = digits && is_digit(s[i]);
    }
    if (!digits || rest != n || v0 == t1) {
        msg_t *m = fail(st, FW_PARAMFILE_E_HEADER);
        m_str(m, "malformed header ");
        m_quote(m, s, n);
        m_str(m, " (expected '" FW_PARAMFILE_MAGIC " 1')");
        return st->p->code;
    }
    uint32_t v = 0;
    for (size_t i = v0; i < v1; i++) {
        v = v * 10u + (uint32_t)(s[i] - '0');
    }
    if (v != FW_PARAMFILE_VERSION) {
        msg_t *m = fail(st, FW_PARAMFILE_E_VERSION);
        m_str(m, "format version ");
        m_quote(m, s + v0, v1 - v0);
        m_str(m, " is not supported (this build reads version 1)");
        return st->p->code;
    }
    st->p->version = v;
    st->header_line = st->line;
    return FW_PARAMFILE_OK;
}

/* The spans of one entry line s[0..n): name [n0, n1), value [v0, v1),
 * unit [u0, u1). */
typedef struct spans {
    size_t n0, n1, v0, v1, u0, u1;
} spans_t;

/* The name: not a second header, present, well formed. */
static int entry_name(pstate_t *st, const char *s, size_t n, spans_t *t)
{
    t->n0 = 0;
    t->n1 = token_end(s, 0, n, 1);
    size_t magic_len = sizeof FW_PARAMFILE_MAGIC - 1u;
    if (t->n1 == magic_len && memcmp(s, FW_PARAMFILE_MAGIC, magic_len) == 0) {
        msg_t *m = fail(st, FW_PARAMFILE_E_HEADER);
        m_str(m, "a second header (the first is on line ");
        m_u32(m, st->header_line);
        m_char(m, ')');
        return st->p->code;
    }
    if (t->n1 == t->n0) {
        m_str(fail(st, FW_PARAMFILE_E_NAME), "missing parameter name before '='");
        return st->p->code;
    }
    if (!name_ok_n(s + t->n0, t->n1 - t->n0)) {
        msg_t *m = fail(st, FW_PARAMFILE_E_NAME);
        m_str(m, "malformed parameter name ");
        m_quote(m, s + t->n0, t->n1 - t->n0);
        m_str(m, t->n1 - t->n0 >= FW_PARAMFILE_NAME_MAX ? " (longer than 47 characters)"
                                                        : " (expected module.field: a-z, 0-9, '_', one '.')");
        return st->p->code;
    }
    return FW_PARAMFILE_OK;
}

/* '=' and the value after the name. */
static int entry_value(pstate_t *st, const char *s, size_t n, spans_t *t, float *value)
{
    size_t i = skip_ws(s, t->n1, n);
    if (i >= n || s[i] != '=') {
        msg_t *m = fail(st, FW_PARAMFILE_E_SYNTAX);
        m_str(m, "expected '=' after ");
        m_quote(m, s + t->n0, t->n1 - t->n0);
        return st->p->code;
    }
    t->v0 = skip_ws(s, i + 1u, n);
    t->v1 = token_end(s, t->v0, n, 0);
    if (t->v1 == t->v0) {
        msg_t *m = fail(st, FW_PARAMFILE_E_SYNTAX);
        m_quote(m, s + t->n0, t->n1 - t->n0);
        m_str(m, ": missing value after '='");
        return st->p->code;
    }
    int rc = fw_paramfile_parse_value(s + t->v0, t->v1 - t->v0, value);
    if (rc != FW_PARAMFILE_OK) {
        msg_t *m = fail(st, rc);
        m_quote(m, s + t->n0, t->n1 - t->n0);
        m_str(m, ": ");
        m_quote(m, s + t->v0, t->v1 - t->v0);
        m_str(m, rc == FW_PARAMFILE_E_NONFINITE
                     ? " is not a finite number in range (0, or 1.2e-38 to 3.4e38 in magnitude)"
                     : " is not a number (decimal, at most 19 significant digits)");
        return st->p->code;
    }
    return FW_PARAMFILE_OK;
}

/* The unit (may be empty) after the value, and nothing after it. */
static int entry_unit(pstate_t *st, const char *s, size_t n, spans_t *t)
{
    t->u0 = skip_ws(s, t->v1, n);
    t->u1 = token_end(s, t->u0, n, 0);
    if (!unit_ok_n(s + t->u0, t->u1 - t->u0)) {
        msg_t *m = fail(st, FW_PARAMFILE_E_UNIT);
        m_quote(m, s + t->n0, t->n1 - t->n0);
        m_str(m, ": malformed unit ");
        m_quote(m, s + t->u0, t->u1 - t->u0);
        m_str(m, " (letters, digits and _ / * ^ ( ) . % + -, at most 31)");
        return st->p->code;
    }
    size_t j = skip_ws(s, t->u1, n);
    if (j != n) {
        msg_t *m = fail(st, FW_PARAMFILE_E_JUNK);
        m_quote(m, s + t->n0, t->n1 - t->n0);
        m_str(m, ": unexpected ");
        m_quote(m, s + j, n - j);
        m_str(m, " after the unit");
        return st->p->code;
    }
    return FW_PARAMFILE_OK;
}

/* A name seen before in this file, or one entry too many. */
static int entry_new(pstate_t *st, const char *s, const spans_t *t)
{
    fw_paramfile_t *p = st->p;
    size_t nlen = t->n1 - t->n0;
    for (uint32_t k = 0; k < p->entries; k++) {
        if (p->seen_len[k] == nlen && memcmp(st->text + p->seen_off[k], s + t->n0, nlen) == 0) {
            msg_t *m = fail(st, FW_PARAMFILE_E_DUPLICATE);
            m_str(m, "duplicate parameter ");
            m_quote(m, s + t->n0, nlen);
            m_str(m, " (first on line ");
            m_u32(m, p->seen_line[k]);
            m_char(m, ')');
            return p->code;
        }
    }
    if (p->entries >= FW_PARAMFILE_MAX_ENTRIES) {
        m_str(fail(st, FW_PARAMFILE_E_TOO_MANY), "more than 256 parameters");
        return p->code;
    }
    return FW_PARAMFILE_OK;
}

/* Hands the entry to the caller's bind and records its name. */
static int entry_bind(pstate_t *st, const char *s, const spans_t *t, float value)
{
    fw_paramfile_t *p = st->p;
    size_t nlen = t->n1 - t->n0;
    char name[FW_PARAMFILE_NAME_MAX], unit[FW_PARAMFILE_UNIT_MAX], why[128];
    memcpy(name, s + t->n0, nlen);
    name[nlen] = '\0';
    memcpy(unit, s + t->u0, t->u1 - t->u0);
    unit[t->u1 - t->u0] = '\0';
    fw_paramfile_entry_t e = {name, unit, value, st->line};
    why[0] = '\0';
    int rc = st->bind(st->ctx, &e, why, sizeof why);
    if (rc != 0) {
        if (rc > FW_PARAMFILE_E_UNKNOWN || rc < FW_PARAMFILE_E_BIND) {
            rc = FW_PARAMFILE_E_BIND;
        }
        why[sizeof why - 1u] = '\0';
        msg_t *m = fail(st, rc);
        m_str(m, name);
        m_str(m, ": ");
        m_str(m, why[0] != '\0' ? why : "refused");
        return p->code;
    }
    p->seen_off[p->entries] = (uint32_t)((s + t->n0) - st->text);
    p->seen_len[p->entries] = (uint8_t)nlen;
    p->seen_line[p->entries] = st->line;
    p->entries++;
    return FW_PARAMFILE_OK;
}

/* One "name = value [unit]" line s[0..n) (comment and blanks trimmed). */
static int parse_entry(pstate_t *st, const char *s, size_t n)
{
    spans_t t = {0, 0, 0, 0, 0, 0};
    float value = 0.0f;
    int rc = entry_name(st, s, n, &t);
    if (rc == FW_PARAMFILE_OK) {
        rc = entry_value(st, s, n, &t, &value);
    }
    if (rc == FW_PARAMFILE_OK) {
        rc = entry_unit(st, s, n, &t);
    }
    if (rc == FW_PARAMFILE_OK) {
        rc = entry_new(st, s, &t);
    }
    if (rc == FW_PARAMFILE_OK) {
        rc = entry_bind(st, s, &t, value);
    }
    return rc;
}

/* Line s[0..n) (its line end removed): not too long, no NUL or control
 * byte but tab. */
static int line_ok(pstate_t *st, const char *s, size_t n)
{
    if (n > FW_PARAMFILE_LINE_MAX) {
        m_str(fail(st, FW_PARAMFILE_E_LONG), "line longer than 200 bytes");
        return st->p->code;
    }
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c == 0u || (c < 0x20u && c != '\t') || c == 0x7Fu) {
            msg_t *m = fail(st, FW_PARAMFILE_E_CHAR);
            m_str(m, c == 0u ? "NUL byte" : "control character ");
            if (c != 0u) {
                m_hex8(m, c);
            }
            m_str(m, " in column ");
            m_u32(m, (uint32_t)(i + 1u));
            return st->p->code;
        }
    }
    return FW_PARAMFILE_OK;
}

/* One line s[0..n): checked, its comment and blanks trimmed, then the
 * header (the first content) or an entry. */
static int parse_line(pstate_t *st, const char *s, size_t n)
{
    int rc = line_ok(st, s, n);
    if (rc != FW_PARAMFILE_OK) {
        return rc;
    }
    size_t cend = 0;
    while (cend < n && s[cend] != '#') {
        cend++;
    }
    size_t a = skip_ws(s, 0, cend), b = cend;
    while (b > a && is_ws(s[b - 1u])) {
        b--;
    }
    if (b == a) {
        return FW_PARAMFILE_OK; /* blank or comment only */
    }
    return st->p->version == 0u ? parse_header(st, s + a, b - a) : parse_entry(st, s + a, b - a);
}

int fw_paramfile_parse(fw_paramfile_t *p, const char *file, const char *text, size_t len, fw_paramfile_bind_fn bind,
                       void *ctx)
{
    if (p == NULL) {
        return FW_PARAMFILE_E_ARGS;
    }
    pstate_t st;
    memset(&st, 0, sizeof st);
    st.p = p;
    st.file = file != NULL ? file : "<params>";
    st.text = text;
    st.bind = bind;
    st.ctx = ctx;
    p->entries = 0;
    p->version = 0;
    p->err_line = 0;
    p->code = FW_PARAMFILE_OK;
    p->err[0] = '\0';
    if (bind == NULL || (text == NULL && len > 0u) || len > 0xFFFFFFF0u) {
        m_str(fail(&st, FW_PARAMFILE_E_ARGS), "bad arguments");
        return p->code;
    }
    for (size_t pos = 0; pos < len;) {
        st.line++;
        size_t end = pos;
        while (end < len && text[end] != '\n') {
            end++;
        }
        size_t lend = end > pos && text[end - 1u] == '\r' ? end - 1u : end;
        int rc = parse_line(&st, text + pos, lend - pos);
        if (rc != FW_PARAMFILE_OK) {
            return rc;
        }
        pos = end < len ? end + 1u : end;
    }
    if (p->version == 0u) {
        if (st.line == 0u) {
            st.line = 1u;
        }
        m_str(fail(&st, FW_PARAMFILE_E_HEADER), "no '" FW_PARAMFILE_MAGIC " 1' header (empty, or only comments)");
        return p->code;
    }
    return FW_PARAMFILE_OK;
}

int fw_paramfile_check_unit(const fw_paramfile_entry_t *e, const char *expected, char *why, size_t why_len)
{
    const char *x = expected != NULL ? expected : "";
    const char *u = e->unit != NULL ? e->unit : "";
    msg_t m = {why, why_len, 0};
    if (why != NULL && why_len > 0u) {
        why[0] = '\0';
    } else {
        m.n = 0;
    }
    if (x[0] == '\0') {
        if (u[0] == '\0' || strcmp(u, "1") == 0) {
            return FW_PARAMFILE_OK;
        }
        m_str(&m, "dimensionless: no unit expected, got ");
        m_quote(&m, u, strlen(u));
        return FW_PARAMFILE_E_UNIT_MISMATCH;
    }
    if (strcmp(u, x) == 0) {
        return FW_PARAMFILE_OK;
    }
    if (u[0] == '\0') {
        m_str(&m, "missing unit (expected ");
        m_quote(&m, x, strlen(x));
        m_char(&m, ')');
    } else {
        m_str(&m, "unit ");
        m_quote(&m, u, strlen(u));
        m_str(&m, ", expected ");
        m_quote(&m, x, strlen(x));
    }
    return FW_PARAMFILE_E_UNIT_MISMATCH;
}

/* ---- the writer ------------------------------------------------------- */

int fw_paramfile_format_header(char *buf, size_t n)
{
    static const char h[] = FW_PARAMFILE_MAGIC " 1\n";
    if (buf == NULL || n == 0u) {
        return -1;
    }
    if (sizeof h > n) {
        buf[0] = '\0';
        return -1;
    }
    memcpy(buf, h, sizeof h);
    return (int)(sizeof h - 1u);
}

int fw_paramfile_format_line(char *buf, size_t n, const char *name, float v, const char *unit)
{
    if (buf == NULL || n == 0u) {
        return -1;
    }
    buf[0] = '\0';
    const char *u = unit != NULL ? unit : "";
    char val[FW_PARAMFILE_VALUE_MAX];
    if (!fw_paramfile_name_ok(name) || !fw_paramfile_unit_ok(u) || fw_paramfile_format_value(val, sizeof val, v) < 0) {
        return -1;
    }
    size_t ln = strlen(name), lv = strlen(val), lu = strlen(u);
    size_t total = ln + 3u + lv + (lu > 0u ? 1u + lu : 0u) + 1u;
    if (total + 1u > n) {
        return -1;
    }
    size_t k = 0;
    memcpy(buf + k, name, ln);
    k += ln;
    memcpy(buf + k, " = ", 3u);
    k += 3u;
    memcpy(buf + k, val, lv);
    k += lv;
    if (lu > 0u) {
        buf[k++] = ' ';
        memcpy(buf + k, u, lu);
        k += lu;
    }
    buf[k++] = '\n';
    buf[k] = '\0';
    return (int)k;
}
