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
 *
 * It counts lost frames (rolling-counter gaps), duplicated counters, bad
 * frames (wrong length, unknown id in the block, RTR, malformed log lines,
 * CAN FD), bus errors (CAN error frames), receive-queue overflows
 * (SO_RXQ_OVFL), vehicle-side refusals (UPR_Error) and stale messages (no
 * update within 3 cycle times). At exit it prints "canmon: key=value" lines
 * (see README.md). Exit status: 0, 1 on I/O errors, 2 on usage errors.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include "ctl_supervisor.h"
#include "tlm.h"
#include "fw_params.h"
#include "upload.h"

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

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
    uint64_t param_resps;                   /* UPR_ParamResp frames */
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
    uint64_t trace_rows, trace_incomplete;
    int trace_has_prev;
    uint32_t trace_prev_us;
    uint64_t trace_t_us;
    int last_trace_seq;
} mon_t;

static volatile sig_atomic_t g_stop;
static void on_signal(int s) { (void)s; g_stop = 1; }

static void die_usage(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "upright-canmon: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\nusage: upright-canmon IFACE | --replay LOG | --from-csv CSV | --encode MSG SIG=V...\n"
                    "       [--base-id ID] [--csv FILE] [--log FILE] [--to-trace FILE] [--duration S]\n"
                    "       [--idle-exit S]"
                    "       [--table|--no-table] [--quiet]   (see tools/canmon/README.md)\n");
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
            if (st->seen) fprintf(mo->csv, ",%.9g", st->val[k]);
            else fputc(',', mo->csv);
        }
    }
    fputc('\n', mo->csv);
}

/* -------------------------------------------------------------- trace */
static int sig_index(const tlm_msg_desc_t *m, const char *name)
{
    for (size_t k = 0; k < m->n_sigs; k++) if (strcmp(tlm_msg_sig(m, k)->name, name) == 0) return (int)k;
    return -1;
}

static void trace_header(mon_t *mo)
{
    if (mo->trace) fprintf(mo->trace, "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,seq\n");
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
    mo->last_trace_seq = (int)seq;
    uint32_t us = (uint32_t)tm->val[sig_index(tm->m, "TimeUs")];
    if (!mo->trace_has_prev) {
        mo->trace_t_us = 0;
        mo->trace_has_prev = 1;
    } else {
        mo->trace_t_us += (uint32_t)(us - mo->trace_prev_us); /* unwrap */
    }
    mo->trace_prev_us = us;
    int magv = tm->val[sig_index(tm->m, "MagValid")] != 0.0;
    fprintf(mo->trace, "%.6f", (double)mo->trace_t_us * 1e-6);
    for (int k = 0; k < 3; k++) fprintf(mo->trace, ",%.9g", g->val[k]);
    for (int k = 0; k < 3; k++) fprintf(mo->trace, ",%.9g", a->val[k]);
    for (int k = 0; k < 3; k++) {
        if (magv) fprintf(mo->trace, ",%.9g", mg->val[k]);
        else fprintf(mo->trace, ",nan");
    }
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
        if (st->seen) stale = (t - st->last_t) > lim;
        else stale = st->m->default_on && mo->t0_set && (t - mo->t0) > lim;
        if (stale && !st->stale) {
            if (st->seen) st->stale_events++;
            else mo->missing_events++;
        }
        st->stale = stale;
    }
}

static void log_frame(mon_t *mo, double t, uint32_t canid, uint8_t len, const uint8_t *d)
{
    if (!mo->log) return;
    long sec = (long)floor(t);
    long usec = (long)llround((t - (double)sec) * 1e6);
    if (usec >= 1000000) { sec++; usec -= 1000000; }
    if (canid & (CAN_EFF_FLAG | CAN_ERR_FLAG)) {
        fprintf(mo->log, "(%ld.%06ld) %s %08X#", sec, usec, mo->ifname, canid & (CAN_EFF_MASK | CAN_ERR_FLAG));
    } else {
        fprintf(mo->log, "(%ld.%06ld) %s %03X#", sec, usec, mo->ifname, canid & CAN_SFF_MASK);
    }
    if (canid & CAN_RTR_FLAG) fputc('R', mo->log);
    else for (uint8_t i = 0; i < len && i < 8; i++) fprintf(mo->log, "%02X", d[i]);
    fputc('\n', mo->log);
}

