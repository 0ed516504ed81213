/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_param_store — libFuzzer target: the parameter store (fw_store.h) read from
 * arbitrary flash contents: fw_store_decode of each copy, fw_store_load's
 * choice between copies A and B (newer seq, fallback, empty, invalid), and
 * a write after the load, whole or cut by a power loss (hal/host
 * flash_ram.h).
 *
 * Input: byte 0 flags, bytes 1..2 the length of copy A's bytes (little
 * endian), then A's bytes, then B's. Per copy s (A: bits 0..2, B: 3..5):
 *   bit 0  the bytes are XORed onto the defaults' block (fw_store_encode,
 *          seq from the first 4 bytes XOR 0) instead of standing alone, so
 *          a short input is a valid block with a few fields changed;
 *   bit 1  the CRC word is made right after that (when the length field
 *          fits the slot), so the checks behind the CRC are reached;
 *   bit 2  the flash read of this slot fails (flash_ram.h fail_read).
 * A slot is erased (0xFF) beyond the bytes given. Bit 6: the write after
 * the load loses power after (byte 1 * 4) bytes programmed. Bit 7: no
 * write.
 * Invariants (abort on failure):
 *   decode   VALID only for a block with the right magic, version and
 *            length whose CRC (computed here, bitwise) matches; then the
 *            set passes fw_config_check and fusion_cal_check, seq and
 *            entries are the block's, each entry's value is in the
 *            configuration with its bits (an integer row: its number,
 *            so -0 reads back as 0), the other rows keep the defaults,
 *            and encoding the result decodes to the same values; EMPTY
 *            exactly for an all-0xFF header; anything else leaves the
 *            configuration byte for byte unchanged;
 *   load     each copy's verdict is decode's (READ_ERROR for a failed
 *            read); the configuration is the valid copy with the newer
 *            seq (serial-number order, A on a tie), else the defaults;
 *            result OK / FALLBACK / EMPTY / INVALID as fw_store.h says;
 *   write    (the loaded set; a failed read was transient) succeeds and a
 *            new load takes the slot not in use before (with none in use,
 *            the one whose read failed), with seq + 1 and the same values,
 *            the other copy as it was (OK, or FALLBACK beside an invalid
 *            one); with both reads failed it is refused (HAL_E_IO) and the
 *            flash is unchanged; a cut
 *            write (power loss) fails with HAL_E_IO and a new load gives the
 *            copy that was in use before (or, with none, no valid copy).
 */
#include <stdint.h>
#include <string.h>

#include "flash_ram.h"
#include "fusion_cal.h"
#include "fuzz_check.h"
#include "fuzz_param.h"
#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define SLOT 4096u

static host_flash_t g_fl;
static fw_config_t g_def, g_c[2], g_load, g_again;
static uint8_t g_defblk[FW_STORE_MAX_BYTES];
static size_t g_deflen;
static int g_ready;

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_le32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

/* IEEE CRC-32, bitwise: independent of hal_trace_crc32's table. */
static uint32_t crc32_bitwise(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) {
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
    }
    return ~c;
}

static uint32_t f2u(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static void same_values(const fw_config_t *a, const fw_config_t *b)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        FUZZ_CHECK(f2u(fw_config_param_get(a, p)) == f2u(fw_config_param_get(b, p)));
    }
}

