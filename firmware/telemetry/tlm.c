/* SPDX-License-Identifier: Apache-2.0 */
/* tlm.c — CAN telemetry and commands; see tlm.h and tools/upright.dbc. */
#include "tlm.h"
#include "fw_params.h"

#include <string.h>

_Static_assert(TLM_PST_OK == FW_PARAM_OK && TLM_PST_UNKNOWN == FW_PARAM_E_UNKNOWN &&
                   TLM_PST_RANGE == FW_PARAM_E_RANGE && TLM_PST_MALFORMED == FW_PARAM_E_MALFORMED &&
                   TLM_PST_FAILED == FW_PARAM_E_FAILED && TLM_PST_BUSY == FW_PARAM_E_RUNNING &&
                   TLM_PST_BOOT_ONLY == FW_PARAM_E_BOOT && TLM_PST_UNSTABLE == FW_PARAM_E_UNSTABLE &&
                   TLM_PST_JOINT == FW_PARAM_E_JOINT,
               "ParamStatus: the codes of fw_param_status_t");

/* ---------------------------------------------------------------------------
 * The table. Mirrors tools/upright.dbc signal by signal (checked by
 * host_tests/telemetry/check_dbc.py).
 * ------------------------------------------------------------------------- */
#define U(n, st, ln, mn, mx, unit) \
    { \
        n, st, ln, 0, 0, 1.0f, 0.0f, mn, mx, unit \
    }
#define S(n, st, ln, fa, mn, mx, unit) \
    { \
        n, st, ln, 1, 0, fa, 0.0f, mn, mx, unit \
    }
#define US(n, st, ln, fa, mn, mx, unit) \
    { \
        n, st, ln, 0, 0, fa, 0.0f, mn, mx, unit \
    }
#define F32(n, st) \
    { \
        n, st, 32, 1, 1, 1.0f, 0.0f, -1e30f, 1e30f, "" \
    }
#define CNT(st)     U("Counter", st, 4, 0.0f, 15.0f, "")
#define FLAG(n, st) U(n, st, 1, 0.0f, 1.0f, "")

static const tlm_sig_desc_t k_sigs[] = {
    /* 0 UPR_CmdStop */
    U("StopKey", 0, 8, 165.0f, 165.0f, ""), CNT(8),
    /* 2 UPR_CmdArm */
    U("ArmAction", 0, 8, 1.0f, 3.0f, ""), CNT(8), U("ArmKey", 16, 8, 0.0f, 255.0f, ""),
    /* 5 UPR_CmdDrive */
    S("LeanSetpoint", 0, 16, 0.0001f, -0.5f, 0.5f, "rad"), S("YawRateSetpoint", 16, 16, 0.001f, -4.0f, 4.0f, "rad/s"),
    CNT(32), U("DriveKey", 40, 8, 0.0f, 255.0f, ""),
    /* 9 UPR_ParamReq */
    U("ParamOp", 0, 4, 1.0f, 3.0f, ""), CNT(4), U("ParamId", 8, 16, 0.0f, 65535.0f, ""),
    U("ParamKey", 24, 8, 0.0f, 255.0f, ""), F32("ParamValue", 32),
    /* 14 UPR_Error */
    U("ErrReason", 0, 8, 0.0f, 255.0f, ""), CNT(8), U("OffendingDlc", 12, 4, 0.0f, 15.0f, ""),
    U("OffendingId", 16, 16, 0.0f, 65535.0f, ""), U("ErrorCount", 32, 24, 0.0f, 16777215.0f, ""),
    U("ErrDetail", 56, 8, 0.0f, 255.0f, ""),
    /* 20 UPR_ParamResp */
    U("ParamOp", 0, 4, 1.0f, 3.0f, ""), CNT(4), U("ParamId", 8, 16, 0.0f, 65535.0f, ""),
    U("ParamStatus", 24, 8, 0.0f, 255.0f, ""), F32("ParamValue", 32),
    /* 25 UPR_Supervisor */
    U("SupState", 0, 8, 0.0f, 255.0f, ""), U("StopReason", 8, 8, 0.0f, 255.0f, ""), FLAG("MotorsEnabled", 16),
    FLAG("CmdStreamLost", 17), CNT(20),
    /* 30 UPR_Attitude */
    S("Pitch", 0, 16, 0.0001f, -3.1416f, 3.1416f, "rad"), S("Roll", 16, 16, 0.0001f, -3.1416f, 3.1416f, "rad"),
    S("Yaw", 32, 16, 0.0001f, -3.1416f, 3.1416f, "rad"), S("PitchRate", 48, 12, 0.005f, -10.24f, 10.235f, "rad/s"),
    CNT(60),
    /* 35 UPR_Control */
    S("CmdLeft", 0, 16, 0.0001f, -1.0f, 1.0f, ""), S("CmdRight", 16, 16, 0.0001f, -1.0f, 1.0f, ""),
    S("PitchSetpoint", 32, 12, 0.0005f, -1.024f, 1.0235f, "rad"), CNT(44),
    S("SpeedEst", 48, 16, 0.001f, -32.768f, 32.767f, "m/s"),
    /* 40 UPR_FusionStatus */
    FLAG("FlagInitialising", 0), FLAG("FlagAccRejected", 1), FLAG("FlagMagRejected", 2), FLAG("FlagSampleRejected", 3),
    FLAG("FlagFault", 4), FLAG("FlagAtRest", 5), FLAG("FlagGap", 6), FLAG("FlagStuck", 7), CNT(8),
    FLAG("FlagOdoRejected", 12), FLAG("FlagOdoUsed", 13), S("BiasX", 16, 16, 0.00001f, -0.32768f, 0.32767f, "rad/s"),
    S("BiasY", 32, 16, 0.00001f, -0.32768f, 0.32767f, "rad/s"),
    S("BiasZ", 48, 16, 0.00001f, -0.32768f, 0.32767f, "rad/s"),
    /* 54 UPR_LoopHealth */
    U("Overruns", 0, 16, 0.0f, 65535.0f, ""), US("StepTime", 16, 16, 0.1f, 0.0f, 6553.5f, "us"),
    U("SampleCounter", 32, 28, 0.0f, 268435455.0f, ""), CNT(60),
    /* 58 UPR_Heartbeat */
    U("FwMajor", 0, 8, 0.0f, 255.0f, ""), U("FwMinor", 8, 8, 0.0f, 255.0f, ""), U("FwPatch", 16, 8, 0.0f, 255.0f, ""),
    CNT(24), US("Uptime", 32, 32, 0.01f, 0.0f, 42949672.95f, "s"),
    /* 63 UPR_CanHealth */
    U("TxDropped", 0, 16, 0.0f, 65535.0f, ""), U("RxOverflows", 16, 16, 0.0f, 65535.0f, ""),
    U("Tec", 32, 8, 0.0f, 255.0f, ""), U("Rec", 40, 8, 0.0f, 255.0f, ""), FLAG("BusOff", 48), FLAG("ErrorPassive", 49),
    CNT(52), U("ErrorFrames", 56, 8, 0.0f, 255.0f, ""),
    /* 71 UPR_ImuTime */
    U("TimeUs", 0, 32, 0.0f, 4294967295.0f, "us"), U("Seq", 32, 12, 0.0f, 4095.0f, ""), CNT(44), FLAG("MagValid", 48),
    S("WheelV", 49, 14, 0.002f, -16.384f, 16.382f, "m/s"), FLAG("WheelVValid", 63),
    /* 77 UPR_ImuGyro */
    S("GyrX", 0, 16, 0.001f, -32.768f, 32.767f, "rad/s"), S("GyrY", 16, 16, 0.001f, -32.768f, 32.767f, "rad/s"),
    S("GyrZ", 32, 16, 0.001f, -32.768f, 32.767f, "rad/s"), U("Seq", 48, 12, 0.0f, 4095.0f, ""), CNT(60),
    /* 82 UPR_ImuAcc */
    S("AccX", 0, 16, 0.005f, -163.84f, 163.835f, "m/s^2"), S("AccY", 16, 16, 0.005f, -163.84f, 163.835f, "m/s^2"),
    S("AccZ", 32, 16, 0.005f, -163.84f, 163.835f, "m/s^2"), U("Seq", 48, 12, 0.0f, 4095.0f, ""), CNT(60),
    /* 87 UPR_ImuMag */
    S("MagX", 0, 16, 0.02f, -655.36f, 655.34f, "uT"), S("MagY", 16, 16, 0.02f, -655.36f, 655.34f, "uT"),
    S("MagZ", 32, 16, 0.02f, -655.36f, 655.34f, "uT"), U("Seq", 48, 12, 0.0f, 4095.0f, ""), CNT(60),
    /* 92 */
};

