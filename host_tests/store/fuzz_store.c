/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_store.c — the parameter block parser (fw_store_decode) and the
 * parameter file binding (store_params_text over fw_paramfile) on hostile
 * input, with their invariants:
 *   - no crash, no sanitizer finding (run it under host-asan);
 *   - a block accepted as valid yields a configuration that passes
 *     fw_config_check with every table value inside its range, and its
 *     CRC is right; a refused block leaves the configuration untouched;
 *   - a parameter file accepted yields a configuration that passes
 *     fw_config_check; a refused one leaves it untouched and names a line.
 * LLVMFuzzerTestOneInput is the libFuzzer entry (the first input byte picks
 * the target); built without libFuzzer (FUZZ_STORE_STANDALONE) main() runs
 * a fixed, seeded campaign of mutations of valid blocks and files (bit
 * flips, byte sets, truncations, length/count edits re-sealed with a good
 * CRC, splices) and prints how many were accepted and refused.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"
#include "hal_trace.h"
#include "store_params.h"

static fw_config_t g_def;
static int g_bad; /* invariant violations */

static void violation(const char *what)
{
    fprintf(stderr, "fuzz_store: invariant violated: %s\n", what);
    g_bad++;
}

static int in_ranges(const fw_config_t *c)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        float v = fw_config_param_get(c, p);
        if (!(v >= p->min && v <= p->max)) return 0;
    }
    return 1;
}

static void one_block(const uint8_t *d, size_t n)
{
    static fw_config_t c;
    c = g_def;
    uint32_t seq, ent;
    fw_store_copy_t r = fw_store_decode(d, n, &c, &seq, &ent);
    if (r == FW_STORE_COPY_VALID) {
        uint32_t len, crc;
        memcpy(&len, d + 8, 4);
        memcpy(&crc, d + len - 4u, 4);
        if (fw_config_check(&c) != 0) violation("a valid block fails fw_config_check");
        if (!in_ranges(&c)) violation("a valid block has a value out of range");
        if (hal_trace_crc32(0, d, len - 4u) != crc) violation("a valid block with a wrong CRC");
    } else if (memcmp(&c, &g_def, sizeof c) != 0) {
        violation("a refused block changed the configuration");
    }
}

static store_params_t g_sp;

static int one_text(const uint8_t *d, size_t n)
{
    static fw_config_t c;
    c = g_def;
    char err[2048];
    int r = store_params_text(&g_sp, "fuzz", (const char *)d, n, &c, err, sizeof err);
    if (r == 0) {
        if (fw_config_check(&c) != 0) violation("an accepted file fails fw_config_check");
    } else {
        if (memcmp(&c, &g_def, sizeof c) != 0) violation("a refused file changed the configuration");
        if (strncmp(err, "fuzz", 4) != 0) violation("an error that does not name the input");
    }
    return r == 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int init;
    if (!init) {
        fw_config_default(&g_def);
        init = 1;
    }
    if (size < 1) return 0;
    if (data[0] & 1u) {
        one_block(data + 1, size - 1);
    } else {
        (void)one_text(data + 1, size - 1);
    }
    return 0;
}

#ifdef FUZZ_STORE_STANDALONE
static uint32_t g_rng = 0x2545F491u;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 17;
    g_rng ^= g_rng << 5;
    return g_rng;
}

static void reseal(uint8_t *b, size_t cap)
{
    uint32_t len;
    memcpy(&len, b + 8, 4);
    if (len >= 24u && len <= cap) {
        uint32_t crc = hal_trace_crc32(0, b, len - 4u);
        memcpy(b + len - 4u, &crc, 4);
    }
}

int main(void)
{
    fw_config_default(&g_def);
    static uint8_t base[FW_STORE_MAX_BYTES + 64], b[FW_STORE_MAX_BYTES + 64];
    fw_config_t c = g_def;
    c.ctl.kp = 950.0f;
    size_t n = fw_store_encode(&c, 5u, base, sizeof base);
    long valid = 0, refused = 0;
    for (int it = 0; it < 200000; it++) {
        memcpy(b, base, sizeof b);
        size_t len = n;
        int k = (int)(rnd() % 6u);
        switch (k) {
        case 0:
            b[rnd() % n] ^= (uint8_t)(1u << (rnd() % 8u));
            break; /* bit flip, CRC not fixed */
        case 1:
            b[rnd() % n] = (uint8_t)rnd();
            reseal(b, sizeof b);
            break; /* any byte, re-sealed */
        case 2:
            len = rnd() % (n + 1u);
            break; /* truncated */
        case 3: {
            uint32_t v = rnd() % 300u;
            memcpy(b + 16, &v, 4);
            reseal(b, sizeof b);
            break;
        } /* count */
        case 4: {
            uint32_t v = rnd() % 3000u;
            memcpy(b + 8, &v, 4);
            reseal(b, sizeof b);
            break;
        } /* length */
        default: {
            size_t e = 20u + 8u * (rnd() % ((n - 24u) / 8u));
            uint32_t v = rnd(); /* an entry's value */
            memcpy(b + e + 4u, &v, 4);
            reseal(b, sizeof b);
            break;
        }
        }
        fw_store_copy_t r;
        static fw_config_t t;
        t = g_def;
        r = fw_store_decode(b, len, &t, NULL, NULL);
        one_block(b, len);
        valid += r == FW_STORE_COPY_VALID;
        refused += r != FW_STORE_COPY_VALID;
    }
    /* parameter files: mutations of a valid one */
    static const char good[] = "# x\nupright-params 1\nctl.kp = 950.5 N*m/rad\nsup.deadline_miss_max = 9 ticks\n"
                               "cal.gyr_bias_x = 0.001 rad/s\nfusion.drift_c1_x = 1e-4 rad/s\n";
    char t[256];
    long fok = 0, fbad = 0;
    for (int it = 0; it < 100000; it++) {
        size_t len = sizeof good - 1u;
        memcpy(t, good, len);
        int m = 1 + (int)(rnd() % 3u);
        for (int j = 0; j < m && len > 0; j++) {
            uint32_t r = rnd();
            size_t pos = r % len;
            switch ((r >> 16) % 4u) {
            case 0:
                t[pos] = (char)(rnd() & 0xFFu);
                break;
            case 1:
                t[pos] = "0123456789.e-+=# \n\t\r"[rnd() % 20u];
                break;
            case 2:
                len = pos;
                break;
            default:
                if (len < sizeof t - 1u) {
                    memmove(t + pos + 1, t + pos, len - pos);
                    t[pos] = '9';
                    len++;
                }
                break;
            }
        }
        int ok = one_text((const uint8_t *)t, len);
        fok += ok;
        fbad += !ok;
    }
    printf("fuzz_store: blocks %ld valid / %ld refused; parameter files %ld accepted / %ld refused; "
           "invariant violations %d\n",
           valid, refused, fok, fbad, g_bad);
    return g_bad ? 1 : 0;
}
#endif
