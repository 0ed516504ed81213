/* SPDX-License-Identifier: Apache-2.0 */
/* fw_store.c — the parameter store. See fw_store.h. */
#include "fw_store.h"
#include "fw_app.h"
#include "fw_params.h"
#include "hal_endian.h" /* the little-endian words of the block */
#include "hal_trace.h"  /* hal_trace_crc32: the same IEEE CRC-32 as the trace files */

#include <string.h>

#define ERASED 0xFFFFFFFFu

/* The one block buffer (load, write and its read-back), and the scratch
 * configuration a copy is applied to before it is accepted (static: the
 * store command runs on the step's stack, fw_store.h). */
static uint8_t s_buf[FW_STORE_MAX_BYTES];
static fw_config_t s_cfg;

size_t fw_store_encode(const fw_config_t *c, uint32_t seq, uint8_t *buf, size_t cap)
{
    size_t n = fw_param_count();
    if (!c || !buf || n > FW_STORE_MAX_ENTRIES || cap < FW_STORE_BYTES(n)) {
        return 0;
    }
    uint32_t len = FW_STORE_BYTES((uint32_t)n);
    hal_put_le32(buf, FW_STORE_MAGIC);
    hal_put_le32(buf + 4, FW_STORE_VERSION);
    hal_put_le32(buf + 8, len);
    hal_put_le32(buf + 12, seq);
    hal_put_le32(buf + 16, (uint32_t)n);
    uint8_t *e = buf + FW_STORE_HEADER_BYTES;
    for (size_t i = 0; i < n; i++, e += FW_STORE_ENTRY_BYTES) {
        const fw_param_info_t *p = fw_param_at(i);
        float v = fw_config_param_get(c, p);
        uint32_t bits;
        memcpy(&bits, &v, sizeof bits);
        e[0] = (uint8_t)p->id;
        e[1] = (uint8_t)(p->id >> 8);
        e[2] = p->type;
        e[3] = 0u;
        hal_put_le32(e + 4, bits);
    }
    hal_put_le32(buf + len - 4u, hal_trace_crc32(0, buf, len - 4u));
    return len;
}

/* One entry's id checked against the table: its row, or NULL for an
 * unknown id, another type or a reserved byte set. */
static const fw_param_info_t *entry_row(const uint8_t *e)
{
    uint16_t id = (uint16_t)(e[0] | e[1] << 8);
    const fw_param_info_t *p = fw_param_find(id);
    return (p && e[2] == p->type && e[3] == 0u) ? p : NULL;
}

/* The header of buf[0..len): FW_STORE_COPY_VALID with its entry count,
 * or what is wrong with it (the CRC included). */
static fw_store_copy_t decode_header(const uint8_t *buf, size_t len, uint32_t *count)
{
    uint32_t magic = hal_get_le32(buf);
    if (magic == ERASED) {
        for (size_t i = 4; i < FW_STORE_HEADER_BYTES + 4u; i++) {
            if (buf[i] != 0xFFu) {
                return FW_STORE_COPY_TORN;
            }
        }
        return FW_STORE_COPY_EMPTY;
    }
    if (magic != FW_STORE_MAGIC) {
        return FW_STORE_COPY_BAD_MAGIC;
    }
    if (hal_get_le32(buf + 4) != FW_STORE_VERSION) {
        return FW_STORE_COPY_BAD_VERSION;
    }
    uint32_t blen = hal_get_le32(buf + 8);
    *count = hal_get_le32(buf + 16);
    if (*count > FW_STORE_MAX_ENTRIES || blen != FW_STORE_BYTES(*count) || blen > len) {
        return FW_STORE_COPY_BAD_LENGTH;
    }
    if (hal_trace_crc32(0, buf, blen - 4u) != hal_get_le32(buf + blen - 4u)) {
        return FW_STORE_COPY_BAD_CRC;
    }
    return FW_STORE_COPY_VALID;
}

/* The entries into *t: every id known and once only (a later entry would
 * silently win), every value accepted by its row (finite, in range, a
 * whole number for an integer). */
static fw_store_copy_t apply_entries(const uint8_t *ent, uint32_t count, fw_config_t *t)
{
    uint32_t seen[(FW_STORE_MAX_ENTRIES + 31u) / 32u] = {0}; /* one bit per table row */
    for (uint32_t i = 0; i < count; i++) {
        const uint8_t *e = ent + FW_STORE_ENTRY_BYTES * i;
        const fw_param_info_t *p = entry_row(e);
        if (!p) {
            return FW_STORE_COPY_BAD_ID;
        }
        size_t row = (size_t)(p - fw_param_at(0));
        uint32_t bit = 1u << (row % 32u);
        if (row >= FW_STORE_MAX_ENTRIES || (seen[row / 32u] & bit)) {
            return FW_STORE_COPY_BAD_ID;
        }
        seen[row / 32u] |= bit;
        uint32_t bits = hal_get_le32(e + 4);
        float v;
        memcpy(&v, &bits, sizeof v);
        if (fw_config_param_set(t, p, v) != FW_PARAM_OK) {
            return FW_STORE_COPY_BAD_VALUE;
        }
    }
    return FW_STORE_COPY_VALID;
}