#define TO   TLM_DIR_TO_VEHICLE
#define FROM TLM_DIR_FROM_VEHICLE
/* name, offset, dlc, dir, send type, default on, cycle ms, first sig, n sigs, counter index */
static const tlm_msg_desc_t k_msgs[] = {
    {"UPR_CmdStop", TLM_OFF_CMD_STOP, 2, TO, TLM_SEND_EVENT, 1, 0, 0, 2, 1},
    {"UPR_CmdArm", TLM_OFF_CMD_ARM, 3, TO, TLM_SEND_EVENT, 1, 0, 2, 3, 1},
    {"UPR_CmdDrive", TLM_OFF_CMD_DRIVE, 6, TO, TLM_SEND_CYCLIC, 1, 50, 5, 4, 2},
    {"UPR_ParamReq", TLM_OFF_PARAM_REQ, 8, TO, TLM_SEND_EVENT, 1, 0, 9, 5, 1},
    {"UPR_Error", TLM_OFF_ERROR, 8, FROM, TLM_SEND_EVENT, 1, 0, 14, 6, 1},
    {"UPR_ParamResp", TLM_OFF_PARAM_RESP, 8, FROM, TLM_SEND_EVENT, 1, 0, 20, 5, 1},
    {"UPR_Supervisor", TLM_OFF_SUPERVISOR, 3, FROM, TLM_SEND_CYCLIC_ON_CHANGE, 1, 100, 25, 5, 4},
    {"UPR_Attitude", TLM_OFF_ATTITUDE, 8, FROM, TLM_SEND_CYCLIC, 1, 10, 30, 5, 4},
    {"UPR_Control", TLM_OFF_CONTROL, 8, FROM, TLM_SEND_CYCLIC, 1, 10, 35, 5, 3},
    {"UPR_FusionStatus", TLM_OFF_FUSION, 8, FROM, TLM_SEND_CYCLIC, 1, 100, 40, 14, 8},
    {"UPR_LoopHealth", TLM_OFF_LOOP, 8, FROM, TLM_SEND_CYCLIC, 1, 100, 54, 4, 3},
    {"UPR_Heartbeat", TLM_OFF_HEARTBEAT, 8, FROM, TLM_SEND_CYCLIC, 1, 1000, 58, 5, 3},
    {"UPR_CanHealth", TLM_OFF_CAN_HEALTH, 8, FROM, TLM_SEND_CYCLIC, 1, 1000, 63, 8, 6},
    {"UPR_ImuTime", TLM_OFF_IMU_TIME, 8, FROM, TLM_SEND_CYCLIC, 0, 10, 71, 6, 2},
    {"UPR_ImuGyro", TLM_OFF_IMU_GYRO, 8, FROM, TLM_SEND_CYCLIC, 0, 10, 77, 5, 4},
    {"UPR_ImuAcc", TLM_OFF_IMU_ACC, 8, FROM, TLM_SEND_CYCLIC, 0, 10, 82, 5, 4},
    {"UPR_ImuMag", TLM_OFF_IMU_MAG, 8, FROM, TLM_SEND_CYCLIC, 0, 10, 87, 5, 4},
};
#define N_MSGS (sizeof k_msgs / sizeof k_msgs[0])
#define N_SIGS (sizeof k_sigs / sizeof k_sigs[0])

const tlm_msg_desc_t *tlm_msgs(size_t *n)
{
    if (n) *n = N_MSGS;
    return k_msgs;
}

