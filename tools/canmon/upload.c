/* SPDX-License-Identifier: Apache-2.0 */
/* upload.c — upright-canmon --upload. See upload.h. */
#define _GNU_SOURCE
#include "upload.h"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>

#include "fw_app.h"
#include "fw_params.h"
#include "store_params.h"
#include "tlm.h"

static store_params_t s_sp;

/* The vehicle's reason, as the DBC's value table names it (fw_params.h). */
static const char *status_name(unsigned s)
{
    const char *n = fw_param_status_name(s);
    return n ? n : "?";
}

static int sig_of(const tlm_msg_desc_t *m, const char *name)
{
    for (size_t i = 0; i < m->n_sigs; i++) {
        if (strcmp(tlm_msg_sig(m, i)->name, name) == 0) {
            return (int)i;
        }
    }
    return -1;
}

/* One keyed request and its answer: 0 answered (status, value out), 1 none
 * in time, 2 refused as a replay (*status = the vehicle's last accepted
 * counter: continue from the next one), -1 link error. */
static int request(const canmon_link_t *l, uint32_t base, uint8_t op, uint16_t id, float v, uint8_t cnt, int timeout_ms,
                   unsigned *status, float *got)
{
    const tlm_msg_desc_t *rq = tlm_msg_by_offset(TLM_OFF_PARAM_REQ), *rs = tlm_msg_by_offset(TLM_OFF_PARAM_RESP);
    const tlm_msg_desc_t *er = tlm_msg_by_offset(TLM_OFF_ERROR);
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = base + TLM_OFF_PARAM_REQ;
    f.len = rq->dlc;
    tlm_sig_put_raw(tlm_msg_sig(rq, (size_t)sig_of(rq, "ParamOp")), op, f.data);
    tlm_sig_put_raw(tlm_msg_sig(rq, (size_t)sig_of(rq, "ParamId")), id, f.data);
    tlm_sig_put_raw(tlm_msg_sig(rq, rq->counter_sig), cnt & 15u, f.data);
    (void)tlm_sig_put(tlm_msg_sig(rq, (size_t)sig_of(rq, "ParamValue")), v, f.data);
    if (tlm_cmd_seal(&f, base) != 0 || l->send(l->ctx, &f) != 0) {
        return -1;
    }
    const uint32_t t0 = l->now_ms(l->ctx);
    for (;;) {
        const uint32_t el = l->now_ms(l->ctx) - t0;
        if (el >= (uint32_t)timeout_ms) {
            return 1;
        }
        hal_can_frame_t a;
        int r = l->recv(l->ctx, &a, timeout_ms - (int)el);
        if (r < 0) {
            return -1;
        }
        if (r == 0) {
            return 1;
        }
        if (a.id == base + TLM_OFF_ERROR && a.len == er->dlc &&
            tlm_sig_get_raw(tlm_msg_sig(er, (size_t)sig_of(er, "ErrReason")), a.data) == TLM_ERR_REPLAY &&
            tlm_sig_get_raw(tlm_msg_sig(er, (size_t)sig_of(er, "OffendingId")), a.data) == TLM_OFF_PARAM_REQ) {
            *status = tlm_sig_get_raw(tlm_msg_sig(er, (size_t)sig_of(er, "ErrDetail")), a.data);
            return 2;
        }
        if (a.id != base + TLM_OFF_PARAM_RESP || a.len != rs->dlc) {
            continue;
        }
        unsigned aop = tlm_sig_get_raw(tlm_msg_sig(rs, (size_t)sig_of(rs, "ParamOp")), a.data);
        unsigned aid = tlm_sig_get_raw(tlm_msg_sig(rs, (size_t)sig_of(rs, "ParamId")), a.data);
        if (aop != op || aid != id) {
            continue; /* an answer to someone else */
        }
        *status = tlm_sig_get_raw(tlm_msg_sig(rs, (size_t)sig_of(rs, "ParamStatus")), a.data);
        *got = tlm_sig_get(tlm_msg_sig(rs, (size_t)sig_of(rs, "ParamValue")), a.data);
        return 0;
    }
}

/* request() with the rolling counter: *cnt advances with every frame sent;
 * a refusal as a replay (the vehicle saw later counters from an earlier
 * session) re-syncs it to the vehicle's last accepted counter + 1 and sends
 * once more. */
static int request_counted(const canmon_link_t *l, uint32_t base, uint8_t op, uint16_t id, float v, uint8_t *cnt,
                           int timeout_ms, unsigned *status, float *got)
{
    int r = request(l, base, op, id, v, (*cnt)++, timeout_ms, status, got);
    if (r == 2) {
        *cnt = (uint8_t)((*status + 1u) & 15u);
        r = request(l, base, op, id, v, (*cnt)++, timeout_ms, status, got);
        if (r == 2) {
            r = 1; /* refused twice: treated as no answer */
        }
    }
    return r;
}

/* Sets parameter i of the file: 0 accepted with the value sent, 1 refused
 * by a joint constraint (the order may matter: retried), -1 failed (the
 * reason on stderr). */