fw_store_copy_t fw_store_decode(const uint8_t *buf, size_t len, fw_config_t *c, uint32_t *seq, uint32_t *entries)
{
    if (!buf || !c || len < FW_STORE_HEADER_BYTES + 4u) {
        return FW_STORE_COPY_BAD_LENGTH;
    }
    uint32_t count = 0;
    fw_store_copy_t r = decode_header(buf, len, &count);
    if (r != FW_STORE_COPY_VALID) {
        return r;
    }
    /* applied to a scratch copy, taken only when the whole set is valid */
    fw_config_t *t = &s_cfg;
    *t = *c;
    r = apply_entries(buf + FW_STORE_HEADER_BYTES, count, t);
    if (r != FW_STORE_COPY_VALID) {
        return r;
    }
    t->fusion.rate_hz = t->rate_hz;
    if (fw_config_check(t) != FW_PARAM_OK) {
        return FW_STORE_COPY_BAD_CONFIG;
    }
    *c = *t;
    if (seq) {
        *seq = hal_get_le32(buf + 12);
    }
    if (entries) {
        *entries = count;
    }
    return FW_STORE_COPY_VALID;
}

/* Reads slot s whole (up to the buffer) and decodes it over *c. */
static fw_store_copy_t load_slot(const hal_flash_t *fl, uint32_t s, fw_config_t *c, uint32_t *seq, uint32_t *entries)
{
    uint32_t n = fl->slot_size < FW_STORE_MAX_BYTES ? fl->slot_size : FW_STORE_MAX_BYTES;
    if (fl->read(fl->ctx, s, 0, s_buf, n) != HAL_OK) {
        return FW_STORE_COPY_READ_ERROR;
    }
    return fw_store_decode(s_buf, n, c, seq, entries);
}

static int usable(const hal_flash_t *fl)
{
    return fl && fl->erase && fl->program && fl->read && fl->slot_size >= FW_STORE_BYTES(0u) &&
           fl->slot_size % 4u == 0u;
}

fw_store_result_t fw_store_load(const hal_flash_t *fl, fw_config_t *c, fw_store_status_t *st)
{
    fw_store_status_t z = {FW_STORE_NONE, 0xFFu, {FW_STORE_COPY_EMPTY, FW_STORE_COPY_EMPTY}, 0u, 0u};
    if (!st || !c) {
        return FW_STORE_NONE;
    }
    *st = z;
    if (!fl) {
        return FW_STORE_NONE;
    }
    if (!usable(fl)) {
        st->copy[0] = st->copy[1] = FW_STORE_COPY_READ_ERROR;
        st->result = FW_STORE_INVALID;
        return FW_STORE_INVALID;
    }
    fw_config_t cand[2] = {*c, *c};
    uint32_t seq[2] = {0u, 0u}, ent[2] = {0u, 0u};
    for (uint32_t s = 0; s < HAL_FLASH_SLOTS; s++) {
        st->copy[s] = (uint8_t)load_slot(fl, s, &cand[s], &seq[s], &ent[s]);
    }
    int va = st->copy[0] == FW_STORE_COPY_VALID, vb = st->copy[1] == FW_STORE_COPY_VALID;
    if (va || vb) {
        /* both valid: the newer in serial-number order (wraps at 2^32) */
        uint32_t use = (va && vb) ? ((int32_t)(seq[1] - seq[0]) > 0 ? 1u : 0u) : (vb ? 1u : 0u);
        uint8_t other = st->copy[1u - use];
        *c = cand[use];
        st->source = (uint8_t)use;
        st->seq = seq[use];
        st->entries = ent[use];
        /* an erased copy (first write) or a torn one (an interrupted write,
         * the copy in use untouched) is the normal A/B life; anything else
         * failed validation */
        st->result = (other == FW_STORE_COPY_VALID || other == FW_STORE_COPY_EMPTY || other == FW_STORE_COPY_TORN)
                         ? FW_STORE_OK
                         : FW_STORE_FALLBACK;
    } else if (st->copy[0] == FW_STORE_COPY_EMPTY && st->copy[1] == FW_STORE_COPY_EMPTY) {
        st->result = FW_STORE_EMPTY;
    } else {
        st->result = FW_STORE_INVALID;
    }
    return (fw_store_result_t)st->result;
}