const tlm_sig_desc_t *tlm_sigs(size_t *n)
{
    if (n) *n = N_SIGS;
    return k_sigs;
}

const tlm_msg_desc_t *tlm_msg_by_offset(uint32_t offset)
{
    for (size_t i = 0; i < N_MSGS; i++) {
        if (k_msgs[i].offset == offset) return &k_msgs[i];
    }
    return NULL;
}

const tlm_sig_desc_t *tlm_msg_sig(const tlm_msg_desc_t *m, size_t i)
{
    if (!m || i >= m->n_sigs) return NULL;
    return &k_sigs[m->first_sig + i];
}

/* ---------------------------------------------------------------------------
 * Bit packing (Intel byte order: bit k of the frame is bit k%8 of byte k/8).
 * ------------------------------------------------------------------------- */
static uint64_t load64(const uint8_t d[8])
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | d[i];
    return v;
}

static void store64(uint64_t v, uint8_t d[8])
{
    for (int i = 0; i < 8; i++) {
        d[i] = (uint8_t)(v & 0xFFu);
        v >>= 8;
    }
}

static uint64_t sig_mask(const tlm_sig_desc_t *s)
{
    return (s->len >= 64) ? ~(uint64_t)0 : (((uint64_t)1 << s->len) - 1u);
}

void tlm_sig_put_raw(const tlm_sig_desc_t *s, uint32_t raw, uint8_t data[8])
{
    uint64_t m = sig_mask(s);
    uint64_t v = load64(data);
    v &= ~(m << s->start);
    v |= ((uint64_t)raw & m) << s->start;
    store64(v, data);
}

uint32_t tlm_sig_get_raw(const tlm_sig_desc_t *s, const uint8_t data[8])
{
    return (uint32_t)((load64(data) >> s->start) & sig_mask(s));
}

int64_t tlm_sig_get_int(const tlm_sig_desc_t *s, const uint8_t data[8])
{
    uint32_t r = tlm_sig_get_raw(s, data);
    /* len is 1..32 (raw values are 32-bit): the sign bit is bit len-1 */
    if (s->is_signed && s->len >= 1u && s->len <= 32u && (r & ((uint32_t)1 << (s->len - 1u)))) {
        return (int64_t)r - ((int64_t)1 << s->len);
    }
    return (int64_t)r;
}

float tlm_sig_get(const tlm_sig_desc_t *s, const uint8_t data[8])
{
    if (s->is_float) {
        uint32_t r = tlm_sig_get_raw(s, data);
        float f;
        memcpy(&f, &r, sizeof f);
        return f;
    }
    return (float)tlm_sig_get_int(s, data) * s->factor + s->offset;
}

static float roundf_(float x)
{
    /* round half away from zero, for |x| < 2^31 */
    return (x >= 0.0f) ? (float)(int64_t)(x + 0.5f) : -(float)(int64_t)(-x + 0.5f);
}

int tlm_sig_put(const tlm_sig_desc_t *s, float phys, uint8_t data[8])
{
    int clamped = 0;
    if (s->is_float) {
        uint32_t r;
        memcpy(&r, &phys, sizeof r);
        tlm_sig_put_raw(s, r, data);
        return 0;
    }
    if (phys != phys) { /* NaN */
        phys = 0.0f;
        clamped = 1;
    }
    if (phys < s->min) {
        phys = s->min;
        clamped = 1;
    }
    if (phys > s->max) {
        phys = s->max;
        clamped = 1;
    }
    float rawf = roundf_((phys - s->offset) / s->factor);
    /* the range may not be representable exactly: keep raw within the field
     * and within [min, max] */
    int64_t lo = s->is_signed ? -((int64_t)1 << (s->len - 1u)) : 0;
    int64_t hi = s->is_signed ? (((int64_t)1 << (s->len - 1u)) - 1) : (((int64_t)1 << s->len) - 1);
    int64_t raw;
    if (rawf <= (float)lo)
        raw = lo;
    else if (rawf >= (float)hi)
        raw = hi;
    else
        raw = (int64_t)rawf;
    float tol = 0.01f * s->factor;
    while (raw > lo && (float)raw * s->factor + s->offset > s->max + tol) raw--;
    while (raw < hi && (float)raw * s->factor + s->offset < s->min - tol) raw++;
    tlm_sig_put_raw(s, (uint32_t)(raw & (int64_t)0xFFFFFFFFu), data);
    return clamped;
}

/* ---------------------------------------------------------------------------
 * Command keys and counters (see tlm.h, "Command keys and counters")
 * ------------------------------------------------------------------------- */
/* The byte of the key in a keyed command, -1 for the others. */
static int key_byte(uint32_t offset)
{
    switch (offset) {
    case TLM_OFF_CMD_ARM:
        return 2;
    case TLM_OFF_CMD_DRIVE:
        return 5;
    case TLM_OFF_PARAM_REQ:
        return 3;
    default:
        return -1;
    }
}

/* CRC-8/SAE-J1850: poly 0x1D, init 0xFF, final xor 0xFF. */
static uint8_t crc8_j1850(uint8_t crc, uint8_t b)
{
    crc ^= b;
    for (int k = 0; k < 8; k++) crc = (uint8_t)((crc & 0x80u) ? ((uint32_t)crc << 1) ^ 0x1Du : (uint32_t)crc << 1);
    return crc;
}

int tlm_cmd_key(const hal_can_frame_t *f, uint32_t base_id, uint8_t *key)
{
    if (!f || (f->id & HAL_CAN_EFF) || f->id < base_id || f->id >= base_id + TLM_ID_BLOCK) return -1;
    const tlm_msg_desc_t *m = tlm_msg_by_offset(f->id - base_id);
    int kb = key_byte(f->id - base_id);
    if (!m || kb < 0 || f->len != m->dlc) return -1;
    uint8_t c = 0xFFu;
    c = crc8_j1850(c, (uint8_t)(f->id & 0xFFu));
    c = crc8_j1850(c, (uint8_t)(f->id >> 8));
    for (int i = 0; i < (int)f->len; i++) {
        if (i != kb) c = crc8_j1850(c, f->data[i]);
    }
    *key = (uint8_t)(c ^ 0xFFu);
    return 0;
}

