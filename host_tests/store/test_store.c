/* SPDX-License-Identifier: Apache-2.0 */
/* Unit tests of the parameter store (firmware/app/fw_store.h) on the host's
 * NOR flash in RAM (hal/host/flash_ram.h): round trip, A/B alternation and
 * sequence order, and every corruption detected with the fallback taken
 * (every single-bit flip, a torn write at every word, a write after a
 * failed read, wrong version,
 * lengths, unknown / repeated / mistyped ids, out-of-range and NaN values,
 * a joint constraint), then the firmware side: invalid parameters hold
 * FAULT (CTL_STOP_PARAMS) that CLEAR cannot remove until a valid set is
 * stored, the store command refused while balancing, and the calibration
 * applied to every sample, carried by the block and refused like any
 * parameter. */
#include <math.h>
#include <string.h>

#include "../common/tcase.h"
#include "flash_ram.h"
#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"
#include "hal_trace.h"
#include "sim_board.h"

#define SLOT 4096u

static host_flash_t g_fl;
static uint8_t g_blk[FW_STORE_MAX_BYTES];

/* 1 when a and b hold the same value for every table parameter (bits). */
static int same_params(const fw_config_t *a, const fw_config_t *b)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        float x = fw_config_param_get(a, p), y = fw_config_param_get(b, p);
        if (memcmp(&x, &y, sizeof x) != 0) {
            return 0;
        }
    }
    return 1;
}

/* Defaults with k changes (each table parameter set by fw_param_set's rules:
 * within range), distinct per k. */
static void changed(fw_config_t *c, int k)
{
    fw_config_default(c);
    c->ctl.kp *= 1.0f + 0.01f * (float)k;
    c->ctl.kd *= 1.0f + 0.02f * (float)k;
    c->sup.deadline_miss_max = 3u + (uint32_t)k;
    c->sup.supply_min_v = 31.0f + (float)k;
}

static void fresh_flash(void)
{
    CHECK(host_flash_init(&g_fl, SLOT) == HAL_OK);
}

/* Re-seals a hand-edited block: CRC over [0, length-4). */
static void reseal(uint8_t *b)
{
    uint32_t len;
    memcpy(&len, b + 8, 4);
    uint32_t crc = hal_trace_crc32(0, b, len - 4u);
    memcpy(b + len - 4u, &crc, 4);
}

static size_t encode(int k, uint32_t seq)
{
    fw_config_t c;
    changed(&c, k);
    size_t n = fw_store_encode(&c, seq, g_blk, sizeof g_blk);
    CHECK(n == FW_STORE_BYTES(fw_param_count()));
    return n;
}

static fw_store_copy_t decode(size_t len, fw_config_t *out)
{
    fw_config_default(out);
    uint32_t seq = 0, ent = 0;
    return fw_store_decode(g_blk, len, out, &seq, &ent);
}

static void test_round_trip(void)
{
    fw_config_t c, d, e;
    changed(&c, 3);
    size_t n = fw_store_encode(&c, 77u, g_blk, sizeof g_blk);
    CHECK(n == FW_STORE_BYTES(fw_param_count()));
    fw_config_default(&d);
    CHECK(!same_params(&c, &d));
    uint32_t seq = 0, ent = 0;
    CHECK_EQ(fw_store_decode(g_blk, n, &d, &seq, &ent), FW_STORE_COPY_VALID);
    CHECK(same_params(&c, &d));
    CHECK_EQ(seq, 77u);
    CHECK_EQ(ent, fw_param_count());
    /* encoding the decoded set gives the same bytes */
    static uint8_t again[FW_STORE_MAX_BYTES];
    CHECK(fw_store_encode(&d, 77u, again, sizeof again) == n && memcmp(again, g_blk, n) == 0);
    /* too small a buffer: nothing */
    CHECK(fw_store_encode(&c, 1u, g_blk, n - 1u) == 0u);
    /* a block with no entries keeps the defaults */
    n = encode(0, 1u);
    uint32_t zero = 0, len = FW_STORE_BYTES(0u);
    memcpy(g_blk + 16, &zero, 4);
    memcpy(g_blk + 8, &len, 4);
    reseal(g_blk);
    fw_config_default(&e);
    CHECK_EQ(decode(len, &d), FW_STORE_COPY_VALID);
    CHECK(same_params(&d, &e));
}