/* Decodes one slot image over the defaults into g_c[s]; checks it. */
static fw_store_copy_t check_decode(const uint8_t *m, uint32_t s, uint32_t *seq_out)
{
    memcpy(&g_c[s], &g_def, sizeof g_c[s]);
    uint32_t seq = 0xDEADu, ent = 0xBEEFu;
    fw_store_copy_t r = fw_store_decode(m, SLOT, &g_c[s], &seq, &ent);
    FUZZ_CHECK((unsigned)r < FW_STORE_COPY_NUM && r != FW_STORE_COPY_READ_ERROR);
    int all_ff = 1;
    for (size_t i = 0; i < FW_STORE_HEADER_BYTES + 4u; i++) {
        all_ff &= m[i] == 0xFFu;
    }
    FUZZ_CHECK((r == FW_STORE_COPY_EMPTY) == all_ff);
    *seq_out = seq;
    if (r != FW_STORE_COPY_VALID) {
        FUZZ_CHECK(memcmp(&g_c[s], &g_def, sizeof g_def) == 0);
        return r;
    }
    uint32_t count = le32(m + 16), blen = le32(m + 8);
    FUZZ_CHECK(le32(m) == FW_STORE_MAGIC && le32(m + 4) == FW_STORE_VERSION);
    FUZZ_CHECK(count <= FW_STORE_MAX_ENTRIES && blen == FW_STORE_BYTES(count) && blen <= SLOT);
    FUZZ_CHECK(crc32_bitwise(m, blen - 4u) == le32(m + blen - 4u));
    FUZZ_CHECK(seq == le32(m + 12) && ent == count);
    FUZZ_CHECK(fw_config_check(&g_c[s]) == FW_PARAM_OK && fusion_cal_check(&g_c[s].cal) == FUSION_OK);
    /* each row: the block's value when the block has it, else the default */
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        uint32_t want = f2u(fw_config_param_get(&g_def, p));
        for (uint32_t j = 0; j < count; j++) {
            const uint8_t *e = m + FW_STORE_HEADER_BYTES + FW_STORE_ENTRY_BYTES * j;
            if ((uint16_t)(e[0] | e[1] << 8) == p->id) {
                FUZZ_CHECK(e[2] == p->type && e[3] == 0u);
                want = le32(e + 4);
            }
        }
        FUZZ_CHECK(fuzz_param_reads_back(p, fw_config_param_get(&g_c[s], p), want));
    }
    static uint8_t blk[FW_STORE_MAX_BYTES];
    size_t n = fw_store_encode(&g_c[s], seq, blk, sizeof blk);
    FUZZ_CHECK(n > 0);
    memcpy(&g_again, &g_def, sizeof g_again);
    FUZZ_CHECK(fw_store_decode(blk, n, &g_again, NULL, NULL) == FW_STORE_COPY_VALID);
    same_values(&g_again, &g_c[s]);
    return r;
}