size_t tlm_cmd_ids(uint32_t base_id, uint16_t *ids, size_t max)
{
    size_t n = 0;
    if (ids && max > 0u) ids[n++] = (uint16_t)(base_id + TLM_OFF_CMD_STOP);
    for (size_t i = 0; i < N_MSGS && ids; i++) {
        if (k_msgs[i].dir == TLM_DIR_TO_VEHICLE && k_msgs[i].offset != TLM_OFF_CMD_STOP && n < max) {
            ids[n++] = (uint16_t)(base_id + k_msgs[i].offset);
        }
    }
    return n;
}

int tlm_cmd_seal(hal_can_frame_t *f, uint32_t base_id)
{
    uint8_t k;
    if (tlm_cmd_key(f, base_id, &k) != 0) return -1;
    f->data[key_byte(f->id - base_id)] = k;
    return 0;
}

/* ---------------------------------------------------------------------------
 * Runtime
 * ------------------------------------------------------------------------- */
void tlm_config_default(tlm_config_t *c)
{
    c->base_id = TLM_BASE_ID_DEFAULT;
    c->rate_hz = 500u;
    c->cycles_per_us = 1u;
    c->cmd_timeout_ms = 500u;
    c->cmd_loss_action = TLM_LOSS_KEEP_BALANCING;
    c->imu_decim = 0u;
    c->max_rx_per_step = TLM_RX_PER_STEP_DEFAULT;
}

static int config_ok(const tlm_config_t *c)
{
    return c->base_id <= 0x7E0u && (c->base_id % TLM_ID_BLOCK) == 0u && c->rate_hz >= 10u && c->rate_hz <= 10000u &&
           c->cycles_per_us >= 1u && c->cmd_timeout_ms >= 20u && c->cmd_timeout_ms <= 10000u &&
           c->cmd_loss_action <= TLM_LOSS_STOP && c->imu_decim <= 1000u && c->max_rx_per_step >= 1u &&
           c->max_rx_per_step <= 64u;
}

static void sched_reset(tlm_t *t)
{
    uint32_t k = 0;
    for (size_t i = 0; i < N_MSGS; i++) {
        const tlm_msg_desc_t *m = &k_msgs[i];
        if (m->dir != TLM_DIR_FROM_VEHICLE || m->cycle_ms == 0u || !m->default_on) continue;
        uint32_t thr = (uint32_t)m->cycle_ms * t->cfg.rate_hz;
        uint32_t lead = 1000u * (k + 1u);
        /* stagger: message k is first due at step k+1 */
        t->acc[m->offset] = (thr > lead) ? thr - lead : 0u;
        k++;
    }
}

hal_status_t tlm_init(tlm_t *t, const tlm_config_t *c, const tlm_ops_t *ops, const hal_can_t *can)
{
    memset(t, 0, sizeof *t);
    if (!c || !config_ok(c)) return TLM_E_CONFIG;
    t->cfg = *c;
    if (ops) t->ops = *ops;
    t->can = can;
    sched_reset(t);
    return TLM_OK;
}

static hal_status_t tap_read(void *ctx, hal_imu_sample_t *out)
{
    tlm_imu_tap_t *tap = (tlm_imu_tap_t *)ctx;
    if (!tap->inner || !tap->inner->read) return HAL_E_NODEV;
    hal_status_t r = tap->inner->read(tap->inner->ctx, out);
    if (r == HAL_OK) {
        tap->last = *out;
        tap->reads++;
    }
    return r;
}

void tlm_imu_tap_init(tlm_imu_tap_t *tap, const hal_imu_t *inner)
{
    memset(tap, 0, sizeof *tap);
    tap->inner = inner;
    tap->imu.read = tap_read;
    tap->imu.ctx = tap;
}

const hal_imu_sample_t *tlm_imu_tap_sample(const tlm_imu_tap_t *tap)
{
    return &tap->last;
}

void tlm_set_imu_source(tlm_t *t, const hal_imu_sample_t *imu)
{
    t->imu_src = imu;
    t->imu_reads = NULL;
}

void tlm_set_imu_tap(tlm_t *t, const tlm_imu_tap_t *tap)
{
    t->imu_src = &tap->last;
    t->imu_reads = &tap->reads;
    t->imu_reads_seen = tap->reads;
}
const tlm_stats_t *tlm_stats(const tlm_t *t)
{
    return &t->st;
}

void tlm_setpoint(const tlm_t *t, float *lean_rad, float *yaw_rate_rps)
{
    if (lean_rad) *lean_rad = t->sp_lean;
    if (yaw_rate_rps) *yaw_rate_rps = t->sp_yaw;
}

static void sig_put_i(const tlm_msg_desc_t *m, size_t i, float v, uint8_t *d)
{
    (void)tlm_sig_put(&k_sigs[m->first_sig + i], v, d);
}

static void sig_put_r(const tlm_msg_desc_t *m, size_t i, uint32_t raw, uint8_t *d)
{
    tlm_sig_put_raw(&k_sigs[m->first_sig + i], raw, d);
}

static uint32_t sat(uint32_t v, uint32_t max)
{
    return v > max ? max : v;
}

/* UPR_CanHealth: the port's own counters (saturated to their signals). */
static void pack_can_health(const tlm_t *t, const tlm_msg_desc_t *m, uint8_t *d)
{
    hal_can_status_t cs;
    memset(&cs, 0, sizeof cs);
    if (t->can && t->can->status) (void)t->can->status(t->can->ctx, &cs);
    sig_put_r(m, 0, sat(t->st.tx_dropped, 0xFFFFu), d);
    sig_put_r(m, 1, sat(cs.rx_overflows, 0xFFFFu), d);
    sig_put_r(m, 2, cs.tec, d);
    sig_put_r(m, 3, cs.rec, d);
    sig_put_r(m, 4, cs.bus_off ? 1u : 0u, d);
    sig_put_r(m, 5, cs.error_passive ? 1u : 0u, d);
    sig_put_r(m, 7, sat(cs.error_frames, 0xFFu), d);
}

