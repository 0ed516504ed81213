/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-canmon — SocketCAN monitor for the Upright telemetry
 * (protocol: tools/upright.dbc, decoded with the upright_telemetry table).
 *
 *   upright-canmon IFACE [options]         live, raw CAN socket on IFACE
 *   upright-canmon --replay LOG [options]  candump -L log file, no hardware
 *   upright-canmon --from-csv CSV --to-trace TRACE   CSV -> IMU trace
 *   upright-canmon --encode MSG SIG=VALUE ...        print a cansend frame
 *   upright-canmon IFACE --play LOG [--fast]         send a candump -L log to IFACE
 *   upright-canmon IFACE --upload PARAMS [--no-store] set each parameter, then store (upload.h)
 *
 * Options: --base-id ID, --csv FILE (decoded signals), --log FILE (raw
 * frames in candump -L format), --to-trace FILE (IMU trace for
 * upright-replay from the raw-IMU frames), --duration S (live: stop after S
 * seconds), --idle-exit S (live: stop when no frame came for S seconds
 * after the first one), --rcvbuf BYTES (default 8 MB, 0 = kernel default), --table / --no-table, --quiet (no summary).
 * Output files are written as tools/common/out_file.h decides (a temporary
 * file renamed at the end, a device or FIFO in place, never the input log
 * or CSV). Live mode receives through hal/linux/can_socket.c.
 *
 * It counts lost frames (rolling-counter gaps), duplicated counters, bad
 * frames (wrong length, unknown id in the block, RTR, malformed log lines,
 * CAN FD), bus errors (CAN error frames), receive-queue overflows
 * (SO_RXQ_OVFL), vehicle-side refusals (UPR_Error) and stale messages (no
 * update within 3 cycle times). At exit it prints "canmon: key=value" lines
 * (see README.md). Exit status: 0, 1 on I/O errors, 2 on usage errors and
 * on malformed input of --from-csv ("FILE:LINE: what is wrong").
 */
#define _GNU_SOURCE
#include <errno.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>

#include "candump.h"
#include "ctl_supervisor.h"
#include "hal_linux.h"
#include "num_parse.h"
#include "out_file.h"
#include "tlm.h"
#include "fw_params.h"
#include "upload.h"

#define MAXMSG ((int)TLM_ID_BLOCK)
#define MAXSIG 16

typedef struct {
    const tlm_msg_desc_t *m;
    int seen;
    double first_t, last_t;
    uint8_t last_cnt;
    uint64_t frames, lost, dup, stale_events;
    int stale;
    double val[MAXSIG];
    double change_t; /* highlight until */
} msg_state_t;

typedef struct {
    uint32_t base;
    msg_state_t ms[MAXMSG];
    uint64_t frames, ours, foreign, bad, bad_len, bad_unknown, bad_rtr, bad_line, bad_fd;
    uint64_t bus_errors, bus_off, rx_overflow, vehicle_errors;
    uint32_t vehicle_error_count, last_err_reason, last_err_id;
    uint64_t param_resps; /* UPR_ParamResp frames */
    uint32_t last_param_id, last_param_status;
    uint64_t state_changes, fault_changes, missing_events;
    int have_sup;
    uint32_t sup_state, stop_reason, motors;
    int fault;
    double t0, now;
    int t0_set;
    /* outputs */
    FILE *csv, *log, *trace;
    const char *ifname;
    /* trace */
    uint64_t trace_rows, trace_incomplete, trace_discont;
    int trace_has_prev;
    uint32_t trace_prev_us;
    uint32_t trace_last_dt_us; /* last forward step of the IMU clock */
    uint64_t trace_t_us;       /* monotonic, 64-bit: no 71.6 min wall */
    int last_trace_seq;
} mon_t;

#define TRACE_WARN_MAX 10 /* discontinuity warnings printed; all are counted */

static volatile sig_atomic_t g_stop;
/* The first signal ends the capture in order (the outputs are committed);
 * a second one ends the process at once, leaving no temporary file. */
static void on_signal(int s)
{
    if (g_stop) {
        out_file_remove_temps();
        signal(s, SIG_DFL);
        raise(s);
    }
    g_stop = 1;
}

static void die_usage(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "upright-canmon: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\nusage: upright-canmon IFACE | --replay LOG | --from-csv CSV | --encode MSG SIG=V...\n"
                    "       [--base-id ID] [--csv FILE] [--log FILE] [--to-trace FILE] [--duration S]\n"
                    "       [--idle-exit S] [--rcvbuf BYTES] [--table|--no-table] [--quiet]   (--help)\n");
    va_end(ap);
    exit(2);
}

static double now_s(void)
{
    struct timeval tv;
    gettimeofday(&tv, NULL);
    return (double)tv.tv_sec + (double)tv.tv_usec * 1e-6;
}

/* The DBC's decimal factor/offset (the C table holds them as float: 0.001f
 * is not 0.001), recovered by rounding to 7 significant digits. */
static double dbc_decimal(float v)
{
    char b[32];
    snprintf(b, sizeof b, "%.7g", (double)v);
    return strtod(b, NULL);
}

static double sig_value(const tlm_sig_desc_t *s, const uint8_t *d)
{
    static double fac[256], offs[256];
    static int init;
    size_t ns;
    const tlm_sig_desc_t *all = tlm_sigs(&ns);
    if (!init) {
        for (size_t i = 0; i < ns && i < 256; i++) {
            fac[i] = dbc_decimal(all[i].factor);
            offs[i] = dbc_decimal(all[i].offset);
        }
        init = 1;
    }
    if (s->is_float) return (double)tlm_sig_get(s, d);
    size_t i = (size_t)(s - all);
    return (double)tlm_sig_get_int(s, d) * fac[i] + offs[i];
}

/* An integer count or id (factor 1, offset 0): printed and parsed exactly. */
static int sig_is_count(const tlm_sig_desc_t *s)
{
    return !s->is_float && s->factor == 1.0f && s->offset == 0.0f;
}

/* The values a signal can carry: counts exactly (integers of the field
 * width), scaled signals within [min, max] give or take half a step,
 * floats finite binary32. Checked before any value is cast to an integer. */