/* One frame. canid in SocketCAN form (CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG). */
static void on_frame(mon_t *mo, double t, uint32_t canid, uint8_t len, const uint8_t *d)
{
    if (!mo->t0_set) { mo->t0 = t; mo->t0_set = 1; }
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
    if (!st->m) { mo->bad++; mo->bad_unknown++; return; }
    if (canid & CAN_RTR_FLAG) { mo->bad++; mo->bad_rtr++; return; }
    if (len != st->m->dlc) { mo->bad++; mo->bad_len++; return; }
    for (size_t k = 0; k < st->m->n_sigs && k < MAXSIG; k++) st->val[k] = sig_value(tlm_msg_sig(st->m, k), d);
    uint8_t cnt = (uint8_t)st->val[st->m->counter_sig];
    if (st->seen) {
        uint8_t gap = (uint8_t)((cnt - st->last_cnt - 1u) & 15u);
        if (gap == 15u) st->dup++;
        else st->lost += gap;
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
           mo->ifname, mo->base, mo->t0_set ? mo->now - mo->t0 : 0.0, mo->frames,
           total_lost(mo) ? RED : "", total_lost(mo), R, mo->bad ? RED : "", mo->bad, R,
           mo->bus_errors ? RED : "", mo->bus_errors, R, mo->rx_overflow ? RED : "", mo->rx_overflow, R);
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
        printf("%s%-17s 0x%03X %8" PRIu64 " %7.1f %6" PRIu64 " %5s ", c, m[i].name, mo->base + m[i].offset,
               st->frames, hz, st->lost, st->stale ? "STALE" : (st->seen ? "" : "none"));
        int flags_shown = 0;
        for (size_t k = 0; st->seen && k < m[i].n_sigs; k++) {
            const tlm_sig_desc_t *sd = tlm_msg_sig(&m[i], k);
            if (k == m[i].counter_sig) continue;
            if (strncmp(sd->name, "Flag", 4) == 0) { /* fusion flags: list the set ones */
                if (!flags_shown) printf(" Flags=");
                if (st->val[k] != 0.0) printf("%s%s", flags_shown == 2 ? "," : "", sd->name + 4), flags_shown = 2;
                else if (!flags_shown) flags_shown = 1;
                continue;
            }
            if (m[i].offset == TLM_OFF_PARAM_RESP && strcmp(sd->name, "ParamStatus") == 0) { /* why, by name */
                printf(" %s=%.0f(%s)", sd->name, st->val[k], status_name((uint32_t)st->val[k]));
                continue;
            }
            if (!sd->is_float && sd->factor == 1.0f && sd->offset == 0.0f) printf(" %s=%.0f", sd->name, st->val[k]);
            else printf(" %s=%.4g", sd->name, st->val[k]);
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
           mo->bad_len, mo->bad_unknown, mo->bad_rtr, mo->bad_line, mo->bad_fd, dup, stale, stale_now, mo->missing_events);
    printf("canmon: vehicle_errors=%" PRIu64 " vehicle_error_count=%u last_error_reason=%u last_error_id=%u"
           " state_changes=%" PRIu64 " fault_changes=%" PRIu64 " trace_rows=%" PRIu64 "\n",
           mo->vehicle_errors, mo->vehicle_error_count, mo->last_err_reason, mo->last_err_id, mo->state_changes,
           mo->fault_changes, mo->trace_rows);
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
               " hz=%.2f\n", m[i].name, st->frames, st->lost, st->dup, st->stale_events,
               (st->frames > 1 && span > 0.0) ? (double)(st->frames - 1) / span : 0.0);
    }
}