/* The raw-IMU frames: the sample's time (with a new-magnetometer bit and
 * the wheel speed the fusion got with it), or one sensor's three axes, each
 * with the 12-bit sample sequence. */
static void pack_imu(const tlm_t *t, const tlm_msg_desc_t *m, uint32_t offset, const fw_snapshot_t *s,
                     const hal_imu_sample_t *imu, uint8_t *d)
{
    uint32_t seq = t->imu_seq & 0xFFFu;
    if (offset == TLM_OFF_IMU_TIME) {
        sig_put_r(m, 0, imu->t_us, d);
        sig_put_r(m, 1, seq, d);
        sig_put_r(m, 3, (imu->flags & HAL_IMU_MAG_VALID) ? 1u : 0u, d);
        if (s->wheel_v_valid) {
            sig_put_i(m, 4, s->wheel_v, d); /* limited to the signal's range */
            sig_put_r(m, 5, 1u, d);
        }
        return;
    }
    const float *v = (offset == TLM_OFF_IMU_GYRO) ? imu->gyr : (offset == TLM_OFF_IMU_ACC) ? imu->acc : imu->mag;
    sig_put_i(m, 0, v[0], d);
    sig_put_i(m, 1, v[1], d);
    sig_put_i(m, 2, v[2], d);
    sig_put_r(m, 3, seq, d);
}

/* Long function: one case per telemetry frame of tools/upright.dbc, each
 * its signals in DBC order; the switch is the frame layout at a glance. */
hal_status_t tlm_pack(const tlm_t *t, uint32_t offset, const fw_snapshot_t *s, const hal_imu_sample_t *imu,
                      uint8_t counter, hal_can_frame_t *f)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(offset);
    if (!m || m->dir != TLM_DIR_FROM_VEHICLE || !s) return HAL_E_PARAM;
    memset(f, 0, sizeof *f);
    f->id = t->cfg.base_id + m->offset;
    f->len = m->dlc;
    uint8_t *d = f->data;
    switch (offset) {
    case TLM_OFF_SUPERVISOR:
        sig_put_r(m, 0, s->sup_state, d);
        sig_put_r(m, 1, s->stop_reason, d);
        sig_put_r(m, 2, s->motors_enabled ? 1u : 0u, d);
        sig_put_r(m, 3, t->stream_lost ? 1u : 0u, d);
        break;
    case TLM_OFF_ATTITUDE:
        sig_put_i(m, 0, s->pitch, d);
        sig_put_i(m, 1, s->roll, d);
        sig_put_i(m, 2, s->yaw, d);
        sig_put_i(m, 3, s->pitch_rate, d);
        break;
    case TLM_OFF_CONTROL:
        sig_put_i(m, 0, s->cmd[0], d);
        sig_put_i(m, 1, s->cmd[1], d);
        sig_put_i(m, 2, s->pitch_setpoint, d);
        sig_put_i(m, 4, s->speed_est, d);
        break;
    case TLM_OFF_FUSION:
        for (uint32_t b = 0; b < 8u; b++) sig_put_r(m, b, (s->fusion_flags >> b) & 1u, d);
        sig_put_r(m, 9, (s->fusion_flags & FUSION_FLAG_ODO_REJECTED) ? 1u : 0u, d);
        sig_put_r(m, 10, (s->fusion_flags & FUSION_FLAG_ODO_USED) ? 1u : 0u, d);
        sig_put_i(m, 11, s->bias[0], d);
        sig_put_i(m, 12, s->bias[1], d);
        sig_put_i(m, 13, s->bias[2], d);
        break;
    case TLM_OFF_LOOP: {
        uint32_t tenth_us = (uint32_t)(((uint64_t)s->step_cycles * 10u) / t->cfg.cycles_per_us);
        sig_put_r(m, 0, sat(s->overruns, 0xFFFFu), d);
        sig_put_r(m, 1, sat(tenth_us, 0xFFFFu), d);
        sig_put_r(m, 2, s->sample_counter & 0x0FFFFFFFu, d);
        break;
    }
    case TLM_OFF_HEARTBEAT: {
        uint64_t centi = ((uint64_t)s->sample_counter * 100u) / t->cfg.rate_hz;
        sig_put_r(m, 0, FW_VERSION_MAJOR, d);
        sig_put_r(m, 1, FW_VERSION_MINOR, d);
        sig_put_r(m, 2, FW_VERSION_PATCH, d);
        sig_put_r(m, 4, (uint32_t)(centi > 0xFFFFFFFFu ? 0xFFFFFFFFu : centi), d);
        break;
    }
    case TLM_OFF_CAN_HEALTH:
        pack_can_health(t, m, d);
        break;
    case TLM_OFF_IMU_TIME:
    case TLM_OFF_IMU_GYRO:
    case TLM_OFF_IMU_ACC:
    case TLM_OFF_IMU_MAG:
        if (!imu) return HAL_E_PARAM;
        pack_imu(t, m, offset, s, imu, d);
        break;
    default:
        return HAL_E_PARAM; /* error / param answers are built by the command path */
    }
    sig_put_r(m, m->counter_sig, counter, d);
    return HAL_OK;
}

static void send_frame(tlm_t *t, const hal_can_frame_t *f)
{
    uint32_t off = f->id - t->cfg.base_id;
    t->counter[off] = (uint8_t)((t->counter[off] + 1u) & 0x0Fu);
    if (!t->can || !t->can->send) {
        t->st.tx_dropped++;
        return;
    }
    if (t->can->send(t->can->ctx, f) == HAL_OK) {
        t->st.tx_frames++;
        t->st.msg_sent[off]++;
    } else {
        t->st.tx_dropped++;
    }
}

static void send_msg(tlm_t *t, uint32_t offset, const fw_snapshot_t *s, const hal_imu_sample_t *imu)
{
    hal_can_frame_t f;
    if (tlm_pack(t, offset, s, imu, t->counter[offset], &f) == HAL_OK) send_frame(t, &f);
}