static int sig_value_ok(const tlm_sig_desc_t *s, double v)
{
    if (!isfinite(v)) return 0;
    if (s->is_float) return fabs(v) <= (double)FLT_MAX;
    if (sig_is_count(s)) {
        double lo = s->is_signed ? -ldexp(1.0, s->len - 1) : 0.0;
        double hi = s->is_signed ? ldexp(1.0, s->len - 1) - 1.0 : ldexp(1.0, s->len) - 1.0;
        return v >= lo && v <= hi && v == floor(v);
    }
    double half = 0.5 * (double)s->factor;
    return v >= (double)s->min - half && v <= (double)s->max + half;
}

/* ---------------------------------------------------------------- CSV */
static void csv_header(mon_t *mo)
{
    if (!mo->csv) return;
    fprintf(mo->csv, "t_s,id,msg");
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        for (size_t k = 0; k < m[i].n_sigs; k++) fprintf(mo->csv, ",%s.%s", m[i].name, tlm_msg_sig(&m[i], k)->name);
    }
    fputc('\n', mo->csv);
}

static void csv_row(mon_t *mo, double t, uint32_t id, const tlm_msg_desc_t *cur)
{
    if (!mo->csv) return;
    fprintf(mo->csv, "%.6f,0x%03X,%s", t, id, cur->name);
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        msg_state_t *st = &mo->ms[m[i].offset];
        for (size_t k = 0; k < m[i].n_sigs; k++) {
            if (!st->seen)
                fputc(',', mo->csv);
            else if (sig_is_count(tlm_msg_sig(&m[i], k)))
                fprintf(mo->csv, ",%.0f", st->val[k]); /* exact, all 32 bits */
            else
                fprintf(mo->csv, ",%.9g", st->val[k]);
        }
    }
    fputc('\n', mo->csv);
}

/* -------------------------------------------------------------- trace */
static int sig_index(const tlm_msg_desc_t *m, const char *name)
{
    for (size_t k = 0; k < m->n_sigs; k++)
        if (strcmp(tlm_msg_sig(m, k)->name, name) == 0) return (int)k;
    return -1;
}

static void trace_header(mon_t *mo)
{
    if (mo->trace) fprintf(mo->trace, "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,wheel_v,seq\n");
}

/* Called when an UPR_ImuTime frame has been decoded into mo->ms. Emits one
 * trace row when the gyro, accelerometer and magnetometer frames of the
 * same sample (same Seq) have arrived. */
static void trace_sample(mon_t *mo)
{
    if (!mo->trace) return;
    msg_state_t *tm = &mo->ms[TLM_OFF_IMU_TIME], *g = &mo->ms[TLM_OFF_IMU_GYRO];
    msg_state_t *a = &mo->ms[TLM_OFF_IMU_ACC], *mg = &mo->ms[TLM_OFF_IMU_MAG];
    int iseq = sig_index(tm->m, "Seq");
    double seq = tm->val[iseq];
    if (!g->seen || !a->seen || !mg->seen || g->val[sig_index(g->m, "Seq")] != seq ||
        a->val[sig_index(a->m, "Seq")] != seq || mg->val[sig_index(mg->m, "Seq")] != seq ||
        (int)seq == mo->last_trace_seq) {
        mo->trace_incomplete++;
        return;
    }
    mo->last_trace_seq = (int)seq; /* 0..4095: decoded or checked by sig_value_ok */
    uint32_t us = (uint32_t)tm->val[sig_index(tm->m, "TimeUs")];
    if (!mo->trace_has_prev) {
        mo->trace_t_us = 0;
        mo->trace_has_prev = 1;
    } else {
        uint32_t d = us - mo->trace_prev_us; /* modulo 2^32: a wrap is a small forward step */
        if (d < 0x80000000u) {
            mo->trace_t_us += d;
            if (d > 0u) mo->trace_last_dt_us = d;
        } else {
            /* The clock went back by 2^32 - d us: an IMU reset or a glitch,
             * not a wrap. The trace's time stays monotonic: it continues
             * by the last sample interval. */
            mo->trace_discont++;
            if (mo->trace_discont <= TRACE_WARN_MAX) {
                fprintf(stderr,
                        "upright-canmon: warning: IMU clock stepped back by %u us (%u -> %u) at Seq %d: "
                        "reset or glitch, trace time continues by %u us%s\n",
                        0u - d, mo->trace_prev_us, us, (int)seq, mo->trace_last_dt_us,
                        mo->trace_discont == TRACE_WARN_MAX ? " (further warnings only counted)" : "");
            }
            mo->trace_t_us += mo->trace_last_dt_us;
        }
    }
    mo->trace_prev_us = us;
    int magv = tm->val[sig_index(tm->m, "MagValid")] != 0.0;
    fprintf(mo->trace, "%.6f", (double)mo->trace_t_us * 1e-6);
    for (int k = 0; k < 3; k++) fprintf(mo->trace, ",%.9g", g->val[k]);
    for (int k = 0; k < 3; k++) fprintf(mo->trace, ",%.9g", a->val[k]);
    for (int k = 0; k < 3; k++) {
        if (magv)
            fprintf(mo->trace, ",%.9g", mg->val[k]);
        else
            fprintf(mo->trace, ",nan");
    }
    /* the wheel speed the fusion got with this sample (nan: none) */
    if (tm->val[sig_index(tm->m, "WheelVValid")] != 0.0)
        fprintf(mo->trace, ",%.9g", tm->val[sig_index(tm->m, "WheelV")]);
    else
        fprintf(mo->trace, ",nan");
    fprintf(mo->trace, ",%d\n", (int)seq);
    mo->trace_rows++;
}

/* -------------------------------------------------------------- decode */
static void check_stale(mon_t *mo, double t)
{
    for (uint32_t off = 0; off < MAXMSG; off++) {
        msg_state_t *st = &mo->ms[off];
        if (!st->m || st->m->cycle_ms == 0u || st->m->dir != TLM_DIR_FROM_VEHICLE) continue;
        double lim = 3.0 * (double)st->m->cycle_ms * 1e-3;
        int stale;
        if (st->seen)
            stale = (t - st->last_t) > lim;
        else
            stale = st->m->default_on && mo->t0_set && (t - mo->t0) > lim;
        if (stale && !st->stale) {
            if (st->seen)
                st->stale_events++;
            else
                mo->missing_events++;
        }
        st->stale = stale;
    }
}