static void test_ab_alternation(void)
{
    fresh_flash();
    fw_config_t c, d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_EMPTY);
    CHECK_EQ(st.source, 0xFF);
    for (int k = 1; k <= 5; k++) {
        changed(&c, k);
        CHECK_EQ(fw_store_write(&g_fl.hal, &c, &st), HAL_OK);
        CHECK_EQ(st.source, (k - 1) % 2); /* A, B, A, ... */
        CHECK_EQ(st.seq, (uint32_t)k);
        fw_store_status_t ld;
        fw_config_default(&d);
        CHECK_EQ(fw_store_load(&g_fl.hal, &d, &ld), FW_STORE_OK);
        CHECK(same_params(&c, &d));
        CHECK_EQ(ld.seq, (uint32_t)k);
        CHECK_EQ(ld.source, st.source);
        CHECK_EQ(ld.copy[0], FW_STORE_COPY_VALID);
        CHECK_EQ(ld.copy[1], k == 1 ? FW_STORE_COPY_EMPTY : FW_STORE_COPY_VALID);
    }
    CHECK(g_fl.n_sync == 5u);
    /* sequence numbers compare in serial order across the wrap */
    fresh_flash();
    size_t n = encode(1, 0xFFFFFFFFu);
    CHECK(g_fl.hal.program(g_fl.hal.ctx, 0, 0, g_blk, (uint32_t)n) == HAL_OK);
    n = encode(2, 0u);
    CHECK(g_fl.hal.program(g_fl.hal.ctx, 1, 0, g_blk, (uint32_t)n) == HAL_OK);
    changed(&c, 2);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_OK);
    CHECK_EQ(st.source, 1);
    CHECK(same_params(&c, &d));
}

/* Two good copies: k=1 (seq 1, A) and k=2 (seq 2, B). */
static void two_copies(void)
{
    fresh_flash();
    fw_config_t c;
    fw_store_status_t st = {FW_STORE_EMPTY, 0xFF, {1, 1}, 0, 0};
    changed(&c, 1);
    CHECK(fw_store_write(&g_fl.hal, &c, &st) == HAL_OK);
    changed(&c, 2);
    CHECK(fw_store_write(&g_fl.hal, &c, &st) == HAL_OK);
}