static void refuse_why(tlm_t *t, uint8_t reason, uint32_t id, uint8_t dlc, uint8_t detail)
{
    t->st.refused++;
    if (reason < TLM_ERR_REASONS) t->st.refused_by_reason[reason]++;
    t->err_pending = 1;
    t->err_reason = reason;
    t->err_detail = detail;
    t->err_dlc = dlc > 15u ? 15u : dlc;
    uint32_t rel = (id >= t->cfg.base_id && id < t->cfg.base_id + TLM_ID_BLOCK) ? id - t->cfg.base_id : id;
    t->err_id = (uint16_t)(rel & 0xFFFFu);
}

static void refuse(tlm_t *t, uint8_t reason, uint32_t id, uint8_t dlc)
{
    refuse_why(t, reason, id, dlc, 0u);
}

static void send_param_resp(tlm_t *t, uint8_t op, uint16_t id, uint8_t status, float value)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(TLM_OFF_PARAM_RESP);
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = t->cfg.base_id + TLM_OFF_PARAM_RESP;
    f.len = m->dlc;
    sig_put_r(m, 0, op, f.data);
    sig_put_r(m, 1, t->counter[TLM_OFF_PARAM_RESP], f.data);
    sig_put_r(m, 2, id, f.data);
    sig_put_r(m, 3, status, f.data);
    sig_put_i(m, 4, value, f.data);
    send_frame(t, &f);
}

static int is_finite(float v)
{
    return v == v && v <= 3.4e38f && v >= -3.4e38f;
}

/* Parameters owned by the telemetry. 1 if the id is ours. */
static int local_param(tlm_t *t, uint16_t id, int set, float *v, uint8_t *status)
{
    float lo, hi;
    switch (id) {
    case TLM_PARAM_IMU_DECIM:
        lo = 0.0f;
        hi = 1000.0f;
        break;
    case TLM_PARAM_CMD_TIMEOUT_MS:
        lo = 20.0f;
        hi = 10000.0f;
        break;
    case TLM_PARAM_CMD_LOSS_ACTION:
        lo = 0.0f;
        hi = 1.0f;
        break;
    default:
        return 0;
    }
    if (set) {
        if (*v < lo || *v > hi || *v != (float)(int32_t)*v) {
            *status = TLM_PST_RANGE;
        } else {
            uint32_t u = (uint32_t)*v;
            if (id == TLM_PARAM_IMU_DECIM) {
                t->cfg.imu_decim = (uint16_t)u;
                t->imu_step = 0;
            } else if (id == TLM_PARAM_CMD_TIMEOUT_MS) {
                t->cfg.cmd_timeout_ms = u;
            } else {
                t->cfg.cmd_loss_action = (uint8_t)u;
            }
            *status = TLM_PST_OK;
        }
    } else {
        *status = TLM_PST_OK;
    }
    *v = (id == TLM_PARAM_IMU_DECIM)        ? (float)t->cfg.imu_decim
         : (id == TLM_PARAM_CMD_TIMEOUT_MS) ? (float)t->cfg.cmd_timeout_ms
                                            : (float)t->cfg.cmd_loss_action;
    return 1;
}

static void handle_param(tlm_t *t, const hal_can_frame_t *f, const tlm_msg_desc_t *m)
{
    uint8_t op = (uint8_t)tlm_sig_get_raw(tlm_msg_sig(m, 0), f->data);
    uint16_t id = (uint16_t)tlm_sig_get_raw(tlm_msg_sig(m, 2), f->data);
    float v = tlm_sig_get(tlm_msg_sig(m, 4), f->data);
    uint8_t status = TLM_PST_OK;
    if (op == TLM_PARAM_OP_STORE && id == TLM_STORE_KEY) {
        uint32_t seq = 0u;
        hal_status_t r = t->ops.param_store ? t->ops.param_store(t->ops.ctx, &seq) : HAL_E_IO;
        status = (r == HAL_OK) ? TLM_PST_OK : (r == HAL_E_AGAIN) ? TLM_PST_BUSY : TLM_PST_FAILED;
        if (status == TLM_PST_OK)
            t->st.cmds_accepted++;
        else
            refuse(t, TLM_ERR_PARAM_FAILED, f->id, f->len);
        send_param_resp(t, op, id, status, (float)seq);
        return;
    }
    if (op != TLM_PARAM_OP_GET && op != TLM_PARAM_OP_SET) {
        refuse(t, TLM_ERR_MALFORMED, f->id, f->len);
        return; /* no answer: we do not know what was asked */
    }
    int set = (op == TLM_PARAM_OP_SET);
    if (set && !is_finite(v)) {
        refuse(t, TLM_ERR_MALFORMED, f->id, f->len);
        send_param_resp(t, op, id, TLM_PST_MALFORMED, v);
        return;
    }
    if (!local_param(t, id, set, &v, &status)) {
        int r;
        if (set && t->ops.param_set) {
            r = t->ops.param_set(t->ops.ctx, id, v); /* a ParamStatus */
        } else if (!set && t->ops.param_get) {
            hal_status_t g = t->ops.param_get(t->ops.ctx, id, &v);
            r = g == HAL_OK ? (int)TLM_PST_OK : g == HAL_E_PARAM ? (int)TLM_PST_UNKNOWN : (int)TLM_PST_FAILED;
        } else {
            r = (int)TLM_PST_FAILED;
        }
        /* answer with the value in force */
        if (r != (int)TLM_PST_UNKNOWN && t->ops.param_get) {
            float cur;
            if (t->ops.param_get(t->ops.ctx, id, &cur) == HAL_OK) v = cur;
        }
        status = (r >= 0 && r <= 255) ? (uint8_t)r : (uint8_t)TLM_PST_FAILED;
    }
    if (status == TLM_PST_OK)
        t->st.cmds_accepted++;
    else
        refuse(t,
               status == TLM_PST_UNKNOWN ? TLM_ERR_UNKNOWN_PARAM
               : status == TLM_PST_RANGE ? TLM_ERR_OUT_OF_RANGE
                                         : TLM_ERR_PARAM_FAILED,
               f->id, f->len);
    send_param_resp(t, op, id, status, v);
}