static void log_frame(mon_t *mo, double t, uint32_t canid, uint8_t len, const uint8_t *d)
{
    if (!mo->log) return;
    char line[128];
    int n = candump_format_line(line, sizeof line, t, mo->ifname, canid, len, d);
    if (n > 0) fwrite(line, 1, (size_t)n, mo->log);
}

/* One frame. canid in SocketCAN form (CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG). */
static void on_frame(mon_t *mo, double t, uint32_t canid, uint8_t len, const uint8_t *d)
{
    if (!mo->t0_set) {
        mo->t0 = t;
        mo->t0_set = 1;
    }
    mo->now = t;
    mo->frames++;
    log_frame(mo, t, canid, len, d);
    if (canid & CAN_ERR_FLAG) {
        mo->bus_errors++;
        if (canid & CAN_ERR_BUSOFF) mo->bus_off++;
        check_stale(mo, t);
        return;
    }
    uint32_t id = canid & (canid & CAN_EFF_FLAG ? CAN_EFF_MASK : CAN_SFF_MASK);
    if ((canid & CAN_EFF_FLAG) || id < mo->base || id >= mo->base + TLM_ID_BLOCK) {
        mo->foreign++;
        check_stale(mo, t);
        return;
    }
    mo->ours++;
    uint32_t off = id - mo->base;
    msg_state_t *st = &mo->ms[off];
    if (!st->m) {
        mo->bad++;
        mo->bad_unknown++;
        return;
    }
    if (canid & CAN_RTR_FLAG) {
        mo->bad++;
        mo->bad_rtr++;
        return;
    }
    if (len != st->m->dlc) {
        mo->bad++;
        mo->bad_len++;
        return;
    }
    for (size_t k = 0; k < st->m->n_sigs && k < MAXSIG; k++) st->val[k] = sig_value(tlm_msg_sig(st->m, k), d);
    uint8_t cnt = (uint8_t)st->val[st->m->counter_sig];
    if (st->seen) {
        uint8_t gap = (uint8_t)((cnt - st->last_cnt - 1u) & 15u);
        if (gap == 15u)
            st->dup++;
        else
            st->lost += gap;
    } else {
        st->first_t = t;
    }
    st->seen = 1;
    st->last_cnt = cnt;
    st->last_t = t;
    st->frames++;
    if (off == TLM_OFF_SUPERVISOR) {
        uint32_t s = (uint32_t)st->val[0], r = (uint32_t)st->val[1], mot = (uint32_t)st->val[2];
        if (mo->have_sup && (s != mo->sup_state || r != mo->stop_reason || mot != mo->motors)) {
            mo->state_changes++;
            st->change_t = t + 2.0;
        }
        mo->have_sup = 1;
        mo->sup_state = s;
        mo->stop_reason = r;
        mo->motors = mot;
    } else if (off == TLM_OFF_FUSION) {
        int f = st->val[sig_index(st->m, "FlagFault")] != 0.0;
        if (f != mo->fault) {
            mo->fault_changes++;
            st->change_t = t + 2.0;
        }
        mo->fault = f;
    } else if (off == TLM_OFF_ERROR) {
        mo->vehicle_errors++;
        mo->last_err_reason = (uint32_t)st->val[0];
        mo->last_err_id = (uint32_t)st->val[3];
        mo->vehicle_error_count = (uint32_t)st->val[4];
        st->change_t = t + 2.0;
    } else if (off == TLM_OFF_PARAM_RESP) {
        mo->param_resps++;
        mo->last_param_id = (uint32_t)st->val[2];
        mo->last_param_status = (uint32_t)st->val[3];
        st->change_t = t + 2.0;
    }
    csv_row(mo, t, id, st->m);
    if (off == TLM_OFF_IMU_TIME) trace_sample(mo);
    check_stale(mo, t);
}

/* -------------------------------------------------------------- table */
/* UPR_ParamResp.ParamStatus by name (the DBC's value table) */
static const char *status_name(uint32_t code)
{
    const char *s = code <= 255u ? fw_param_status_name(code) : NULL;
    return s ? s : "?";
}

static uint64_t total_lost(const mon_t *mo)
{
    uint64_t n = 0;
    for (int i = 0; i < MAXMSG; i++) n += mo->ms[i].lost;
    return n;
}