/* ------------------------------------------------------------- replay */
static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* "(1700000000.123456) can0 123#DEADBEEF". 0 ok, -1 malformed, -2 CAN FD. */
static int parse_log_line(const char *line, double *t, uint32_t *canid, uint8_t *len, uint8_t *d)
{
    const char *p = line;
    while (*p == ' ' || *p == '\t') p++;
    if (*p != '(') return -1;
    char *end;
    errno = 0;
    double ts = strtod(p + 1, &end);
    if (errno || end == p + 1 || *end != ')' || !(ts >= 0.0) || ts > 1e11) return -1;
    p = end + 1;
    if (*p != ' ') return -1;
    while (*p == ' ') p++;
    while (*p && *p != ' ') p++; /* interface name */
    while (*p == ' ') p++;
    const char *h = strchr(p, '#');
    if (!h) return -1;
    size_t nid = (size_t)(h - p);
    if (nid != 3 && nid != 8) return -1;
    uint32_t id = 0;
    for (size_t i = 0; i < nid; i++) {
        int v = hexval(p[i]);
        if (v < 0) return -1;
        id = (id << 4) | (uint32_t)v;
    }
    if (nid == 3) {
        if (id > CAN_SFF_MASK) return -1;
    } else if (id & CAN_ERR_FLAG) {
        id = (id & (CAN_ERR_MASK)) | CAN_ERR_FLAG;
    } else {
        if (id > CAN_EFF_MASK) return -1;
        id |= CAN_EFF_FLAG;
    }
    p = h + 1;
    if (*p == '#') return -2; /* CAN FD */
    uint8_t n = 0;
    if (*p == 'R' || *p == 'r') {
        id |= CAN_RTR_FLAG;
        p++;
        if (*p >= '0' && *p <= '8') n = (uint8_t)(*p++ - '0');
    } else {
        while (hexval(p[0]) >= 0) {
            if (hexval(p[1]) < 0) return -1;
            if (n >= 8) return -1;
            d[n++] = (uint8_t)(hexval(p[0]) * 16 + hexval(p[1]));
            p += 2;
        }
    }
    while (*p == ' ' || *p == '\r' || *p == '\n' || *p == '\t') p++;
    if (*p) return -1;
    *t = ts;
    *canid = id;
    *len = n;
    return 0;
}

static int run_replay(mon_t *mo, const char *path, int table)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    char line[512];
    unsigned long ln = 0;
    while (!g_stop && fgets(line, sizeof line, f)) {
        ln++;
        size_t L = strlen(line);
        if (L == sizeof line - 1 && line[L - 1] != '\n') { /* overlong: skip the rest */
            int c;
            while ((c = fgetc(f)) != EOF && c != '\n') {}
            mo->bad++;
            mo->bad_line++;
            continue;
        }
        if (line[0] == '\n' || line[0] == '#') continue;
        double t;
        uint32_t id;
        uint8_t len, d[8] = {0};
        int r = parse_log_line(line, &t, &id, &len, d);
        if (r == -2) { mo->bad++; mo->bad_fd++; continue; }
        if (r != 0) { mo->bad++; mo->bad_line++; continue; }
        on_frame(mo, t, id, len, d);
    }
    if (f != stdin) fclose(f);
    if (table) draw_table(mo, 1);
    return 0;
}

/* --------------------------------------------------------------- live */
static int g_rcvbuf = 8 * 1024 * 1024; /* --rcvbuf; 0 = kernel default */
static int open_can(const char *ifname, int quiet_info);

/* Sends the frames of a candump -L log to IFACE, paced by the log's
 * timestamps (or as fast as the socket takes them with fast). Bad lines are
 * skipped and counted. */
static int run_play(mon_t *mo, const char *ifname, const char *path, int fast)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    int s = open_can(ifname, 1);
    if (s < 0) {
        fclose(f);
        return 1;
    }
    char line[512];
    double t_first = -1.0, wall0 = now_s();
    uint64_t sent = 0, failed = 0;
    while (!g_stop && fgets(line, sizeof line, f)) {
        double t;
        uint32_t id;
        uint8_t len, d[8] = {0};
        int r = parse_log_line(line, &t, &id, &len, d);
        if (r != 0 || (id & CAN_ERR_FLAG)) {
            mo->bad++;
            mo->bad_line += (r != 0);
            continue;
        }
        if (t_first < 0.0) t_first = t;
        if (!fast) {
            double wait = (t - t_first) - (now_s() - wall0);
            if (wait > 0.0) {
                struct timespec ts = { (time_t)wait, (long)((wait - floor(wait)) * 1e9) };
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
            if (write(s, &cf, sizeof cf) == (ssize_t)sizeof cf) {
                sent++;
                break;
            }
            if ((errno != ENOBUFS && errno != EAGAIN && errno != EINTR) || ++tries > 1000) {
                failed++;
                break;
            }
            struct timespec ts = { 0, 200000 };
            nanosleep(&ts, NULL);
        }
    }
    fclose(f);
    close(s);
    printf("canmon: played=%" PRIu64 " send_failed=%" PRIu64 " skipped=%" PRIu64 "\n", sent, failed, mo->bad);
    return failed ? 1 : 0;
}