/* 1 when the application took the command; else refused with its answer. */
static int do_command(tlm_t *t, fw_command_t c, const hal_can_frame_t *f)
{
    int r = t->ops.command ? t->ops.command(t->ops.ctx, c) : TLM_CMD_E_NONE;
    if (r != 0 && f) {
        refuse_why(t, TLM_ERR_REFUSED, f->id, f->len, (uint8_t)(r > 0 && r < 255 ? r : 255));
    }
    return r == 0;
}

/* Key and counter of a keyed command (Arm, Drive, ParamReq): 1 to act on
 * it, else refused (BadKey: the reference stays; Replay: ErrDetail is the
 * last accepted counter). The first frame of each command after start-up
 * sets the reference. */
static int fresh(tlm_t *t, const hal_can_frame_t *f, const tlm_msg_desc_t *m, uint32_t off)
{
    uint8_t k;
    if (tlm_cmd_key(f, t->cfg.base_id, &k) != 0 || f->data[key_byte(off)] != k) {
        refuse(t, TLM_ERR_BAD_KEY, f->id, f->len);
        return 0;
    }
    uint8_t c = (uint8_t)tlm_sig_get_raw(tlm_msg_sig(m, m->counter_sig), f->data);
    uint8_t ahead = (uint8_t)((c - t->cmd_last[off]) & 0x0Fu);
    if (t->cmd_have[off] && (ahead == 0u || ahead > TLM_CMD_WINDOW)) {
        refuse_why(t, TLM_ERR_REPLAY, f->id, f->len, t->cmd_last[off]);
        return 0;
    }
    t->cmd_have[off] = 1;
    t->cmd_last[off] = c;
    return 1;
}

/* The to-vehicle message a frame addresses, *off its offset from the base
 * id; NULL when it is none (counted: ignored, conflict or unknown id). */
static const tlm_msg_desc_t *frame_msg(tlm_t *t, const hal_can_frame_t *f, uint32_t *off)
{
    if ((f->id & HAL_CAN_EFF) || f->id < t->cfg.base_id || f->id >= t->cfg.base_id + TLM_ID_BLOCK) {
        t->st.rx_ignored++;
        return NULL;
    }
    *off = f->id - t->cfg.base_id;
    const tlm_msg_desc_t *m = tlm_msg_by_offset(*off);
    if (!m) {
        if (*off < TLM_OFF_ERROR)
            refuse(t, TLM_ERR_UNKNOWN_ID, f->id, f->len);
        else
            t->st.rx_conflict++;
        return NULL;
    }
    if (m->dir != TLM_DIR_TO_VEHICLE) {
        t->st.rx_conflict++;
        return NULL;
    }
    return m;
}

/* 1 when the frame has its message's length, key and a fresh counter;
 * else refused. */
static int frame_valid(tlm_t *t, const hal_can_frame_t *f, const tlm_msg_desc_t *m, uint32_t off)
{
    if (off == TLM_OFF_CMD_STOP) {
        /* a stop is taken at any length 1..8 (a host that sends only the
         * key still stops the vehicle); only the key is checked, never its
         * counter: a repeated stop is still a stop */
        if (f->len < 1u || f->data[0] != TLM_STOP_KEY) {
            refuse(t, f->len < 1u ? TLM_ERR_WRONG_LENGTH : TLM_ERR_BAD_KEY, f->id, f->len);
            return 0;
        }
        return 1;
    }
    if (f->len != m->dlc) {
        refuse(t, TLM_ERR_WRONG_LENGTH, f->id, f->len);
        return 0;
    }
    return fresh(t, f, m, off);
}

/* UPR_CmdArm: request, disarm or clear. 1 when the application took it. */
static int handle_arm(tlm_t *t, const hal_can_frame_t *f, const tlm_msg_desc_t *m)
{
    uint32_t a = tlm_sig_get_raw(tlm_msg_sig(m, 0), f->data);
    fw_command_t c = a == TLM_ARM_REQUEST  ? FW_CMD_ARM_REQUEST
                     : a == TLM_ARM_DISARM ? FW_CMD_DISARM
                     : a == TLM_ARM_CLEAR  ? FW_CMD_CLEAR_FAULT
                                           : (fw_command_t)0;
    if (c == (fw_command_t)0) {
        refuse(t, TLM_ERR_OUT_OF_RANGE, f->id, f->len);
        return 0;
    }
    return do_command(t, c, f);
}

/* UPR_CmdDrive: the set-points, within their signals' ranges. After a lost
 * stream only a zero frame re-synchronises (a valid frame, accepted, but
 * the set-points stay 0). 1 when accepted. */
static int handle_drive(tlm_t *t, const hal_can_frame_t *f, const tlm_msg_desc_t *m)
{
    const tlm_sig_desc_t *ss = tlm_msg_sig(m, 0), *sy = tlm_msg_sig(m, 1);
    float sp = tlm_sig_get(ss, f->data), yr = tlm_sig_get(sy, f->data);
    if (sp < ss->min || sp > ss->max || yr < sy->min || yr > sy->max) {
        refuse(t, TLM_ERR_OUT_OF_RANGE, f->id, f->len);
        return 0;
    }
    t->stream_active = 1;
    t->last_drive_step = t->st.steps;
    if (t->latched) {
        if (tlm_sig_get_raw(ss, f->data) != 0u || tlm_sig_get_raw(sy, f->data) != 0u) {
            return 1;
        }
        t->latched = 0;
        t->stream_lost = 0;
    }
    t->sp_lean = sp;
    t->sp_yaw = yr;
    return 1;
}

static void handle_frame(tlm_t *t, const hal_can_frame_t *f)
{
    uint32_t off = 0;
    const tlm_msg_desc_t *m = frame_msg(t, f, &off);
    if (!m || !frame_valid(t, f, m, off)) return;
    int accepted = 1;
    switch (off) {
    case TLM_OFF_CMD_STOP:
        (void)do_command(t, FW_CMD_OPERATOR_STOP, NULL); /* a stop is never refused */
        break;
    case TLM_OFF_CMD_ARM:
        accepted = handle_arm(t, f, m);
        break;
    case TLM_OFF_CMD_DRIVE:
        accepted = handle_drive(t, f, m);
        break;
    case TLM_OFF_PARAM_REQ:
        handle_param(t, f, m); /* counts and answers itself */
        return;
    default:
        break;
    }
    if (accepted) t->st.cmds_accepted++;
}