static void draw_table(mon_t *mo, int first)
{
    const char *R = "\033[0m", *RED = "\033[1;31m", *YEL = "\033[1;33m", *DIM = "\033[2m";
    if (first) printf("\033[2J");
    printf("\033[H");
    printf("upright-canmon %s  base 0x%03X  t=%.1f s  frames %" PRIu64 "  lost %s%" PRIu64 "%s  bad %s%" PRIu64 "%s"
           "  bus errors %s%" PRIu64 "%s  overflows %s%" PRIu64 "%s\033[K\n",
           mo->ifname, mo->base, mo->t0_set ? mo->now - mo->t0 : 0.0, mo->frames, total_lost(mo) ? RED : "",
           total_lost(mo), R, mo->bad ? RED : "", mo->bad, R, mo->bus_errors ? RED : "", mo->bus_errors, R,
           mo->rx_overflow ? RED : "", mo->rx_overflow, R);
    const char *hl = (mo->stop_reason || mo->fault) ? RED : "";
    printf("%ssupervisor %s (%u)  stop reason %s (%u)  motors %s  fusion fault %d  state changes %" PRIu64
           "  vehicle refusals %u%s\033[K\n\033[K\n",
           hl, mo->have_sup ? ctl_sup_state_name(mo->sup_state) : "-", mo->sup_state,
           ctl_sup_reason_name(mo->stop_reason), mo->stop_reason, mo->motors ? "ON" : "off", mo->fault,
           mo->state_changes, mo->vehicle_error_count, R);
    printf("%-17s %5s %8s %7s %6s %5s  signals\033[K\n", "message", "id", "frames", "Hz", "lost", "stale");
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        msg_state_t *st = &mo->ms[m[i].offset];
        if (!st->seen && !(m[i].default_on && m[i].dir == TLM_DIR_FROM_VEHICLE && m[i].cycle_ms)) continue;
        double span = st->last_t - st->first_t;
        double hz = (st->frames > 1 && span > 0.0) ? (double)(st->frames - 1) / span : 0.0;
        const char *c = st->stale ? RED : (st->change_t > mo->now) ? YEL : (!st->seen ? DIM : "");
        printf("%s%-17s 0x%03X %8" PRIu64 " %7.1f %6" PRIu64 " %5s ", c, m[i].name, mo->base + m[i].offset, st->frames,
               hz, st->lost, st->stale ? "STALE" : (st->seen ? "" : "none"));
        int flags_shown = 0;
        for (size_t k = 0; st->seen && k < m[i].n_sigs; k++) {
            const tlm_sig_desc_t *sd = tlm_msg_sig(&m[i], k);
            if (k == m[i].counter_sig) continue;
            if (strncmp(sd->name, "Flag", 4) == 0) { /* fusion flags: list the set ones */
                if (!flags_shown) printf(" Flags=");
                if (st->val[k] != 0.0)
                    printf("%s%s", flags_shown == 2 ? "," : "", sd->name + 4), flags_shown = 2;
                else if (!flags_shown)
                    flags_shown = 1;
                continue;
            }
            if (m[i].offset == TLM_OFF_PARAM_RESP && strcmp(sd->name, "ParamStatus") == 0) { /* why, by name */
                printf(" %s=%.0f(%s)", sd->name, st->val[k], status_name((uint32_t)st->val[k]));
                continue;
            }
            if (!sd->is_float && sd->factor == 1.0f && sd->offset == 0.0f)
                printf(" %s=%.0f", sd->name, st->val[k]);
            else
                printf(" %s=%.4g", sd->name, st->val[k]);
        }
        printf("%s\033[K\n", R);
    }
    printf("\033[J");
    fflush(stdout);
}

static void summary(const mon_t *mo)
{
    printf("canmon: frames=%" PRIu64 " ours=%" PRIu64 " foreign=%" PRIu64 " lost=%" PRIu64 " bad=%" PRIu64
           " bus_errors=%" PRIu64 " bus_off=%" PRIu64 " rx_overflow=%" PRIu64 "\n",
           mo->frames, mo->ours, mo->foreign, total_lost(mo), mo->bad, mo->bus_errors, mo->bus_off, mo->rx_overflow);
    uint64_t dup = 0, stale = 0;
    int stale_now = 0;
    for (int i = 0; i < MAXMSG; i++) {
        dup += mo->ms[i].dup;
        stale += mo->ms[i].stale_events;
        stale_now += mo->ms[i].stale;
    }
    printf("canmon: bad_length=%" PRIu64 " bad_unknown_id=%" PRIu64 " bad_rtr=%" PRIu64 " bad_line=%" PRIu64
           " bad_fd=%" PRIu64 " duplicates=%" PRIu64 " stale_events=%" PRIu64 " stale_now=%d missing=%" PRIu64 "\n",
           mo->bad_len, mo->bad_unknown, mo->bad_rtr, mo->bad_line, mo->bad_fd, dup, stale, stale_now,
           mo->missing_events);
    printf("canmon: vehicle_errors=%" PRIu64 " vehicle_error_count=%u last_error_reason=%u last_error_id=%u"
           " state_changes=%" PRIu64 " fault_changes=%" PRIu64 " trace_rows=%" PRIu64 " trace_discontinuities=%" PRIu64
           "\n",
           mo->vehicle_errors, mo->vehicle_error_count, mo->last_err_reason, mo->last_err_id, mo->state_changes,
           mo->fault_changes, mo->trace_rows, mo->trace_discont);
    printf("canmon: param_resps=%" PRIu64 " last_param_id=%u last_param_status=%u last_param_status_name=%s\n",
           mo->param_resps, mo->last_param_id, mo->last_param_status,
           mo->param_resps ? status_name(mo->last_param_status) : "-");
    printf("canmon: sup_state=%d sup_state_name=%s stop_reason=%u stop_reason_name=%s motors=%u\n",
           mo->have_sup ? (int)mo->sup_state : -1, mo->have_sup ? ctl_sup_state_name(mo->sup_state) : "-",
           mo->stop_reason, ctl_sup_reason_name(mo->stop_reason), mo->motors);
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        const msg_state_t *st = &mo->ms[m[i].offset];
        if (!st->seen) continue;
        double span = st->last_t - st->first_t;
        printf("canmon: msg=%s frames=%" PRIu64 " lost=%" PRIu64 " duplicates=%" PRIu64 " stale_events=%" PRIu64
               " hz=%.2f\n",
               m[i].name, st->frames, st->lost, st->dup, st->stale_events,
               (st->frames > 1 && span > 0.0) ? (double)(st->frames - 1) / span : 0.0);
    }
}

/* ------------------------------------------------------------- replay */
#define LOG_LINE_MAX 512 /* a candump -L line is at most ~60 bytes */

static int run_replay(mon_t *mo, const char *path, int table)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    char line[LOG_LINE_MAX];
    size_t len;
    int lr;
    while (!g_stop && (lr = candump_read_line(f, line, sizeof line, &len)) != CANDUMP_LINE_EOF) {
        if (lr != CANDUMP_LINE_OK) { /* overlong, or split by a NUL: one bad line, never a frame */
            mo->bad++;
            mo->bad_line++;
            continue;
        }
        if (line[0] == '\0' || line[0] == '#') continue;
        double t;
        uint32_t id;
        uint8_t n, d[8] = {0};
        int r = candump_parse_line(line, &t, &id, &n, d);
        if (r == -2) {
            mo->bad++;
            mo->bad_fd++;
            continue;
        }
        if (r != 0) {
            mo->bad++;
            mo->bad_line++;
            continue;
        }
        on_frame(mo, t, id, n, d);
    }
    int rc = ferror(f) ? 1 : 0;
    if (rc) fprintf(stderr, "upright-canmon: %s: read error\n", path);
    if (f != stdin) fclose(f);
    if (table) draw_table(mo, 1);
    return rc;
}