static int open_can(const char *ifname, int quiet_info)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        fprintf(stderr, "upright-canmon: CAN socket: %s\n", strerror(errno));
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    if (strlen(ifname) >= sizeof ifr.ifr_name) {
        fprintf(stderr, "upright-canmon: interface name too long\n");
        close(s);
        return -1;
    }
    strcpy(ifr.ifr_name, ifname);
    if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
        fprintf(stderr, "upright-canmon: %s: %s\n", ifname, strerror(errno));
        close(s);
        return -1;
    }
    can_err_mask_t em = CAN_ERR_MASK;
    setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em);
    int rcv = g_rcvbuf;
    if (rcv > 0 && setsockopt(s, SOL_SOCKET, SO_RCVBUFFORCE, &rcv, sizeof rcv) < 0) {
        if (setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv) < 0) {
            fprintf(stderr, "upright-canmon: warning: SO_RCVBUF: %s\n", strerror(errno));
        }
    }
    int got = 0;
    socklen_t gl = sizeof got;
    getsockopt(s, SOL_SOCKET, SO_RCVBUF, &got, &gl);
    int one = 1;
    if (setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
        fprintf(stderr, "upright-canmon: warning: SO_RXQ_OVFL: %s (overflows not counted)\n", strerror(errno));
    }
    setsockopt(s, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
        fprintf(stderr, "upright-canmon: bind %s: %s\n", ifname, strerror(errno));
        close(s);
        return -1;
    }
    if (!quiet_info) fprintf(stderr, "upright-canmon: listening on %s (receive buffer %d bytes)\n", ifname, got);
    return s;
}