static void setup(void)
{
    fw_config_default(&g_def);
    g_deflen = fw_store_encode(&g_def, 0u, g_defblk, sizeof g_defblk);
    FUZZ_CHECK(g_deflen > 0 && g_deflen <= SLOT);
    g_ready = 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        setup();
    }
    if (size < 3 || size > 3u + 2u * SLOT) {
        return 0;
    }
    uint8_t flags = data[0];
    size_t na = (size_t)(data[1] | data[2] << 8);
    const uint8_t *d = data + 3;
    size_t n = size - 3;
    if (na > n) {
        na = n;
    }
    size_t part_len[2] = {na, n - na};
    const uint8_t *part[2] = {d, d + na};
    if (part_len[1] > SLOT || part_len[0] > SLOT) {
        return 0;
    }

    FUZZ_CHECK(host_flash_init(&g_fl, SLOT) == HAL_OK);
    fw_store_copy_t want[2];
    uint32_t seq[2];
    for (uint32_t s = 0; s < 2u; s++) {
        uint8_t f = (uint8_t)(flags >> (3u * s));
        uint8_t *m = g_fl.mem[s];
        if (f & 1u) {
            memcpy(m, g_defblk, g_deflen);
            for (size_t i = 0; i < part_len[s]; i++) {
                m[i] ^= part[s][i];
            }
        } else {
            memcpy(m, part[s], part_len[s]);
        }
        uint32_t blen = le32(m + 8);
        if ((f & 2u) && blen >= 4u && blen <= SLOT) {
            put_le32(m + blen - 4u, crc32_bitwise(m, blen - 4u));
        }
        g_fl.fail_read[s] = (f & 4u) != 0;
        want[s] = g_fl.fail_read[s] ? FW_STORE_COPY_READ_ERROR : check_decode(m, s, &seq[s]);
    }

    /* the load: the newer valid copy, else the defaults */
    fw_store_status_t st;
    memcpy(&g_load, &g_def, sizeof g_load);
    fw_store_result_t res = fw_store_load(&g_fl.hal, &g_load, &st);
    FUZZ_CHECK(res == st.result && st.copy[0] == want[0] && st.copy[1] == want[1]);
    int va = want[0] == FW_STORE_COPY_VALID, vb = want[1] == FW_STORE_COPY_VALID;
    if (va || vb) {
        uint32_t use = va && vb ? ((seq[1] - seq[0]) - 1u < 0x7FFFFFFFu ? 1u : 0u) : (vb ? 1u : 0u);
        fw_store_copy_t other = want[1u - use];
        int normal = other == FW_STORE_COPY_VALID || other == FW_STORE_COPY_EMPTY || other == FW_STORE_COPY_TORN;
        FUZZ_CHECK(st.source == use && st.seq == seq[use]);
        FUZZ_CHECK(res == (normal ? FW_STORE_OK : FW_STORE_FALLBACK));
        FUZZ_CHECK(memcmp(&g_load, &g_c[use], sizeof g_load) == 0);
    } else {
        FUZZ_CHECK(st.source == 0xFFu && st.seq == 0u);
        FUZZ_CHECK(res == (want[0] == FW_STORE_COPY_EMPTY && want[1] == FW_STORE_COPY_EMPTY ? FW_STORE_EMPTY
                                                                                            : FW_STORE_INVALID));
        FUZZ_CHECK(memcmp(&g_load, &g_def, sizeof g_load) == 0);
    }
    if (flags & 0x80u) {
        return 0;
    }

    /* a write of the loaded set, whole or cut by a power loss; a failed read
     * was transient (the slot reads again) */
    int failed_a = g_fl.fail_read[0], failed_b = g_fl.fail_read[1];
    g_fl.fail_read[0] = g_fl.fail_read[1] = 0;
    if (failed_a && failed_b) { /* refused: either copy might win a later load */
        static uint8_t mem0[2][SLOT];
        memcpy(mem0[0], g_fl.mem[0], SLOT);
        memcpy(mem0[1], g_fl.mem[1], SLOT);
        FUZZ_CHECK(fw_store_write(&g_fl.hal, &g_load, &st) == HAL_E_IO);
        FUZZ_CHECK(memcmp(mem0[0], g_fl.mem[0], SLOT) == 0 && memcmp(mem0[1], g_fl.mem[1], SLOT) == 0);
        return 0;
    }
    fw_store_status_t before = st;
    int cut = (flags & 0x40u) != 0;
    if (cut) {
        g_fl.program_budget = 4L * (long)data[1];
    }
    hal_status_t w = fw_store_write(&g_fl.hal, &g_load, &st);
    /* the copy not in use; with none, the one that could not be read */
    uint32_t target = before.source < 2u ? 1u - before.source : (failed_b ? 1u : 0u);
    if (failed_a || failed_b) {
        FUZZ_CHECK(target == (failed_a ? 0u : 1u)); /* a copy that could not be read is the one overwritten */
    }
    if (cut && w != HAL_OK) {
        FUZZ_CHECK(w == HAL_E_IO);
        host_flash_power_on(&g_fl);
        memcpy(&g_again, &g_def, sizeof g_again);
        fw_store_status_t st2;
        (void)fw_store_load(&g_fl.hal, &g_again, &st2);
        FUZZ_CHECK(st2.copy[target] != FW_STORE_COPY_VALID);
        FUZZ_CHECK(st2.source == before.source && st2.seq == before.seq);
        FUZZ_CHECK(memcmp(&g_again, &g_load, sizeof g_again) == 0);
        return 0;
    }
    FUZZ_CHECK(w == HAL_OK && st.result == FW_STORE_OK && st.source == target && st.seq == before.seq + 1u);
    memcpy(&g_again, &g_def, sizeof g_again);
    fw_store_status_t st2;
    fw_store_result_t r2 = fw_store_load(&g_fl.hal, &g_again, &st2);
    FUZZ_CHECK(st2.source == target && st2.seq == before.seq + 1u && st2.copy[target] == FW_STORE_COPY_VALID);
    /* the other copy is as it was: an invalid one still says FALLBACK */
    fw_store_copy_t other = want[1u - target];
    FUZZ_CHECK(st2.copy[1u - target] == other);
    FUZZ_CHECK(r2 == ((other == FW_STORE_COPY_VALID || other == FW_STORE_COPY_EMPTY || other == FW_STORE_COPY_TORN)
                          ? FW_STORE_OK
                          : FW_STORE_FALLBACK));
    same_values(&g_again, &g_load);
    return 0;
}