/* --------------------------------------------------------------- live */
static int g_rcvbuf = 8 * 1024 * 1024; /* --rcvbuf; 0 = kernel default */
static hal_linux_can_t g_can;

/* The Linux HAL's SocketCAN socket (hal/linux/can_socket.c): non-blocking,
 * error frames, SO_RXQ_OVFL, SO_TIMESTAMP, the receive buffer. */
static int open_can(const char *ifname, int quiet_info)
{
    int rcv = g_rcvbuf > 0 ? g_rcvbuf : HAL_LINUX_CAN_RCVBUF_KERNEL;
    if (hal_linux_can_open(&g_can, ifname, rcv, 0) != HAL_OK) {
        return -1; /* the HAL said why on stderr */
    }
    if (!quiet_info) {
        fprintf(stderr, "upright-canmon: listening on %s (receive buffer %d bytes)\n", ifname, g_can.rcvbuf);
    }
    return 0;
}

/* Sends the frames of a candump -L log to IFACE, paced by the log's
 * timestamps (or as fast as the socket takes them with fast). Bad lines
 * (malformed, overlong, split by a NUL) and error frames are skipped and
 * counted. */
static int run_play(mon_t *mo, const char *ifname, const char *path, int fast)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    if (open_can(ifname, 1) != 0) {
        fclose(f);
        return 1;
    }
    char line[LOG_LINE_MAX];
    size_t llen;
    int lr;
    double t_first = -1.0, wall0 = now_s();
    uint64_t sent = 0, failed = 0;
    while (!g_stop && (lr = candump_read_line(f, line, sizeof line, &llen)) != CANDUMP_LINE_EOF) {
        double t;
        uint32_t id;
        uint8_t len, d[8] = {0};
        int r = lr == CANDUMP_LINE_OK ? candump_parse_line(line, &t, &id, &len, d) : -1;
        if (r != 0 || (id & CAN_ERR_FLAG)) {
            mo->bad++;
            mo->bad_line += (r != 0);
            continue;
        }
        if (t_first < 0.0) t_first = t;
        if (!fast) {
            double wait = (t - t_first) - (now_s() - wall0);
            if (wait > 0.0) {
                if (wait > 3600.0) wait = 3600.0; /* a jump in the log's clock: at most an hour at a time */
                struct timespec ts = {(time_t)wait, (long)((wait - floor(wait)) * 1e9)};
                nanosleep(&ts, NULL);
            }
        }
        struct can_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = id;
        cf.can_dlc = len;
        memcpy(cf.data, d, len);
        int tries = 0;
        for (;;) {
            if (write(g_can.fd, &cf, sizeof cf) == (ssize_t)sizeof cf) {
                sent++;
                break;
            }
            if ((errno != ENOBUFS && errno != EAGAIN && errno != EINTR) || ++tries > 1000) {
                failed++;
                break;
            }
            struct timespec ts = {0, 200000};
            nanosleep(&ts, NULL);
        }
    }
    fclose(f);
    hal_linux_can_close(&g_can);
    printf("canmon: played=%" PRIu64 " send_failed=%" PRIu64 " skipped=%" PRIu64 "\n", sent, failed, mo->bad);
    return failed ? 1 : 0;
}

/* --upload's link (upload.h) on the HAL's socket: the same receive code as
 * the live monitor and the firmware. */
static int hal_link_send(void *ctx, const hal_can_frame_t *f)
{
    hal_status_t st;
    int tries = 0;
    while ((st = hal_linux_can_send(ctx, f)) == HAL_E_AGAIN && ++tries < 1000) {
        struct timespec ts = {0, 200000}; /* queue full: wait for the bus */
        nanosleep(&ts, NULL);
    }
    return st == HAL_OK ? 0 : -1;
}

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static uint32_t hal_link_now_ms(void *ctx)
{
    (void)ctx;
    return (uint32_t)(mono_ns() / 1000000);
}

/* 1 a data frame (extended ids marked as no answer), 0 none within
 * timeout_ms (error and remote frames are skipped), -1 error. */
static int hal_link_recv(void *ctx, hal_can_frame_t *f, int timeout_ms)
{
    hal_linux_can_t *c = ctx;
    int64_t end = mono_ns() + (int64_t)(timeout_ms > 0 ? timeout_ms : 0) * 1000000;
    for (;;) {
        hal_status_t st = hal_linux_can_recv(c, f);
        if (st == HAL_OK) {
            if (f->id & HAL_CAN_EFF) f->id = 0xFFFFFFFFu;
            return 1;
        }
        if (st != HAL_E_AGAIN) return -1;
        int64_t left = end - mono_ns();
        if (left <= 0) return 0;
        struct pollfd p = {c->fd, POLLIN, 0};
        if (poll(&p, 1, (int)(left / 1000000) + 1) < 0 && errno != EINTR) return -1;
    }
}