static void stream_watchdog(tlm_t *t, const fw_snapshot_t *s)
{
    if (!t->stream_active || t->stream_lost) return;
    uint64_t timeout_steps = ((uint64_t)t->cfg.cmd_timeout_ms * t->cfg.rate_hz + 999u) / 1000u;
    if ((uint64_t)(t->st.steps - t->last_drive_step) > timeout_steps) {
        t->stream_lost = 1;
        t->latched = 1;
        t->sp_lean = 0.0f;
        t->sp_yaw = 0.0f;
        t->st.stream_losses++;
        if (t->cfg.cmd_loss_action == TLM_LOSS_STOP && s->motors_enabled) {
            (void)do_command(t, FW_CMD_OPERATOR_STOP, NULL);
        }
    }
}

static void send_error(tlm_t *t)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(TLM_OFF_ERROR);
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = t->cfg.base_id + TLM_OFF_ERROR;
    f.len = m->dlc;
    sig_put_r(m, 0, t->err_reason, f.data);
    sig_put_r(m, 1, t->counter[TLM_OFF_ERROR], f.data);
    sig_put_r(m, 2, t->err_dlc, f.data);
    sig_put_r(m, 3, t->err_id, f.data);
    sig_put_r(m, 4, t->st.refused, f.data); /* the low 24 bits */
    sig_put_r(m, 5, t->err_detail, f.data);
    t->err_pending = 0;
    t->st.errors_sent++;
    send_frame(t, &f);
}

/* Reads and acts on at most max_rx_per_step command frames. */
static void receive_commands(tlm_t *t)
{
    if (!t->can || !t->can->recv) return;
    for (uint32_t i = 0; i < t->cfg.max_rx_per_step; i++) {
        hal_can_frame_t f;
        hal_status_t r = t->can->recv(t->can->ctx, &f);
        if (r == HAL_E_AGAIN) break;
        if (r != HAL_OK) {
            t->st.rx_errors++;
            break;
        }
        t->st.rx_frames++;
        if (f.len > 8u) {
            refuse(t, TLM_ERR_WRONG_LENGTH, f.id, f.len);
            continue;
        }
        handle_frame(t, &f);
    }
}

/* The supervisor frame at once when its state, reason, motor enable or the
 * stream-lost flag changed (the first step only records them); its cycle
 * restarts then. */
static void send_supervisor_on_change(tlm_t *t, const fw_snapshot_t *s, const hal_imu_sample_t *imu)
{
    uint8_t motors = s->motors_enabled ? 1u : 0u;
    if (t->sup_sent_valid && s->sup_state == t->sup_state && s->stop_reason == t->sup_reason &&
        motors == t->sup_motors && t->stream_lost == t->sup_lost) {
        return;
    }
    if (t->sup_sent_valid) {
        send_msg(t, TLM_OFF_SUPERVISOR, s, imu);
        t->acc[TLM_OFF_SUPERVISOR] = 0;
    }
    t->sup_sent_valid = 1;
    t->sup_state = s->sup_state;
    t->sup_reason = s->stop_reason;
    t->sup_motors = motors;
    t->sup_lost = t->stream_lost;
}

/* Every default-on cyclic frame whose cycle time has passed (an
 * accumulator per frame, in steps x 1000 / rate). */
static void send_cyclic(tlm_t *t, const fw_snapshot_t *s, const hal_imu_sample_t *imu)
{
    for (size_t i = 0; i < N_MSGS; i++) {
        const tlm_msg_desc_t *m = &k_msgs[i];
        if (m->dir != TLM_DIR_FROM_VEHICLE || m->cycle_ms == 0u || !m->default_on) continue;
        uint32_t thr = (uint32_t)m->cycle_ms * t->cfg.rate_hz;
        t->acc[m->offset] += 1000u;
        if (t->acc[m->offset] >= thr) {
            t->acc[m->offset] -= thr;
            if (t->acc[m->offset] >= thr) t->acc[m->offset] %= thr; /* step rate below message rate */
            send_msg(t, m->offset, s, imu);
        }
    }
}

void tlm_step(tlm_t *t, const fw_snapshot_t *s, const hal_imu_sample_t *imu)
{
    t->st.steps++;

    /* 1. commands in */
    receive_commands(t);
    stream_watchdog(t, s);
    if (t->ops.setpoint) t->ops.setpoint(t->ops.ctx, t->sp_lean, t->sp_yaw);

    /* 2. error answer (coalesced: at most one per step) */
    if (t->err_pending) send_error(t);

    /* 3. supervisor on change */
    send_supervisor_on_change(t, s, imu);

    /* 4. cyclic telemetry */
    send_cyclic(t, s, imu);

    /* 5. raw IMU frames (off by default); time frame last */
    if (t->cfg.imu_decim > 0u && imu) {
        if (++t->imu_step >= t->cfg.imu_decim) {
            t->imu_step = 0;
            send_msg(t, TLM_OFF_IMU_GYRO, s, imu);
            send_msg(t, TLM_OFF_IMU_ACC, s, imu);
            send_msg(t, TLM_OFF_IMU_MAG, s, imu);
            send_msg(t, TLM_OFF_IMU_TIME, s, imu);
            t->imu_seq = (t->imu_seq + 1u) & 0xFFFu;
        }
    }
}

void tlm_fw_hook(void *ctx, const fw_snapshot_t *snap)
{
    tlm_t *t = (tlm_t *)ctx;
    const hal_imu_sample_t *imu = t->imu_src;
    if (t->imu_reads) {
        if (*t->imu_reads == t->imu_reads_seen) imu = NULL; /* no new sample this step */
        t->imu_reads_seen = *t->imu_reads;
    }
    tlm_step(t, snap, imu);
}