static int set_one(const canmon_link_t *l, uint32_t base, const char *path, size_t i, uint8_t *cnt, FILE *out,
                   int last_try)
{
    const fw_param_info_t *p = fw_param_find(s_sp.id[i]);
    unsigned st = 0;
    float got = 0.0f;
    int r = request_counted(l, base, TLM_PARAM_OP_SET, s_sp.id[i], s_sp.value[i], cnt, UPLOAD_TIMEOUT_MS, &st, &got);
    if (r == 0 && st == TLM_PST_OK && got == s_sp.value[i]) {
        fprintf(out, "upload: %s = %g ok\n", p->name, (double)got);
        return 0;
    }
    if (r == 0 && st >= TLM_PST_JOINT && !last_try) {
        return 1;
    }
    fprintf(stderr, "upright-canmon: --upload: %s:%u: %s = %g: ", path, (unsigned)s_sp.line[i], p->name,
            (double)s_sp.value[i]);
    if (r < 0) {
        fprintf(stderr, "CAN send/receive failed: %s\n", strerror(errno));
    } else if (r > 0) {
        fprintf(stderr, "no answer within %d ms\n", UPLOAD_TIMEOUT_MS);
    } else if (st != TLM_PST_OK) {
        fprintf(stderr, "refused by the vehicle (ParamStatus %u %s; value in force %g)\n", st, status_name(st),
                (double)got);
    } else {
        fprintf(stderr, "the vehicle answered %g\n", (double)got);
    }
    return -1;
}

/* Every parameter of the file, in file order. One refused by a joint
 * constraint (e.g. a calibration matrix whose determinant is out of range
 * until its other elements are set) is tried again after the others, pass
 * after pass while a pass sets at least one; in the last pass its refusal
 * is final. 0 all set, else the count set before the failure + 1. */
static size_t set_all(const canmon_link_t *l, uint32_t base, const char *path, uint8_t *cnt, FILE *out, int *failed)
{
    static uint8_t pending[FW_PARAMFILE_MAX_ENTRIES];
    size_t left = s_sp.n_table, done = 0;
    memset(pending, 1, sizeof pending);
    *failed = 0;
    for (int last = 0; left > 0;) {
        size_t before = left;
        for (size_t i = 0; i < s_sp.n_table; i++) {
            if (!pending[i]) {
                continue;
            }
            int r = set_one(l, base, path, i, cnt, out, last);
            if (r < 0) {
                *failed = 1;
                return done;
            }
            if (r == 0) {
                pending[i] = 0;
                left--;
                done++;
            }
        }
        last = left == before; /* no progress: one more pass where a refusal is final */
    }
    return done;
}

int canmon_upload(const canmon_link_t *l, uint32_t base, const char *path, int store, FILE *out)
{
    fw_config_t c;
    fw_config_default(&c);
    char err[FW_PARAMFILE_ERR_MAX + 1200];
    if (store_params_file(&s_sp, path, &c, err, sizeof err) != 0) {
        fprintf(stderr, "upright-canmon: --upload: %s\n", err);
        return 2;
    }
    uint8_t cnt = 1;
    int failed = 0;
    size_t done = set_all(l, base, path, &cnt, out, &failed);
    if (failed) {
        fprintf(stderr, "upright-canmon: --upload: stopped after %zu of %zu parameters; nothing stored\n", done,
                s_sp.n_table);
        return 1;
    }
    if (!store) {
        fprintf(out, "upload: %zu parameter(s) set (not stored)\n", s_sp.n_table);
        return 0;
    }
    unsigned st = 0;
    float seq = 0.0f;
    int r = request_counted(l, base, TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f, &cnt, UPLOAD_STORE_TIMEOUT_MS, &st, &seq);
    if (r != 0 || st != TLM_PST_OK) {
        fprintf(stderr,
                "upright-canmon: --upload: %zu parameter(s) set and in force, but not stored: the store command %s%s\n",
                s_sp.n_table,
                r < 0   ? "could not be sent"
                : r > 0 ? "got no answer"
                        : "was refused: ",
                r == 0 ? status_name(st) : "");
        return 1;
    }
    fprintf(out, "upload: %zu parameter(s) set and stored (copy sequence %.0f)\n", s_sp.n_table, (double)seq);
    return 0;
}

/* ---- SocketCAN raw socket link ---- */
static int fd_send(void *ctx, const hal_can_frame_t *f)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.can_dlc = f->len;
    memcpy(cf.data, f->data, f->len);
    return write(*(int *)ctx, &cf, sizeof cf) == (ssize_t)sizeof cf ? 0 : -1;
}

static int fd_recv(void *ctx, hal_can_frame_t *f, int timeout_ms)
{
    struct pollfd p = {*(int *)ctx, POLLIN, 0};
    int r = poll(&p, 1, timeout_ms);
    if (r < 0) {
        return errno == EINTR ? 0 : -1;
    }
    if (r == 0) {
        return 0;
    }
    struct can_frame cf;
    if (read(*(int *)ctx, &cf, sizeof cf) != (ssize_t)sizeof cf) {
        return -1;
    }
    if (cf.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG) || cf.can_dlc > 8) {
        f->id = 0xFFFFFFFFu; /* not an answer */
        f->len = 0;
        return 1;
    }
    f->id = cf.can_id;
    f->len = cf.can_dlc;
    memcpy(f->data, cf.data, cf.can_dlc);
    return 1;
}

static uint32_t fd_now_ms(void *ctx)
{
    (void)ctx;
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (uint32_t)((uint64_t)t.tv_sec * 1000u + (uint64_t)t.tv_nsec / 1000000u);
}

int canmon_upload_fd(int fd, uint32_t base, const char *path, int store, FILE *out)
{
    canmon_link_t l = {fd_send, fd_recv, fd_now_ms, &fd};
    return canmon_upload(&l, base, path, store, out);
}