static int run_live(mon_t *mo, const char *ifname, double duration, double idle_exit, int table)
{
    if (open_can(ifname, table) != 0) return 1;
    double start = now_s(), last_draw = 0.0, last_rx = start;
    if (table) draw_table(mo, 1);
    while (!g_stop) {
        double t_now = now_s();
        if (duration > 0.0 && t_now - start >= duration) break;
        if (idle_exit > 0.0 && mo->frames > 0 && t_now - last_rx >= idle_exit) break;
        struct pollfd pfd = {g_can.fd, POLLIN, 0};
        int pr = poll(&pfd, 1, 100);
        if (pr < 0 && errno != EINTR) {
            fprintf(stderr, "upright-canmon: poll: %s\n", strerror(errno));
            break;
        }
        while (pr > 0) {
            hal_linux_can_rx_t rx;
            hal_status_t st = hal_linux_can_recv_any(&g_can, &rx);
            if (st == HAL_E_AGAIN) break;
            if (st != HAL_OK) {
                fprintf(stderr, "upright-canmon: %s: receive failed (%s)\n", ifname,
                        st == HAL_E_BUS ? "interface down" : "I/O error");
                g_stop = 1;
                break;
            }
            /* the socket's drop counter since it was opened (sk_drops), as of this frame */
            mo->rx_overflow = g_can.rx_overflows;
            if (rx.not_classic) { /* CAN FD or short read */
                mo->bad++;
                mo->bad_fd++;
                continue;
            }
            double t = rx.t_us >= 0 ? (double)rx.t_us * 1e-6 : now_s();
            on_frame(mo, t, rx.can_id, rx.len, rx.data);
            last_rx = now_s();
        }
        t_now = now_s();
        mo->now = t_now;
        check_stale(mo, t_now);
        if (t_now - last_draw >= 0.1) {
            if (table) draw_table(mo, 0);
            /* keep the files current: a killed monitor loses at most 0.1 s */
            if (mo->csv) fflush(mo->csv);
            if (mo->log) fflush(mo->log);
            if (mo->trace) fflush(mo->trace);
            last_draw = t_now;
        }
    }
    hal_linux_can_close(&g_can);
    return 0;
}

/* ------------------------------------------------------ CSV -> trace */
static int split_csv(char *line, char **f, int max)
{
    int n = 0;
    char *p = line;
    for (;;) {
        if (n >= max) return -1;
        f[n++] = p;
        char *c = strchr(p, ',');
        if (!c) break;
        *c = '\0';
        p = c + 1;
    }
    char *nl = strpbrk(f[n - 1], "\r\n");
    if (nl) *nl = '\0';
    return n;
}

#define CSV_LINE_MAX 65536
#define CSV_COLS_MAX 512

/* --from-csv: 0, 1 (cannot read the file) or 2 (malformed: FILE:LINE: what). */
static int run_from_csv(mon_t *mo, const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    static char line[CSV_LINE_MAX];
    static char *fld[CSV_COLS_MAX];
    int col[MAXMSG][MAXSIG];
    int col_msg = -1;
    int rc = 0;
    unsigned long ln = 1;
    size_t len;
    for (int i = 0; i < MAXMSG; i++)
        for (int k = 0; k < MAXSIG; k++) col[i][k] = -1;
    int lr = candump_read_line(f, line, sizeof line, &len);
    int nh = lr == CANDUMP_LINE_OK ? split_csv(line, fld, CSV_COLS_MAX) : 0;
    if (lr == CANDUMP_LINE_EOF) {
        fprintf(stderr, "upright-canmon: %s:1: empty file\n", path);
        rc = 2;
    } else if (lr != CANDUMP_LINE_OK || nh < 0) {
        fprintf(stderr, "upright-canmon: %s:1: %s\n", path,
                lr == CANDUMP_LINE_LONG  ? "header longer than 65535 bytes"
                : lr == CANDUMP_LINE_NUL ? "NUL byte in the header (not a text file?)"
                                         : "header has more than 512 columns");
        rc = 2;
    }
    for (int c = 0; rc == 0 && c < nh; c++) {
        if (strcmp(fld[c], "msg") == 0) col_msg = c;
        char *dot = strchr(fld[c], '.');
        if (!dot) continue;
        *dot = '\0';
        size_t n;
        const tlm_msg_desc_t *m = tlm_msgs(&n);
        for (size_t i = 0; i < n; i++) {
            if (strcmp(m[i].name, fld[c]) != 0) continue;
            int k = sig_index(&m[i], dot + 1);
            if (k >= 0) col[m[i].offset][k] = c;
        }
    }
    const uint32_t imu[4] = {TLM_OFF_IMU_TIME, TLM_OFF_IMU_GYRO, TLM_OFF_IMU_ACC, TLM_OFF_IMU_MAG};
    for (int j = 0; rc == 0 && j < 4; j++) {
        const tlm_msg_desc_t *m = tlm_msg_by_offset(imu[j]);
        for (size_t k = 0; k < m->n_sigs; k++) {
            if (col[imu[j]][k] < 0) {
                fprintf(stderr, "upright-canmon: %s:1: no column %s.%s (not an upright-canmon CSV?)\n", path, m->name,
                        tlm_msg_sig(m, k)->name);
                rc = 2;
                break;
            }
        }
    }
    if (rc == 0 && col_msg < 0) {
        fprintf(stderr, "upright-canmon: %s:1: no column msg\n", path);
        rc = 2;
    }
    while (rc == 0 && (lr = candump_read_line(f, line, sizeof line, &len)) != CANDUMP_LINE_EOF) {
        ln++;
        if (lr != CANDUMP_LINE_OK) {
            fprintf(stderr, "upright-canmon: %s:%lu: %s\n", path, ln,
                    lr == CANDUMP_LINE_LONG ? "line longer than 65535 bytes"
                                            : "NUL byte in the line (not a text file?)");
            rc = 2;
            break;
        }
        int n = split_csv(line, fld, CSV_COLS_MAX);
        if (n != nh) {
            fprintf(stderr, "upright-canmon: %s:%lu: %d fields, the header has %d\n", path, ln, n, nh);
            rc = 2;
            break;
        }
        if (strcmp(fld[col_msg], "UPR_ImuTime") != 0) continue;
        int ok = 1;
        for (int j = 0; j < 4 && ok && rc == 0; j++) {
            msg_state_t *st = &mo->ms[imu[j]];
            st->seen = 1;
            for (size_t k = 0; k < st->m->n_sigs; k++) {
                const char *v = fld[col[imu[j]][k]];
                const tlm_sig_desc_t *sd = tlm_msg_sig(st->m, k);
                if (!*v) {
                    ok = 0;
                    break;
                } /* not seen yet: sample incomplete */
                double x;
                int nr = num_parse_double(v, -DBL_MAX, DBL_MAX, &x);
                if (nr != NUM_OK || !sig_value_ok(sd, x)) {
                    fprintf(stderr, "upright-canmon: %s:%lu: %s.%s = '%.40s': %s\n", path, ln, st->m->name, sd->name, v,
                            nr != NUM_OK       ? num_parse_what(nr)
                            : sig_is_count(sd) ? "not an integer of the signal's width"
                                               : "outside the signal's range");
                    rc = 2;
                    break;
                }
                st->val[k] = x;
            }
        }
        if (rc != 0) break;
        if (ok)
            trace_sample(mo);
        else
            mo->trace_incomplete++;
    }
    if (rc == 0 && ferror(f)) {
        fprintf(stderr, "upright-canmon: %s: read error\n", path);
        rc = 1;
    }
    fclose(f);
    return rc;
}