static void test_bit_flips(void)
{
    two_copies();
    uint32_t len = (uint32_t)FW_STORE_BYTES(fw_param_count());
    fw_config_t older, d;
    changed(&older, 1);
    int fallback = 0, kinds[FW_STORE_COPY_NUM] = {0};
    for (uint32_t bit = 0; bit < len * 8u; bit++) {
        g_fl.mem[1][bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        fw_store_status_t st;
        fw_config_default(&d);
        fw_store_result_t r = fw_store_load(&g_fl.hal, &d, &st);
        fallback += r == FW_STORE_FALLBACK && st.source == 0 && same_params(&d, &older);
        kinds[st.copy[1] < FW_STORE_COPY_NUM ? st.copy[1] : 0]++;
        g_fl.mem[1][bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
    }
    CHECK_EQ(fallback, len * 8u); /* every flip detected, the older copy taken */
    CHECK_EQ(kinds[FW_STORE_COPY_VALID], 0);
    CHECK(kinds[FW_STORE_COPY_BAD_CRC] > 0 && kinds[FW_STORE_COPY_BAD_MAGIC] > 0 &&
          kinds[FW_STORE_COPY_BAD_VERSION] > 0 && kinds[FW_STORE_COPY_BAD_LENGTH] > 0);
    /* a flip in the only copy: defaults, and FW_STORE_INVALID */
    fresh_flash();
    size_t n = encode(1, 1u);
    g_blk[40] ^= 0x10u;
    CHECK(g_fl.hal.program(g_fl.hal.ctx, 0, 0, g_blk, (uint32_t)n) == HAL_OK);
    fw_store_status_t st;
    fw_config_t def;
    fw_config_default(&def);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_INVALID);
    CHECK_EQ(st.copy[0], FW_STORE_COPY_BAD_CRC);
    CHECK(same_params(&d, &def));
}

static void test_torn_write(void)
{
    uint32_t len = (uint32_t)FW_STORE_BYTES(fw_param_count());
    fw_config_t c2, c3, d;
    changed(&c2, 2);
    changed(&c3, 3);
    int ok_old = 0, ok_new = 0, runs = 0;
    for (long budget = 0; budget <= (long)len + 4; budget += 2) {
        two_copies(); /* B (seq 2) in use: the next write goes to A */
        fw_store_status_t st;
        fw_config_default(&d);
        CHECK(fw_store_load(&g_fl.hal, &d, &st) == FW_STORE_OK && st.source == 1);
        g_fl.program_budget = budget; /* the power fails after this many bytes */
        hal_status_t w = fw_store_write(&g_fl.hal, &c3, &st);
        host_flash_power_on(&g_fl);
        fw_store_status_t ld;
        fw_config_default(&d);
        fw_store_result_t r = fw_store_load(&g_fl.hal, &d, &ld);
        runs++;
        if (budget >= (long)len) {
            ok_new += w == HAL_OK && r == FW_STORE_OK && ld.source == 0 && ld.seq == 3u && same_params(&d, &c3);
        } else {
            /* the interrupted copy is torn (magic still erased), or just
             * erased when the power failed before the first word: the
             * copy in use is untouched and still loads */
            int a = ld.copy[0];
            ok_old += w == HAL_E_IO && r == FW_STORE_OK && ld.source == 1 && ld.seq == 2u &&
                      (a == FW_STORE_COPY_TORN || (budget < 4 && a == FW_STORE_COPY_EMPTY)) && same_params(&d, &c2);
        }
    }
    CHECK_EQ(ok_old + ok_new, runs);
    CHECK(ok_new == 3 && ok_old > 100);
    /* an erase that fails: the write fails, the copy in use stays */
    two_copies();
    fw_store_status_t st;
    fw_config_default(&d);
    (void)fw_store_load(&g_fl.hal, &d, &st);
    g_fl.fail_erase = 1;
    CHECK_EQ(fw_store_write(&g_fl.hal, &c3, &st), HAL_E_IO);
    CHECK_EQ(st.source, 1);
    fw_config_default(&d);
    CHECK(fw_store_load(&g_fl.hal, &d, &st) == FW_STORE_OK && same_params(&d, &c2));
}

/* A load whose reads of the slots in fail_a/fail_b fail (a transient bus
 * error), the reads working again for the write that follows. */
static void load_with_read_errors(int fail_a, int fail_b, fw_store_status_t *st)
{
    fw_config_t d;
    g_fl.fail_read[0] = (uint8_t)fail_a;
    g_fl.fail_read[1] = (uint8_t)fail_b;
    fw_config_default(&d);
    (void)fw_store_load(&g_fl.hal, &d, st);
    g_fl.fail_read[0] = g_fl.fail_read[1] = 0;
}

/* A write after a load that could not read a copy: with no copy in use it
 * overwrites the unreadable one (which may hold a higher seq than the 1
 * this write gives, and would then win the next load); with neither copy
 * readable it is refused and the flash is unchanged. */
static void test_write_after_read_error(void)
{
    fw_config_t c3, d;
    changed(&c3, 3);
    for (uint32_t bad = 0; bad < 2u; bad++) {
        fresh_flash();
        size_t n = encode(2, 7u); /* a valid copy, seq 7, in the slot whose read will fail */
        memcpy(g_fl.mem[bad], g_blk, n);
        memset(g_fl.mem[1u - bad], 0x5A, 64); /* the other copy invalid */
        fw_store_status_t st;
        load_with_read_errors(bad == 0u, bad == 1u, &st);
        CHECK(st.result == FW_STORE_INVALID && st.source == 0xFFu && st.copy[bad] == FW_STORE_COPY_READ_ERROR);
        CHECK_EQ(fw_store_write(&g_fl.hal, &c3, &st), HAL_OK);
        CHECK_EQ(st.source, bad);
        fw_config_default(&d);
        CHECK(fw_store_load(&g_fl.hal, &d, &st) == FW_STORE_FALLBACK && st.source == bad && st.seq == 1u);
        CHECK_MSG(same_params(&d, &c3), "slot %u: a later load took the copy written before", (unsigned)bad);
    }
    two_copies();
    static uint8_t before[2][SLOT];
    memcpy(before[0], g_fl.mem[0], SLOT);
    memcpy(before[1], g_fl.mem[1], SLOT);
    fw_store_status_t st;
    load_with_read_errors(1, 1, &st);
    CHECK(st.result == FW_STORE_INVALID && st.source == 0xFFu);
    CHECK_EQ(fw_store_write(&g_fl.hal, &c3, &st), HAL_E_IO);
    CHECK(memcmp(before[0], g_fl.mem[0], SLOT) == 0 && memcmp(before[1], g_fl.mem[1], SLOT) == 0);
}

/* Edits one field of a sealed copy of encode(2) and expects code. */
static void expect_bad(const char *what, size_t off, uint32_t v, int sz, fw_store_copy_t code)
{
    size_t n = encode(2, 5u);
    if (sz == 4) {
        memcpy(g_blk + off, &v, 4);
    } else if (sz == 2) {
        uint16_t h = (uint16_t)v;
        memcpy(g_blk + off, &h, 2);
    } else {
        g_blk[off] = (uint8_t)v;
    }
    reseal(g_blk);
    fw_config_t d, def;
    fw_config_default(&def);
    fw_store_copy_t got = decode(n, &d);
    CHECK_MSG(got == code, "%s: got %s, expected %s", what, fw_store_copy_name(got), fw_store_copy_name(code));
    CHECK_MSG(same_params(&d, &def), "%s: the defaults changed", what);
}

static size_t entry_of(uint16_t id)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        if (fw_param_at(i)->id == id) {
            return FW_STORE_HEADER_BYTES + FW_STORE_ENTRY_BYTES * i;
        }
    }
    return 0;
}