static int run_live(mon_t *mo, const char *ifname, double duration, double idle_exit, int table)
{
    int s = open_can(ifname, table);
    if (s < 0) return 1;
    double start = now_s(), last_draw = 0.0, last_rx = start;
    if (table) draw_table(mo, 1);
    while (!g_stop) {
        double t_now = now_s();
        if (duration > 0.0 && t_now - start >= duration) break;
        if (idle_exit > 0.0 && mo->frames > 0 && t_now - last_rx >= idle_exit) break;
        struct pollfd pfd = { s, POLLIN, 0 };
        int pr = poll(&pfd, 1, 100);
        if (pr < 0 && errno != EINTR) {
            fprintf(stderr, "upright-canmon: poll: %s\n", strerror(errno));
            break;
        }
        while (pr > 0) {
            struct can_frame cf;
            char ctrl[CMSG_SPACE(sizeof(struct timeval)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
            struct iovec iov = { &cf, sizeof cf };
            struct msghdr mh;
            memset(&mh, 0, sizeof mh);
            mh.msg_iov = &iov;
            mh.msg_iovlen = 1;
            mh.msg_control = ctrl;
            mh.msg_controllen = sizeof ctrl;
            ssize_t nr = recvmsg(s, &mh, MSG_DONTWAIT);
            if (nr < 0) {
                if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                    fprintf(stderr, "upright-canmon: read: %s\n", strerror(errno));
                    g_stop = 1;
                }
                break;
            }
            double t = now_s();
            for (struct cmsghdr *c = CMSG_FIRSTHDR(&mh); c; c = CMSG_NXTHDR(&mh, c)) {
                if (c->cmsg_level != SOL_SOCKET) continue;
                if (c->cmsg_type == SO_TIMESTAMP) {
                    struct timeval tv;
                    memcpy(&tv, CMSG_DATA(c), sizeof tv);
                    t = (double)tv.tv_sec + (double)tv.tv_usec * 1e-6;
                } else if (c->cmsg_type == SO_RXQ_OVFL) {
                    uint32_t dropped;
                    memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
                    /* the socket's drop counter since it was opened (sk_drops), as of this frame */
                    mo->rx_overflow = dropped;
                }
            }
            if ((size_t)nr != sizeof cf || cf.can_dlc > 8) { /* CAN FD or short read */
                mo->bad++;
                mo->bad_fd++;
                continue;
            }
            on_frame(mo, t, cf.can_id, cf.can_dlc, cf.data);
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
    close(s);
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

static int run_from_csv(mon_t *mo, const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        return 1;
    }
    static char line[65536];
    static char *fld[512];
    int col[MAXMSG][MAXSIG];
    int col_msg = -1;
    for (int i = 0; i < MAXMSG; i++) for (int k = 0; k < MAXSIG; k++) col[i][k] = -1;
    if (!fgets(line, sizeof line, f)) {
        fprintf(stderr, "upright-canmon: %s: empty\n", path);
        fclose(f);
        return 1;
    }
    int nh = split_csv(line, fld, 512);
    for (int c = 0; c < nh; c++) {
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
    const uint32_t imu[4] = { TLM_OFF_IMU_TIME, TLM_OFF_IMU_GYRO, TLM_OFF_IMU_ACC, TLM_OFF_IMU_MAG };
    for (int j = 0; j < 4; j++) {
        const tlm_msg_desc_t *m = tlm_msg_by_offset(imu[j]);
        for (size_t k = 0; k < m->n_sigs; k++) {
            if (col[imu[j]][k] < 0) {
                fprintf(stderr, "upright-canmon: %s: no column %s.%s (not an upright-canmon CSV?)\n", path, m->name,
                        tlm_msg_sig(m, k)->name);
                fclose(f);
                return 1;
            }
        }
    }
    if (col_msg < 0) {
        fprintf(stderr, "upright-canmon: %s: no column msg\n", path);
        fclose(f);
        return 1;
    }
    unsigned long ln = 1;
    while (fgets(line, sizeof line, f)) {
        ln++;
        int n = split_csv(line, fld, 512);
        if (n != nh) {
            fprintf(stderr, "upright-canmon: %s:%lu: %d fields, header has %d\n", path, ln, n, nh);
            fclose(f);
            return 1;
        }
        if (strcmp(fld[col_msg], "UPR_ImuTime") != 0) continue;
        int ok = 1;
        for (int j = 0; j < 4 && ok; j++) {
            msg_state_t *st = &mo->ms[imu[j]];
            st->seen = 1;
            for (size_t k = 0; k < st->m->n_sigs; k++) {
                const char *v = fld[col[imu[j]][k]];
                char *e;
                if (!*v) { ok = 0; break; }
                st->val[k] = strtod(v, &e);
                if (*e) {
                    fprintf(stderr, "upright-canmon: %s:%lu: bad number '%s'\n", path, ln, v);
                    fclose(f);
                    return 1;
                }
            }
        }
        if (ok) trace_sample(mo);
        else mo->trace_incomplete++;
    }
    fclose(f);
    return 0;
}

/* ------------------------------------------------------------- encode */
static int run_encode(uint32_t base, int argc, char **argv, int i)
{
    if (i >= argc) die_usage("--encode needs a message name");
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n), *msg = NULL;
    for (size_t k = 0; k < n; k++) if (strcmp(m[k].name, argv[i]) == 0 || strcmp(m[k].name + 4, argv[i]) == 0) msg = &m[k];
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
        char *e;
        double v = strtod(eq + 1, &e);
        if (*e || e == eq + 1) die_usage("bad value '%s'", eq + 1);
        const tlm_sig_desc_t *s = tlm_msg_sig(msg, (size_t)k);
        if (!s->is_float && (v < (double)s->min - 1e-9 || v > (double)s->max + 1e-9)) {
            die_usage("%s.%s=%g outside [%g, %g]", msg->name, s->name, v, (double)s->min, (double)s->max);
        }
        (void)tlm_sig_put(s, (float)v, d);
        key_given |= strstr(s->name, "Key") != NULL;
    }
    /* keyed commands: the key over id and payload (tlm.h), unless given */
    hal_can_frame_t kf = { base + msg->offset, msg->dlc, { 0 } };
    memcpy(kf.data, d, sizeof d);
    if (!key_given && tlm_cmd_seal(&kf, base) == 0) memcpy(d, kf.data, sizeof d);
    printf("%03X#", base + msg->offset);
    for (uint8_t b = 0; b < msg->dlc; b++) printf("%02X", d[b]);
    printf("\n");
    return 0;
}

/* --------------------------------------------------------------- main */
static FILE *open_out(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "upright-canmon: %s: %s\n", path, strerror(errno));
        exit(1);
    }
    return f;
}