/* ------------------------------------------------------------- encode */
static int run_encode(uint32_t base, int argc, char **argv, int i)
{
    if (i >= argc) die_usage("--encode needs a message name");
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n), *msg = NULL;
    for (size_t k = 0; k < n; k++)
        if (strcmp(m[k].name, argv[i]) == 0 || strcmp(m[k].name + 4, argv[i]) == 0) msg = &m[k];
    if (!msg) die_usage("unknown message '%s'", argv[i]);
    uint8_t d[8] = {0};
    int key_given = 0;
    if (msg->offset == TLM_OFF_CMD_STOP) tlm_sig_put_raw(tlm_msg_sig(msg, 0), TLM_STOP_KEY, d);
    for (i++; i < argc; i++) {
        char *eq = strchr(argv[i], '=');
        if (!eq) die_usage("expected SIGNAL=VALUE, got '%s'", argv[i]);
        *eq = '\0';
        int k = sig_index(msg, argv[i]);
        if (k < 0) die_usage("%s has no signal '%s'", msg->name, argv[i]);
        const tlm_sig_desc_t *s = tlm_msg_sig(msg, (size_t)k);
        double v;
        int nr = num_parse_double(eq + 1, -DBL_MAX, DBL_MAX, &v);
        if (nr != NUM_OK) die_usage("%s.%s: bad value '%s' (%s)", msg->name, s->name, eq + 1, num_parse_what(nr));
        if (s->is_float) {
            if (!sig_value_ok(s, v)) die_usage("%s.%s=%s is not a finite binary32 value", msg->name, s->name, eq + 1);
            (void)tlm_sig_put(s, (float)v, d);
        } else if (sig_is_count(s)) {
            if (!sig_value_ok(s, v)) {
                die_usage("%s.%s=%s: not an integer in [%g, %g]", msg->name, s->name, eq + 1, (double)s->min,
                          (double)s->max);
            }
            if (v < (double)s->min || v > (double)s->max) {
                die_usage("%s.%s=%g outside [%g, %g]", msg->name, s->name, v, (double)s->min, (double)s->max);
            }
            tlm_sig_put_raw(s, (uint32_t)(int64_t)v, d); /* exact for every width */
        } else {
            if (v < (double)s->min - 1e-9 || v > (double)s->max + 1e-9) {
                die_usage("%s.%s=%g outside [%g, %g]", msg->name, s->name, v, (double)s->min, (double)s->max);
            }
            (void)tlm_sig_put(s, (float)v, d);
        }
        key_given |= strstr(s->name, "Key") != NULL;
    }
    /* keyed commands: the key over id and payload (tlm.h), unless given */
    hal_can_frame_t kf = {base + msg->offset, msg->dlc, {0}};
    memcpy(kf.data, d, sizeof d);
    if (!key_given && tlm_cmd_seal(&kf, base) == 0) memcpy(d, kf.data, sizeof d);
    printf("%03X#", base + msg->offset);
    for (uint8_t b = 0; b < msg->dlc; b++) printf("%02X", d[b]);
    printf("\n");
    return 0;
}

/* --------------------------------------------------------------- main */
static const char k_help[] =
    "usage: upright-canmon IFACE [options]              live monitor on a SocketCAN interface\n"
    "       upright-canmon --replay LOG|- [options]      a candump -L log, no hardware\n"
    "       upright-canmon --from-csv CSV --to-trace TRACE\n"
    "       upright-canmon --encode MSG SIG=VALUE...      print a cansend frame\n"
    "       upright-canmon IFACE --play LOG [--fast]      send a candump -L log to IFACE\n"
    "options:\n"
    "  --base-id ID       telemetry base id (multiple of 0x20, <= 0x7E0; before --encode)\n"
    "  --csv FILE         decoded signals, one row per frame\n"
    "  --log FILE         raw frames in candump -L format\n"
    "  --to-trace FILE    IMU trace for upright-replay from the raw-IMU frames\n"
    "  --duration S       live: stop after S seconds\n"
    "  --idle-exit S      live: stop S seconds after the last frame\n"
    "  --rcvbuf BYTES     live: receive buffer (default 8 MB, 0 = the kernel's default)\n"
    "  --table/--no-table the live table (default: when stdout is a terminal)\n"
    "  --quiet            no summary\n"
    "output files (--csv, --log, --to-trace; '-' = stdout):\n"
    "  a file is written to FILE.tmp-XXXXXX in its folder and renamed over FILE at\n"
    "  the end (live capture and --replay: also after Ctrl-C; --from-csv: only on\n"
    "  success, an error leaves FILE as it was); a device or FIFO (/dev/null,\n"
    "  /dev/stdout, a named pipe) is written in place. Refused (exit 2): the input\n"
    "  log or CSV itself (same inode, whatever the name), one file for two outputs,\n"
    "  a symlink to a file, a directory.\n"
    "exit status: 0 ok, 1 I/O error, 2 usage error or malformed --from-csv input\n"
    "(FILE:LINE: what is wrong). See tools/canmon/README.md.\n";

/* Opens an output through out_file.h; exits 2 (refused) or 1 (I/O). */
static FILE *open_out(out_file_t *o, const char *opt, const char *path, const char *input)
{
    const char *inputs[1] = {input};
    int rc = out_file_open(o, path, inputs, input != NULL ? 1 : 0);
    if (rc != OUT_FILE_OK) {
        fprintf(stderr, "upright-canmon: %s %s\n", opt, out_file_error(o));
        out_file_remove_temps();
        exit(rc == OUT_FILE_REFUSED ? 2 : 1);
    }
    return o->fp;
}