static uint32_t get_version(const uint8_t *b)
{
    uint32_t v;
    memcpy(&v, b + 4, 4);
    return v;
}

static uint32_t fbits(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    return u;
}

static void test_bad_blocks(void)
{
    const fw_param_info_t *kp = fw_param_find(100), *dl = fw_param_find(208);
    CHECK(kp && dl && kp->type == FW_PARAM_F32 && dl->type == FW_PARAM_U32);
    size_t e_kp = entry_of(100), e_dl = entry_of(208), e_smin = entry_of(209);
    uint32_t cnt = (uint32_t)fw_param_count();
    expect_bad("version 2", 4, 2u, 4, FW_STORE_COPY_BAD_VERSION);
    expect_bad("version 0", 4, 0u, 4, FW_STORE_COPY_BAD_VERSION);
    expect_bad("magic", 0, 0x12345678u, 4, FW_STORE_COPY_BAD_MAGIC);
    expect_bad("length +8", 8, (uint32_t)FW_STORE_BYTES(cnt) + 8u, 4, FW_STORE_COPY_BAD_LENGTH);
    expect_bad("count huge", 16, 0x10000000u, 4, FW_STORE_COPY_BAD_LENGTH);
    expect_bad("count -1", 16, cnt - 1u, 4, FW_STORE_COPY_BAD_LENGTH);
    expect_bad("unknown id", e_kp, 0xEEEEu, 2, FW_STORE_COPY_BAD_ID);
    expect_bad("repeated id", e_dl, 100u, 2, FW_STORE_COPY_BAD_ID);
    expect_bad("wrong type", e_kp + 2, FW_PARAM_U32, 1, FW_STORE_COPY_BAD_ID);
    expect_bad("reserved byte", e_kp + 3, 1u, 1, FW_STORE_COPY_BAD_ID);
    expect_bad("kp NaN", e_kp + 4, 0x7FC00000u, 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("kp inf", e_kp + 4, 0x7F800000u, 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("kp above max", e_kp + 4, fbits(nextafterf(kp->max, INFINITY)), 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("kp below min", e_kp + 4, fbits(-1e-30f), 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("u32 above max", e_dl + 4, fbits(dl->max + 1.0f), 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("u32 below min", e_dl + 4, fbits(0.0f), 4, FW_STORE_COPY_BAD_VALUE);
    expect_bad("u32 not whole", e_dl + 4, fbits(2.5f), 4, FW_STORE_COPY_BAD_VALUE);
    /* each in range, refused together: supply_min_v above supply_max_v */
    expect_bad("joint: supply_min > supply_max", e_smin + 4, fbits(900.0f), 4, FW_STORE_COPY_BAD_CONFIG);
    /* the ends of a range are accepted */
    size_t n = encode(2, 5u);
    memcpy(g_blk + e_dl + 4, &(uint32_t){fbits(dl->max)}, 4);
    reseal(g_blk);
    fw_config_t d;
    CHECK_EQ(decode(n, &d), FW_STORE_COPY_VALID);
    CHECK(d.sup.deadline_miss_max == (uint32_t)dl->max);
    n = encode(2, 5u);
    memcpy(g_blk + e_dl + 4, &(uint32_t){fbits(dl->min)}, 4);
    reseal(g_blk);
    CHECK_EQ(decode(n, &d), FW_STORE_COPY_VALID);
    CHECK(d.sup.deadline_miss_max == (uint32_t)dl->min);
    /* gains in range but outside the stable region: refused together */
    expect_bad("joint: unstable kp", e_kp + 4, fbits(100.0f), 4, FW_STORE_COPY_BAD_CONFIG);
    /* a slot shorter than the block it claims */
    n = encode(2, 5u);
    CHECK_EQ(decode(n - 4u, &d), FW_STORE_COPY_BAD_LENGTH);
    CHECK_EQ(decode(3u, &d), FW_STORE_COPY_BAD_LENGTH);
    /* erased slot vs torn */
    memset(g_blk, 0xFF, sizeof g_blk);
    CHECK_EQ(decode(SLOT, &d), FW_STORE_COPY_EMPTY);
    g_blk[22] = 0x00u;
    CHECK_EQ(decode(SLOT, &d), FW_STORE_COPY_TORN);
    /* a bad copy beside a good one falls back to it; each kind in flash */
    two_copies();
    uint32_t v2 = 2u;
    memcpy(&g_fl.mem[1][4], &v2, 4);
    reseal(g_fl.mem[1]);
    fw_store_status_t st;
    fw_config_t c1;
    changed(&c1, 1);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_FALLBACK);
    CHECK(st.source == 0 && st.copy[1] == FW_STORE_COPY_BAD_VERSION && same_params(&d, &c1));
    /* the next write replaces the bad copy, never the one in use */
    fw_config_t c4;
    changed(&c4, 4);
    CHECK_EQ(fw_store_write(&g_fl.hal, &c4, &st), HAL_OK);
    CHECK(st.source == 1 && st.seq == 2u);
    fw_config_default(&d);
    CHECK(fw_store_load(&g_fl.hal, &d, &st) == FW_STORE_OK && same_params(&d, &c4));
    /* nothing valid: a write of an invalid set is refused, nothing written */
    fw_config_t bad;
    changed(&bad, 1);
    bad.sup.supply_min_v = 70.0f;
    uint32_t ne = g_fl.n_erase;
    CHECK_EQ(fw_store_write(&g_fl.hal, &bad, &st), HAL_E_RANGE);
    CHECK_EQ(g_fl.n_erase, ne);
    /* no store, a store without ops */
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(NULL, &d, &st), FW_STORE_NONE);
    hal_flash_t none = {0};
    CHECK_EQ(fw_store_load(&none, &d, &st), FW_STORE_INVALID);
    CHECK_EQ(fw_store_write(&none, &d, &st), HAL_E_PARAM);
}

/* ---- the firmware side ---- */
static fw_app_t g_app;
static sim_board_t g_bd;
static uint32_t g_t;

static void app_steps(int n, const float acc_off[3], float gyr_off)
{
    for (int k = 0; k < n; k++) {
        hal_imu_sample_t s;
        memset(&s, 0, sizeof s);
        s.t_us = g_t;
        uint32_t r = (uint32_t)k * 2654435761u;
        for (int i = 0; i < 3; i++) {
            s.gyr[i] = gyr_off + 1e-4f * (float)((r >> (8 * i)) & 15u);
            s.acc[i] = acc_off[i] + 1e-3f * (float)((r >> (8 * i + 4)) & 15u);
        }
        s.acc[2] += 9.80665f;
        sim_board_put_sample(&g_bd, &s);
        g_t += 2000u;
        (void)fw_app_step(&g_app);
    }
}

static void app_start(const fw_config_t *c, int with_flash)
{
    sim_board_init(&g_bd, 1);
    if (with_flash) {
        g_bd.board.flash = &g_fl.hal;
    }
    g_t = 0;
    CHECK(fw_app_init(&g_app, c, &g_bd.board) == 0);
}

static void test_app_invalid_params(void)
{
    static const float z[3] = {0, 0, 0};
    /* one corrupted copy only: the boot path ends in FAULT/params */
    fresh_flash();
    size_t n = encode(1, 1u);
    g_blk[30] ^= 1u;
    CHECK(g_fl.hal.program(g_fl.hal.ctx, 0, 0, g_blk, (uint32_t)n) == HAL_OK);
    fw_config_t c;
    fw_store_status_t st;
    fw_config_default(&c);
    CHECK_EQ(fw_store_load(&g_fl.hal, &c, &st), FW_STORE_INVALID);
    app_start(&c, 1);
    fw_app_set_store(&g_app, &st);
    CHECK_EQ(fw_app_snapshot(&g_app)->sup_state, CTL_SUP_FAULT);
    CHECK_EQ(fw_app_snapshot(&g_app)->stop_reason, CTL_STOP_PARAMS);
    CHECK_EQ(fw_app_snapshot(&g_app)->store_status, FW_STORE_INVALID);
    app_steps(300, z, 0.0f);
    fw_app_command(&g_app, FW_CMD_CLEAR_FAULT);
    fw_app_command(&g_app, FW_CMD_ARM_REQUEST);
    app_steps(600, z, 0.0f);
    CHECK_EQ(fw_app_snapshot(&g_app)->sup_state, CTL_SUP_FAULT); /* never armed */
    CHECK_EQ(fw_app_snapshot(&g_app)->stop_reason, CTL_STOP_PARAMS);
    CHECK(!g_bd.enabled && fw_app_snapshot(&g_app)->motors_enabled == 0);
    /* storing a valid set (in FAULT: allowed) removes the cause */
    CHECK_EQ(fw_store_save(&g_app), HAL_OK);
    CHECK_EQ(fw_app_snapshot(&g_app)->store_status, FW_STORE_OK);
    fw_app_command(&g_app, FW_CMD_CLEAR_FAULT);
    CHECK_EQ(fw_app_snapshot(&g_app)->sup_state, CTL_SUP_DISARMED);
    fw_app_command(&g_app, FW_CMD_ARM_REQUEST);
    app_steps(600, z, 0.0f);
    CHECK_EQ(fw_app_snapshot(&g_app)->sup_state, CTL_SUP_BALANCING);
    /* the store command while balancing: refused, nothing written */
    uint32_t ne = g_fl.n_erase;
    CHECK_EQ(fw_store_save(&g_app), HAL_E_AGAIN);
    CHECK_EQ(g_fl.n_erase, ne);
    /* what was stored loads back */
    fw_config_t d;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_OK);
    CHECK(same_params(&d, &g_app.cfg));
    /* a fallback (one copy bad) and an empty store both may arm */
    fw_store_status_t fb = {FW_STORE_FALLBACK, 0, {0, FW_STORE_COPY_BAD_CRC}, 1, 1};
    fw_config_default(&c);
    app_start(&c, 1);
    fw_app_set_store(&g_app, &fb);
    CHECK_EQ(fw_app_snapshot(&g_app)->sup_state, CTL_SUP_DISARMED);
    CHECK_EQ(fw_app_snapshot(&g_app)->store_status, FW_STORE_FALLBACK);
    /* no flash on the board */
    app_start(&c, 0);
    CHECK_EQ(fw_store_save(&g_app), HAL_E_NODEV);
}

static void test_app_calibration(void)
{
    /* The raw accelerometer has a 1 m/s^2 offset on x (5.8 deg of false
     * pitch) and the gyro 0.01 rad/s on every axis: uncalibrated the
     * fusion reports the tilt; with the calibration it is level. */
    static const float off[3] = {1.0f, 0.0f, 0.0f};
    fw_config_t c;
    fw_config_default(&c);
    app_start(&c, 0);
    app_steps(1000, off, 0.01f);
    float p_raw = fw_app_snapshot(&g_app)->pitch;
    c.cal.acc_offset[0] = 1.0f;
    for (int i = 0; i < 3; i++) {
        c.cal.gyr_bias[i] = 0.01f;
    }
    app_start(&c, 0);
    app_steps(1000, off, 0.01f);
    float p_cal = fw_app_snapshot(&g_app)->pitch;
    const float *b = fw_app_snapshot(&g_app)->bias;
    CHECK_MSG(fabsf(p_raw) > 0.09f && fabsf(p_cal) < 0.005f, "pitch raw %g cal %g", (double)p_raw, (double)p_cal);
    CHECK_MSG(fabsf(b[0]) < 0.003f && fabsf(b[1]) < 0.003f, "bias after calibration %g %g", (double)b[0], (double)b[1]);
    /* a non-finite calibration is refused at init */
    c.cal.acc_m[4] = NAN;
    sim_board_init(&g_bd, 1);
    CHECK(fw_app_init(&g_app, &c, &g_bd.board) == HAL_E_RANGE);
    CHECK(fusion_cal_check(&c.cal) != FUSION_OK);
}

/* A calibration that is not the identity, every element in range. */
static void some_calibration(fusion_cal_t *k)
{
    fusion_cal_default(k);
    for (int i = 0; i < 3; i++) {
        k->gyr_bias[i] = 0.004f * (float)(i + 1);
        k->acc_offset[i] = -0.05f * (float)(i + 1);
        k->mag_hard[i] = 11.5f * (float)(i + 1);
        k->acc_m[4 * i] = 1.0f + 0.01f * (float)i;
        k->mag_soft[4 * i] = 0.9f + 0.1f * (float)i;
    }
    k->acc_m[1] = k->acc_m[3] = 0.004f;
    k->mag_soft[5] = k->mag_soft[7] = -0.03f;
}

/* The calibration in the block: its 27 cal.* rows round-trip bit for bit
 * and survive a write and a load; a block without them (as written before
 * the table had cal.* rows) loads with the identity calibration, the
 * layout unchanged (version 1); a cal.* value out of range or a matrix
 * that fails its determinant is refused and the other copy taken; the
 * calibration loaded from the store is the one the vehicle applies. */
static void test_calibration_block(void)
{
    fw_config_t c, d;
    fw_config_default(&c);
    some_calibration(&c.cal);
    CHECK(fw_config_check(&c) == FW_PARAM_OK);
    size_t n = fw_store_encode(&c, 9u, g_blk, sizeof g_blk);
    CHECK(n == FW_STORE_BYTES(fw_param_count()));
    CHECK_EQ(decode(n, &d), FW_STORE_COPY_VALID);
    CHECK(memcmp(&d.cal, &c.cal, sizeof c.cal) == 0);
    /* the block of the table without cal.* rows: the rest as before */
    static uint8_t old[FW_STORE_MAX_BYTES];
    uint32_t kept = 0;
    memcpy(old, g_blk, FW_STORE_HEADER_BYTES);
    for (size_t i = 0; i < fw_param_count(); i++) {
        const uint8_t *e = g_blk + FW_STORE_HEADER_BYTES + FW_STORE_ENTRY_BYTES * i;
        if (strncmp(fw_param_find((uint16_t)(e[0] | e[1] << 8))->name, "cal.", 4) != 0) {
            memcpy(old + FW_STORE_HEADER_BYTES + FW_STORE_ENTRY_BYTES * kept++, e, FW_STORE_ENTRY_BYTES);
        }
    }
    CHECK_EQ(kept + 27u, fw_param_count());
    uint32_t len = (uint32_t)FW_STORE_BYTES(kept);
    memcpy(old + 8, &len, 4);
    memcpy(old + 16, &kept, 4);
    reseal(old);
    CHECK_EQ(get_version(old), 1u);
    memcpy(g_blk, old, len);
    CHECK_EQ(decode(len, &d), FW_STORE_COPY_VALID);
    CHECK(fusion_cal_is_identity(&d.cal));
    /* refused: a bias beyond its range, a matrix each element in range
     * but its determinant not (0.7^3 = 0.343 < 0.5) */
    size_t e_b = entry_of(400), e_m[3] = {entry_of(406), entry_of(410), entry_of(414)};
    CHECK(e_b != 0 && e_m[0] != 0 && e_m[1] != 0 && e_m[2] != 0);
    n = fw_store_encode(&c, 9u, g_blk, sizeof g_blk);
    memcpy(g_blk + e_b + 4, &(uint32_t){fbits(0.6f)}, 4);
    reseal(g_blk);
    CHECK_EQ(decode(n, &d), FW_STORE_COPY_BAD_VALUE);
    n = fw_store_encode(&c, 9u, g_blk, sizeof g_blk);
    for (int i = 0; i < 3; i++) {
        memcpy(g_blk + e_m[i] + 4, &(uint32_t){fbits(0.7f)}, 4);
    }
    reseal(g_blk);
    CHECK_EQ(decode(n, &d), FW_STORE_COPY_BAD_CONFIG);
    /* in flash: copy A the calibration, copy B newer with the bad
     * determinant: fallback to A, whose calibration the vehicle applies */
    fresh_flash();
    fw_store_status_t st = {FW_STORE_EMPTY, 0xFF, {1, 1}, 0, 0};
    fw_config_default(&c);
    c.cal.acc_offset[0] = 1.0f;
    for (int i = 0; i < 3; i++) {
        c.cal.gyr_bias[i] = 0.01f;
    }
    CHECK(fw_store_write(&g_fl.hal, &c, &st) == HAL_OK);
    memcpy(g_fl.mem[1], g_blk, n);
    uint32_t seq2 = 2u;
    memcpy(g_fl.mem[1] + 12, &seq2, 4);
    reseal(g_fl.mem[1]);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_fl.hal, &d, &st), FW_STORE_FALLBACK);
    CHECK(st.source == 0 && st.copy[1] == FW_STORE_COPY_BAD_CONFIG && memcmp(&d.cal, &c.cal, sizeof c.cal) == 0);
    static const float off[3] = {1.0f, 0.0f, 0.0f};
    app_start(&d, 1);
    app_steps(1000, off, 0.01f);
    CHECK_MSG(fabsf(fw_app_snapshot(&g_app)->pitch) < 0.005f, "pitch %g with the stored calibration",
              (double)fw_app_snapshot(&g_app)->pitch);
}

static const struct tcase k_cases[] = {
    {"round_trip", test_round_trip},
    {"ab_alternation", test_ab_alternation},
    {"bit_flips", test_bit_flips},
    {"torn_write", test_torn_write},
    {"write_after_read_error", test_write_after_read_error},
    {"bad_blocks", test_bad_blocks},
    {"app_invalid_params", test_app_invalid_params},
    {"app_calibration", test_app_calibration},
    {"calibration_block", test_calibration_block},
};

int main(int argc, char **argv)
{
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