int main(int argc, char **argv)
{
    static mon_t mo;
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
        if (strcmp(a, "--replay") == 0) replay = NEXT();
        else if (strcmp(a, "--from-csv") == 0) from_csv = NEXT();
        else if (strcmp(a, "--play") == 0) play = NEXT();
        else if (strcmp(a, "--fast") == 0) fast = 1;
        else if (strcmp(a, "--upload") == 0) upload = NEXT();
        else if (strcmp(a, "--no-store") == 0) upload_store = 0;
        else if (strcmp(a, "--csv") == 0) csv = NEXT();
        else if (strcmp(a, "--log") == 0) log = NEXT();
        else if (strcmp(a, "--to-trace") == 0) trace = NEXT();
        else if (strcmp(a, "--duration") == 0) {
            char *e;
            const char *v = NEXT();
            duration = strtod(v, &e);
            if (*e || !(duration > 0.0)) die_usage("bad --duration '%s'", v);
        } else if (strcmp(a, "--rcvbuf") == 0) {
            char *e;
            const char *v = NEXT();
            long b = strtol(v, &e, 0);
            if (*e || b < 0 || b > 256L * 1024 * 1024) die_usage("bad --rcvbuf '%s'", v);
            g_rcvbuf = (int)b;
        } else if (strcmp(a, "--idle-exit") == 0) {
            char *e;
            const char *v = NEXT();
            idle_exit = strtod(v, &e);
            if (*e || !(idle_exit > 0.0)) die_usage("bad --idle-exit '%s'", v);
        } else if (strcmp(a, "--base-id") == 0) {
            char *e;
            const char *v = NEXT();
            unsigned long b = strtoul(v, &e, 0);
            if (*e || b > 0x7E0 || b % TLM_ID_BLOCK) die_usage("--base-id must be a multiple of 0x20 up to 0x7E0");
            mo.base = (uint32_t)b;
        } else if (strcmp(a, "--table") == 0) table = 1;
        else if (strcmp(a, "--no-table") == 0) table = 0;
        else if (strcmp(a, "--quiet") == 0) quiet = 1;
        else if (strcmp(a, "--encode") == 0) return run_encode(mo.base, argc, argv, i + 1);
        else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            printf("see tools/canmon/README.md\n");
            die_usage("help");
        } else if (a[0] == '-' && a[1]) die_usage("unknown option '%s'", a);
        else if (!iface) iface = a;
        else die_usage("more than one interface");
#undef NEXT
    }
    if (upload) {
        if (!iface || play || replay || from_csv) die_usage("--upload needs an interface, and nothing else to do");
        int s = open_can(iface, 1);
        if (s < 0) return 1;
        int rc = canmon_upload_fd(s, mo.base, upload, upload_store, stdout);
        close(s);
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
    if (csv) mo.csv = open_out(csv);
    if (log) mo.log = open_out(log);
    if (trace) mo.trace = open_out(trace);
    csv_header(&mo);
    trace_header(&mo);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    int rc;
    if (from_csv) rc = run_from_csv(&mo, from_csv);
    else if (replay) rc = run_replay(&mo, replay, table == 1);
    else rc = run_live(&mo, iface, duration, idle_exit, table < 0 ? isatty(1) : table);
    if (table == 1 || (table < 0 && iface && isatty(1))) printf("\n");
    if (mo.csv && fclose(mo.csv) != 0) rc = 1;
    if (mo.log && fclose(mo.log) != 0) rc = 1;
    if (mo.trace && fclose(mo.trace) != 0) rc = 1;
    if (!quiet && !from_csv) summary(&mo);
    if (from_csv && rc != 0) {
        remove(trace); /* no partial trace from a bad CSV */
    } else if (from_csv) {
        printf("canmon: trace_rows=%" PRIu64 " incomplete=%" PRIu64 "\n", mo.trace_rows, mo.trace_incomplete);
    }
    return rc;
}