static double opt_seconds(const char *opt, const char *v)
{
    double x;
    int rc = num_parse_double(v, 0.0, 1e9, &x);
    if (rc != NUM_OK || !(x > 0.0))
        die_usage("bad %s '%s' (seconds, > 0, <= 1e9: %s)", opt, v, rc != NUM_OK ? num_parse_what(rc) : "out of range");
    return x;
}

int main(int argc, char **argv)
{
    static mon_t mo;
    static out_file_t out_csv, out_log, out_trace;
    const char *iface = NULL, *replay = NULL, *from_csv = NULL, *csv = NULL, *log = NULL, *trace = NULL;
    const char *play = NULL, *upload = NULL;
    int fast = 0, upload_store = 1;
    double duration = 0.0, idle_exit = 0.0;
    int table = -1, quiet = 0;
    mo.base = TLM_BASE_ID_DEFAULT;
    mo.last_trace_seq = -1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
#define NEXT() (i + 1 < argc ? argv[++i] : (die_usage("%s needs a value", a), (char *)NULL))
        if (strcmp(a, "--replay") == 0)
            replay = NEXT();
        else if (strcmp(a, "--from-csv") == 0)
            from_csv = NEXT();
        else if (strcmp(a, "--play") == 0)
            play = NEXT();
        else if (strcmp(a, "--fast") == 0)
            fast = 1;
        else if (strcmp(a, "--upload") == 0)
            upload = NEXT();
        else if (strcmp(a, "--no-store") == 0)
            upload_store = 0;
        else if (strcmp(a, "--csv") == 0)
            csv = NEXT();
        else if (strcmp(a, "--log") == 0)
            log = NEXT();
        else if (strcmp(a, "--to-trace") == 0)
            trace = NEXT();
        else if (strcmp(a, "--duration") == 0)
            duration = opt_seconds(a, NEXT());
        else if (strcmp(a, "--idle-exit") == 0)
            idle_exit = opt_seconds(a, NEXT());
        else if (strcmp(a, "--rcvbuf") == 0) {
            const char *v = NEXT();
            uint64_t b;
            int rc = num_parse_u64(v, 0, 256u * 1024u * 1024u, &b);
            if (rc != NUM_OK) die_usage("bad --rcvbuf '%s' (bytes, 0..268435456: %s)", v, num_parse_what(rc));
            g_rcvbuf = (int)b;
        } else if (strcmp(a, "--base-id") == 0) {
            const char *v = NEXT();
            uint64_t b;
            if (num_parse_u64(v, 0, 0x7E0, &b) != NUM_OK || b % TLM_ID_BLOCK) {
                die_usage("--base-id must be a multiple of 0x20 up to 0x7E0, not '%s'", v);
            }
            mo.base = (uint32_t)b;
        } else if (strcmp(a, "--table") == 0)
            table = 1;
        else if (strcmp(a, "--no-table") == 0)
            table = 0;
        else if (strcmp(a, "--quiet") == 0)
            quiet = 1;
        else if (strcmp(a, "--encode") == 0)
            return run_encode(mo.base, argc, argv, i + 1);
        else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            fputs(k_help, stdout);
            return 0;
        } else if (a[0] == '-' && a[1])
            die_usage("unknown option '%s'", a);
        else if (!iface)
            iface = a;
        else
            die_usage("more than one interface");
#undef NEXT
    }
    if (upload) {
        if (!iface || play || replay || from_csv) die_usage("--upload needs an interface, and nothing else to do");
        if (open_can(iface, 1) != 0) return 1;
        const canmon_link_t link = {hal_link_send, hal_link_recv, hal_link_now_ms, &g_can};
        int rc = canmon_upload(&link, mo.base, upload, upload_store, stdout);
        hal_linux_can_close(&g_can);
        return rc;
    }
    if (play) {
        if (!iface) die_usage("--play needs an interface");
        signal(SIGINT, on_signal);
        signal(SIGTERM, on_signal);
        return run_play(&mo, iface, play, fast);
    }
    int sources = (iface != NULL) + (replay != NULL) + (from_csv != NULL);
    if (sources != 1) die_usage("give exactly one of IFACE, --replay LOG, --from-csv CSV");
    if (from_csv && !trace) die_usage("--from-csv needs --to-trace FILE");
    for (uint32_t off = 0; off < MAXMSG; off++) mo.ms[off].m = tlm_msg_by_offset(off);
    mo.ifname = iface ? iface : "can0";
    const char *input = replay ? replay : from_csv;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGHUP, on_signal);
    if (csv) mo.csv = open_out(&out_csv, "--csv", csv, input);
    if (log) mo.log = open_out(&out_log, "--log", log, input);
    if (trace) mo.trace = open_out(&out_trace, "--to-trace", trace, input);
    csv_header(&mo);
    trace_header(&mo);
    int rc;
    if (from_csv)
        rc = run_from_csv(&mo, from_csv);
    else if (replay)
        rc = run_replay(&mo, replay, table == 1);
    else
        rc = run_live(&mo, iface, duration, idle_exit, table < 0 ? isatty(1) : table);
    if (table == 1 || (table < 0 && iface && isatty(1))) printf("\n");
    /* What was captured live is kept whatever ended the capture; a replay
     * or a CSV conversion that failed leaves the outputs as they were. */
    int keep = rc == 0 || iface != NULL;
    out_file_t *outs[3] = {&out_csv, &out_log, &out_trace};
    for (int k = 0; k < 3; k++) {
        if (outs[k]->kind == 0) continue;
        if (!keep) {
            out_file_abort(outs[k]);
        } else if (out_file_commit(outs[k]) != OUT_FILE_OK) {
            fprintf(stderr, "upright-canmon: %s\n", out_file_error(outs[k]));
            if (rc == 0) rc = 1;
        }
    }
    if (!quiet && !from_csv) summary(&mo);
    if (from_csv && rc == 0) {
        printf("canmon: trace_rows=%" PRIu64 " incomplete=%" PRIu64 " trace_discontinuities=%" PRIu64 "\n",
               mo.trace_rows, mo.trace_incomplete, mo.trace_discont);
    }
    return rc;
}