/* The slot a write goes to: the copy not in use. With none in use, a copy
 * whose read failed may be valid with any seq, and would then win a later
 * load over the seq this write gives: that copy is the one to overwrite.
 * HAL_FLASH_SLOTS (no slot) when neither copy could be read. */
static uint32_t write_slot(const fw_store_status_t *st)
{
    if (st->source < HAL_FLASH_SLOTS) {
        return 1u - st->source;
    }
    int ea = st->copy[0] == FW_STORE_COPY_READ_ERROR, eb = st->copy[1] == FW_STORE_COPY_READ_ERROR;
    return (ea && eb) ? HAL_FLASH_SLOTS : (eb ? 1u : 0u);
}

hal_status_t fw_store_write(const hal_flash_t *fl, const fw_config_t *c, fw_store_status_t *st)
{
    if (!usable(fl) || !c || !st) {
        return HAL_E_PARAM;
    }
    if (fw_config_check(c) != FW_PARAM_OK) {
        return HAL_E_RANGE;
    }
    uint32_t slot = write_slot(st);
    if (slot >= HAL_FLASH_SLOTS) {
        return HAL_E_IO;
    }
    uint32_t seq = st->seq + 1u;
    size_t len = fw_store_encode(c, seq, s_buf, sizeof s_buf);
    if (len == 0u || len > fl->slot_size) {
        return HAL_E_PARAM;
    }
    /* From here the target copy is gone: mark it so until verified. */
    st->copy[slot] = FW_STORE_COPY_TORN;
    hal_status_t r = fl->erase(fl->ctx, slot);
    if (r == HAL_OK) {
        r = fl->program(fl->ctx, slot, 4u, s_buf + 4, (uint32_t)len - 4u);
    }
    if (r == HAL_OK) {
        r = fl->program(fl->ctx, slot, 0u, s_buf, 4u); /* the magic last: a copy without it is torn */
    }
    if (r == HAL_OK && fl->sync) {
        r = fl->sync(fl->ctx, slot);
    }
    if (r != HAL_OK) {
        return HAL_E_IO;
    }
    /* Read back: the copy must be the block written, byte for byte (it was
     * encoded from a set that passed fw_config_check, so it is valid). */
    for (uint32_t off = 0; off < len; off += 32u) {
        uint8_t chunk[32];
        uint32_t n = (uint32_t)len - off < 32u ? (uint32_t)len - off : 32u;
        if (fl->read(fl->ctx, slot, off, chunk, n) != HAL_OK || memcmp(chunk, s_buf + off, n) != 0) {
            st->copy[slot] = FW_STORE_COPY_BAD_CRC;
            return HAL_E_IO;
        }
    }
    st->copy[slot] = FW_STORE_COPY_VALID;
    st->source = (uint8_t)slot;
    st->seq = seq;
    st->entries = (uint32_t)fw_param_count();
    st->result = FW_STORE_OK;
    return HAL_OK;
}

hal_status_t fw_store_save(fw_app_t *app)
{
    if (!app || !app->initialised || !app->hal) {
        return HAL_E_PARAM;
    }
    if (!app->hal->flash) {
        return HAL_E_NODEV;
    }
    uint32_t st = app->sup.state;
    if (st == CTL_SUP_ARMING || st == CTL_SUP_BALANCING || app->motors_on) {
        return HAL_E_AGAIN;
    }
    /* A sector erase stalls the CPU for up to seconds (the MCU fetches
     * its code from the flash bank being erased): the watchdog's timeout
     * is raised for the write and set back after (the motors are off). */
    const hal_watchdog_t *wd = app->hal->watchdog;
    if (wd->start) {
        (void)wd->start(wd->ctx, FW_STORE_WRITE_WATCHDOG_MS);
    }
    hal_status_t r = fw_store_write(app->hal->flash, &app->cfg, &app->store);
    if (wd->start && wd->start(wd->ctx, app->cfg.watchdog_ms) != HAL_OK) {
        ctl_sup_force_fault(&app->sup, CTL_STOP_WATCHDOG);
    }
    wd->kick(wd->ctx);
    app->store_paused = 1;
    app->snap.store_status = app->store.result;
    if (r == HAL_OK) {
        app->params_invalid = 0;
    }
    return r;
}

const char *fw_store_copy_name(unsigned code)
{
    static const char *const names[FW_STORE_COPY_NUM] = {"valid",       "empty",      "torn",      "bad_magic",
                                                         "bad_version", "bad_length", "bad_crc",   "bad_id",
                                                         "bad_value",   "bad_config", "read_error"};
    return code < (unsigned)FW_STORE_COPY_NUM ? names[code] : "?";
}

const char *fw_store_result_name(unsigned code)
{
    static const char *const names[] = {"none", "ok", "fallback", "empty", "invalid"};
    return code < 5u ? names[code] : "?";
}
