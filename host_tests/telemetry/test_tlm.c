/* SPDX-License-Identifier: Apache-2.0 */
/* test_tlm — runtime tests of upright_telemetry: rate scheduling, rolling
 * counters and their wrap, packing round trips, command decoding, refused
 * frames counted and answered, parameters, command-stream loss. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "fusion.h" /* FUSION_FLAG_* */
#include "tlm.h"

#include "../common/tcase.h"

/* ---- fake CAN port ---- */
#define QN 4096
typedef struct {
    hal_can_frame_t tx[QN];
    uint32_t ntx, tx_cap; /* tx_cap: accept at most this many (0 = QN) */
    hal_can_frame_t rx[QN];
    uint32_t rx_head, rx_tail;
} fake_can_t;

static hal_status_t f_send(void *ctx, const hal_can_frame_t *f)
{
    fake_can_t *c = ctx;
    uint32_t cap = c->tx_cap ? c->tx_cap : QN;
    if (c->ntx >= cap) return HAL_E_AGAIN;
    c->tx[c->ntx++] = *f;
    return HAL_OK;
}
static hal_status_t f_recv(void *ctx, hal_can_frame_t *f)
{
    fake_can_t *c = ctx;
    if (c->rx_head == c->rx_tail) return HAL_E_AGAIN;
    *f = c->rx[c->rx_head++ % QN];
    return HAL_OK;
}
static hal_can_status_t fake_status;
static hal_status_t f_status(void *ctx, hal_can_status_t *st)
{
    (void)ctx;
    *st = fake_status;
    return HAL_OK;
}
static void push_rx(fake_can_t *c, uint32_t id, uint8_t len, const uint8_t *d)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    if (d) memcpy(f.data, d, len > 8 ? 8 : len);
    c->rx[c->rx_tail++ % QN] = f;
}

/* A keyed command as a host sends it: its own counter advanced, the key
 * sealed (tlm_cmd_seal; the CRC itself is checked in test_keys). */
static uint8_t host_ctr[8];
static void push_keyed(fake_can_t *c, uint32_t id, uint8_t len, const uint8_t *d)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    memcpy(f.data, d, len > 8 ? 8 : len);
    const tlm_msg_desc_t *m = tlm_msg_by_offset(id % TLM_ID_BLOCK);
    if (m && m->dir == TLM_DIR_TO_VEHICLE && m->offset != TLM_OFF_CMD_STOP) {
        uint8_t *ctr = &host_ctr[m->offset];
        *ctr = (uint8_t)((*ctr + 1u) & 15u);
        tlm_sig_put_raw(tlm_msg_sig(m, m->counter_sig), *ctr, f.data);
        (void)tlm_cmd_seal(&f, id & ~(uint32_t)(TLM_ID_BLOCK - 1u));
    }
    c->rx[c->rx_tail++ % QN] = f;
}

/* ---- mock application ---- */
typedef struct {
    int ncmd, cmds[64];
    int answer; /* what command returns */
    float p1;   /* id 1, range 0..10 */
    int nset;
    float lean, yaw;
    int nsetpoint;
} mock_app_t;

static int m_cmd(void *ctx, fw_command_t c)
{
    mock_app_t *a = ctx;
    if (a->ncmd < 64) a->cmds[a->ncmd] = (int)c;
    a->ncmd++;
    return a->answer;
}
static int m_pset(void *ctx, uint16_t id, float v)
{
    mock_app_t *a = ctx;
    a->nset++;
    if (id == 2u) return (int)TLM_PST_FAILED;
    if (id != 1u) return (int)TLM_PST_UNKNOWN;
    if (!(v >= 0.0f && v <= 10.0f)) return (int)TLM_PST_RANGE;
    a->p1 = v;
    return (int)TLM_PST_OK;
}
static hal_status_t m_pget(void *ctx, uint16_t id, float *v)
{
    mock_app_t *a = ctx;
    if (id == 2u) {
        *v = -1.0f;
        return HAL_OK;
    }
    if (id != 1u) return HAL_E_PARAM;
    *v = a->p1;
    return HAL_OK;
}
static void m_sp(void *ctx, float lean, float yaw)
{
    mock_app_t *a = ctx;
    a->lean = lean;
    a->yaw = yaw;
    a->nsetpoint++;
}

static fake_can_t can_ctx;
static hal_can_t can = {f_send, f_recv, f_status, &can_ctx};
static mock_app_t app;
static tlm_t T;

static void setup(uint32_t rate, uint32_t base)
{
    memset(&can_ctx, 0, sizeof can_ctx);
    memset(&app, 0, sizeof app);
    memset(host_ctr, 0, sizeof host_ctr);
    app.p1 = 3.0f;
    tlm_config_t c;
    tlm_config_default(&c);
    c.rate_hz = rate;
    c.base_id = base;
    tlm_ops_t ops = {m_cmd, m_pset, m_pget, m_sp, &app, NULL};
    int r = tlm_init(&T, &c, &ops, &can);
    CHECK(r == TLM_OK);
}

static fw_snapshot_t snap0(void)
{
    fw_snapshot_t s;
    memset(&s, 0, sizeof s);
    s.pitch = 0.1f;
    s.roll = -0.2f;
    s.yaw = 3.0f;
    s.pitch_rate = -1.5f;
    s.cmd[0] = 0.25f;
    s.cmd[1] = -0.75f;
    s.pitch_setpoint = 0.02f;
    s.speed_est = 1.234f;
    s.bias[0] = 0.001f;
    s.bias[1] = -0.002f;
    s.bias[2] = 0.0005f;
    s.fusion_flags = FUSION_FLAG_AT_REST | FUSION_FLAG_MAG_REJECTED;
    s.sup_state = 2;
    s.stop_reason = 0;
    s.motors_enabled = 1;
    s.overruns = 7;
    s.step_cycles = 1234;
    s.sample_counter = 0;
    return s;
}

static uint32_t count_off(uint32_t base, uint32_t off, uint32_t from)
{
    uint32_t n = 0;
    for (uint32_t i = from; i < can_ctx.ntx; i++) n += (can_ctx.tx[i].id == base + off);
    return n;
}

static const hal_can_frame_t *last_off(uint32_t base, uint32_t off)
{
    for (uint32_t i = can_ctx.ntx; i-- > 0;)
        if (can_ctx.tx[i].id == base + off) return &can_ctx.tx[i];
    return NULL;
}

static float sig(const hal_can_frame_t *f, const char *name)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(f->id % TLM_ID_BLOCK);
    for (size_t i = 0; m && i < m->n_sigs; i++) {
        if (strcmp(tlm_msg_sig(m, i)->name, name) == 0) return tlm_sig_get(tlm_msg_sig(m, i), f->data);
    }
    printf("no signal %s\n", name);
    g_fail++;
    return NAN;
}

static void run(uint32_t steps, fw_snapshot_t *s, const hal_imu_sample_t *imu)
{
    for (uint32_t i = 0; i < steps; i++) {
        s->sample_counter++;
        tlm_step(&T, s, imu);
    }
}

static void test_config(void)
{
    tlm_config_t c;
    tlm_t t;
    tlm_config_default(&c);
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_OK);
    c.base_id = 0x101;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_E_CONFIG);
    c.base_id = 0x800;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_E_CONFIG);
    c.base_id = 0x7E0;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_OK);
    c.rate_hz = 5;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_E_CONFIG);
    tlm_config_default(&c);
    c.cmd_timeout_ms = 5;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_E_CONFIG);
    tlm_config_default(&c);
    c.max_rx_per_step = 0;
    CHECK(tlm_init(&t, &c, NULL, NULL) == TLM_E_CONFIG);
}

static void test_schedule(uint32_t rate)
{
    setup(rate, 0x100);
    fw_snapshot_t s = snap0();
    uint32_t max_per_step = 0;
    for (uint32_t i = 0; i < 10u * rate; i++) {
        uint32_t before = can_ctx.ntx;
        run(1, &s, NULL);
        if (can_ctx.ntx - before > max_per_step) max_per_step = can_ctx.ntx - before;
    }
    /* 10 s of steps */
    double att_hz = rate >= 100 ? 100.0 : (double)rate;
    uint32_t att = count_off(0x100, TLM_OFF_ATTITUDE, 0);
    printf("rate %u Hz: attitude %u control %u fusion %u loop %u supervisor %u heartbeat %u frames in 10 s, max %u per "
           "step\n",
           rate, att, count_off(0x100, TLM_OFF_CONTROL, 0), count_off(0x100, TLM_OFF_FUSION, 0),
           count_off(0x100, TLM_OFF_LOOP, 0), count_off(0x100, TLM_OFF_SUPERVISOR, 0),
           count_off(0x100, TLM_OFF_HEARTBEAT, 0), max_per_step);
    CHECK(fabs((double)att - 10.0 * att_hz) <= 1.0);
    CHECK(fabs((double)count_off(0x100, TLM_OFF_CONTROL, 0) - 10.0 * att_hz) <= 1.0);
    CHECK(count_off(0x100, TLM_OFF_FUSION, 0) == 100u);
    CHECK(count_off(0x100, TLM_OFF_LOOP, 0) == 100u);
    CHECK(count_off(0x100, TLM_OFF_SUPERVISOR, 0) == 100u);
    CHECK(count_off(0x100, TLM_OFF_HEARTBEAT, 0) == 10u);
    CHECK(count_off(0x100, TLM_OFF_CAN_HEALTH, 0) == 10u);
    CHECK(count_off(0x100, TLM_OFF_IMU_GYRO, 0) == 0u); /* off by default */
    CHECK(count_off(0x100, TLM_OFF_ERROR, 0) == 0u);
    if (rate >= 500) CHECK(max_per_step <= 2u); /* staggered */
    /* rolling counters: consecutive mod 16 per message, first is 0 */
    uint8_t last[TLM_ID_BLOCK];
    int seen[TLM_ID_BLOCK] = {0};
    int wraps = 0, bad = 0;
    for (uint32_t i = 0; i < can_ctx.ntx; i++) {
        uint32_t off = can_ctx.tx[i].id - 0x100;
        const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
        uint8_t c = (uint8_t)tlm_sig_get_raw(tlm_msg_sig(m, m->counter_sig), can_ctx.tx[i].data);
        if (!seen[off])
            bad += (c != 0);
        else {
            bad += (c != ((last[off] + 1) & 15));
            wraps += (c == 0);
        }
        seen[off] = 1;
        last[off] = c;
    }
    CHECK(bad == 0);
    CHECK(wraps > 10);
    CHECK(T.st.tx_frames == can_ctx.ntx);
}

static void test_pack_roundtrip(void)
{
    setup(500, 0x120);
    fw_snapshot_t s = snap0();
    s.step_cycles = 16800; /* 168 MHz clock, 100 us */
    T.cfg.cycles_per_us = 168;
    s.sample_counter = 123456;
    hal_can_frame_t f;
    CHECK(tlm_pack(&T, TLM_OFF_ATTITUDE, &s, NULL, 9, &f) == 0);
    CHECK(f.id == 0x120 + TLM_OFF_ATTITUDE && f.len == 8);
    CHECK(fabsf(sig(&f, "Pitch") - s.pitch) <= 0.00005f);
    CHECK(fabsf(sig(&f, "Roll") - s.roll) <= 0.00005f);
    CHECK(fabsf(sig(&f, "Yaw") - s.yaw) <= 0.00005f);
    CHECK(fabsf(sig(&f, "PitchRate") - s.pitch_rate) <= 0.0025f);
    CHECK(sig(&f, "Counter") == 9.0f);
    CHECK(tlm_pack(&T, TLM_OFF_CONTROL, &s, NULL, 15, &f) == 0);
    CHECK(fabsf(sig(&f, "CmdLeft") - 0.25f) <= 0.00005f && fabsf(sig(&f, "CmdRight") + 0.75f) <= 0.00005f);
    CHECK(fabsf(sig(&f, "PitchSetpoint") - 0.02f) <= 0.00025f);
    CHECK(fabsf(sig(&f, "SpeedEst") - 1.234f) <= 0.0005f);
    CHECK(sig(&f, "Counter") == 15.0f);
    CHECK(tlm_pack(&T, TLM_OFF_FUSION, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "FlagAtRest") == 1.0f && sig(&f, "FlagMagRejected") == 1.0f && sig(&f, "FlagFault") == 0.0f);
    CHECK(fabsf(sig(&f, "BiasY") + 0.002f) <= 0.000005f);
    CHECK(tlm_pack(&T, TLM_OFF_LOOP, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "Overruns") == 7.0f);
    CHECK(fabsf(sig(&f, "StepTime") - 100.0f) < 0.01f);
    CHECK(sig(&f, "SampleCounter") == 123456.0f);
    CHECK(tlm_pack(&T, TLM_OFF_HEARTBEAT, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "FwMajor") == (float)FW_VERSION_MAJOR && sig(&f, "FwMinor") == (float)FW_VERSION_MINOR);
    CHECK(fabsf(sig(&f, "Uptime") - 123456.0f / 500.0f) < 0.011f);
    CHECK(tlm_pack(&T, TLM_OFF_SUPERVISOR, &s, NULL, 0, &f) == 0);
    CHECK(f.len == 3 && sig(&f, "SupState") == 2.0f && sig(&f, "MotorsEnabled") == 1.0f);
    fake_status.tec = 97;
    fake_status.rec = 3;
    fake_status.bus_off = 1;
    fake_status.rx_overflows = 70000;
    fake_status.error_frames = 12;
    T.st.tx_dropped = 5;
    CHECK(tlm_pack(&T, TLM_OFF_CAN_HEALTH, &s, NULL, 2, &f) == 0);
    CHECK(sig(&f, "Tec") == 97.0f && sig(&f, "Rec") == 3.0f && sig(&f, "BusOff") == 1.0f &&
          sig(&f, "ErrorPassive") == 0.0f);
    CHECK(sig(&f, "RxOverflows") == 65535.0f && sig(&f, "ErrorFrames") == 12.0f && sig(&f, "TxDropped") == 5.0f);
    CHECK(sig(&f, "Counter") == 2.0f);
    memset(&fake_status, 0, sizeof fake_status);
    T.st.tx_dropped = 0;
    /* odometry (issue 12): the fusion's odometry flags, and the wheel speed it
     * got with the sample in the time frame (0 and not valid without one) */
    s.fusion_flags = FUSION_FLAG_ODO_REJECTED;
    CHECK(tlm_pack(&T, TLM_OFF_FUSION, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "FlagOdoRejected") == 1.0f && sig(&f, "FlagOdoUsed") == 0.0f && sig(&f, "FlagStuck") == 0.0f);
    s.fusion_flags = FUSION_FLAG_ODO_USED;
    CHECK(tlm_pack(&T, TLM_OFF_FUSION, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "FlagOdoRejected") == 0.0f && sig(&f, "FlagOdoUsed") == 1.0f);
    hal_imu_sample_t imu0 = {1000u, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 9.8f}, {0.0f, 0.0f, 0.0f}, 0u};
    s.wheel_v = -2.345f;
    s.wheel_v_valid = 1u;
    CHECK(tlm_pack(&T, TLM_OFF_IMU_TIME, &s, &imu0, 0, &f) == 0);
    CHECK(fabsf(sig(&f, "WheelV") + 2.345f) <= 0.0015f && sig(&f, "WheelVValid") == 1.0f &&
          sig(&f, "MagValid") == 0.0f);
    s.wheel_v = 40.0f; /* beyond the signal: limited, still valid */
    CHECK(tlm_pack(&T, TLM_OFF_IMU_TIME, &s, &imu0, 0, &f) == 0);
    CHECK(fabsf(sig(&f, "WheelV") - 16.382f) <= 0.0015f && sig(&f, "WheelVValid") == 1.0f);
    s.wheel_v_valid = 0u;
    CHECK(tlm_pack(&T, TLM_OFF_IMU_TIME, &s, &imu0, 0, &f) == 0);
    CHECK(sig(&f, "WheelV") == 0.0f && sig(&f, "WheelVValid") == 0.0f);
    s.fusion_flags = 0u;
    CHECK(tlm_pack(&T, TLM_OFF_CMD_STOP, &s, NULL, 0, &f) == HAL_E_PARAM); /* not telemetry */
    CHECK(tlm_pack(&T, TLM_OFF_IMU_GYRO, &s, NULL, 0, &f) == HAL_E_PARAM); /* no sample */
    /* saturation and NaN */
    s.pitch = 5.0f;
    s.roll = NAN;
    s.cmd[0] = 1.5f;
    s.overruns = 100000;
    s.pitch_rate = -50.0f;
    CHECK(tlm_pack(&T, TLM_OFF_ATTITUDE, &s, NULL, 0, &f) == 0);
    CHECK(fabsf(sig(&f, "Pitch") - 3.1416f) < 1e-4f);
    CHECK(sig(&f, "Roll") == 0.0f);
    CHECK(fabsf(sig(&f, "PitchRate") + 10.24f) < 1e-3f);
    CHECK(tlm_pack(&T, TLM_OFF_CONTROL, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "CmdLeft") <= 1.0f && sig(&f, "CmdLeft") > 0.9999f);
    CHECK(tlm_pack(&T, TLM_OFF_LOOP, &s, NULL, 0, &f) == 0);
    CHECK(sig(&f, "Overruns") == 65535.0f);
    /* generic encode/decode round trip of every signal at min, max and mid */
    size_t ns;
    const tlm_sig_desc_t *sg = tlm_sigs(&ns);
    int bad = 0;
    for (size_t i = 0; i < ns; i++) {
        if (sg[i].is_float) continue;
        float vals[3] = {sg[i].min, sg[i].max, 0.5f * (sg[i].min + sg[i].max)};
        for (int k = 0; k < 3; k++) {
            uint8_t d[8];
            memset(d, 0xFF, sizeof d); /* neighbours must survive */
            int cl = tlm_sig_put(&sg[i], vals[k], d);
            float back = (float)((double)tlm_sig_get_int(&sg[i], d) * (double)sg[i].factor);
            float tol = 0.5f * sg[i].factor + fabsf(vals[k]) * 1e-6f;
            if (cl || fabsf(back - vals[k]) > tol) {
                bad++;
                printf("  %s: %g -> %g\n", sg[i].name, (double)vals[k], (double)back);
            }
            /* bits outside the signal untouched */
            uint8_t d2[8];
            memset(d2, 0xFF, sizeof d2);
            tlm_sig_put_raw(&sg[i], tlm_sig_get_raw(&sg[i], d), d2);
            bad += memcmp(d, d2, 8) != 0;
        }
    }
    CHECK(bad == 0);
}

static uint8_t d8[8];
static const uint8_t *mk(const char *msg_sigs[], const float *vals, uint32_t off)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
    memset(d8, 0, sizeof d8);
    for (size_t k = 0; msg_sigs[k]; k++) {
        for (size_t i = 0; i < m->n_sigs; i++) {
            if (strcmp(tlm_msg_sig(m, i)->name, msg_sigs[k]) == 0) (void)tlm_sig_put(tlm_msg_sig(m, i), vals[k], d8);
        }
    }
    return d8;
}

static void test_commands(void)
{
    setup(500, 0x100);
    fw_snapshot_t s = snap0();
    const char *stop_s[] = {"StopKey", NULL};
    float key = 165.0f;
    push_rx(&can_ctx, 0x100 + TLM_OFF_CMD_STOP, 2, mk(stop_s, &key, TLM_OFF_CMD_STOP));
    run(1, &s, NULL);
    CHECK(app.ncmd == 1 && app.cmds[0] == FW_CMD_OPERATOR_STOP);
    CHECK(T.st.refused == 0 && count_off(0x100, TLM_OFF_ERROR, 0) == 0);

    /* wrong key */
    uint8_t bad_key[8] = {0x5A, 0};
    push_rx(&can_ctx, 0x100, 2, bad_key);
    run(1, &s, NULL);
    CHECK(app.ncmd == 1 && T.st.refused == 1 && T.st.refused_by_reason[TLM_ERR_BAD_KEY] == 1);
    const hal_can_frame_t *e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(e && sig(e, "ErrReason") == (float)TLM_ERR_BAD_KEY && sig(e, "OffendingId") == 0.0f &&
          sig(e, "OffendingDlc") == 2.0f && sig(e, "ErrorCount") == 1.0f && sig(e, "ErrDetail") == 0.0f);
    /* wrong length */
    push_rx(&can_ctx, 0x100, 0, bad_key);
    run(1, &s, NULL);
    CHECK(app.ncmd == 1 && T.st.refused_by_reason[TLM_ERR_WRONG_LENGTH] == 1);
    e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(e && sig(e, "ErrReason") == (float)TLM_ERR_WRONG_LENGTH && sig(e, "OffendingDlc") == 0.0f &&
          sig(e, "ErrorCount") == 2.0f);
    /* a stop is a stop at any length 1..8 */
    uint8_t stop8[8] = {TLM_STOP_KEY, 0x33, 1, 2, 3, 4, 5, 6};
    push_rx(&can_ctx, 0x100, 1, stop8);
    push_rx(&can_ctx, 0x100, 8, stop8);
    run(1, &s, NULL);
    CHECK(app.ncmd == 3 && app.cmds[1] == FW_CMD_OPERATOR_STOP && app.cmds[2] == FW_CMD_OPERATOR_STOP);
    app.ncmd = 1;

    /* arm: a request only */
    const char *arm_s[] = {"ArmAction", NULL};
    float a = 1.0f;
    push_keyed(&can_ctx, 0x101, 3, mk(arm_s, &a, TLM_OFF_CMD_ARM));
    run(1, &s, NULL);
    CHECK(app.ncmd == 2 && app.cmds[1] == FW_CMD_ARM_REQUEST);
    a = 3.0f;
    push_keyed(&can_ctx, 0x101, 3, mk(arm_s, &a, TLM_OFF_CMD_ARM));
    a = 2.0f;
    push_keyed(&can_ctx, 0x101, 3, mk(arm_s, &a, TLM_OFF_CMD_ARM));
    run(1, &s, NULL);
    CHECK(app.ncmd == 4 && app.cmds[2] == FW_CMD_CLEAR_FAULT && app.cmds[3] == FW_CMD_DISARM);
    uint8_t arm_bad[3] = {7, 0, 0};
    push_keyed(&can_ctx, 0x101, 3, arm_bad);
    run(1, &s, NULL);
    CHECK(app.ncmd == 4 && T.st.refused_by_reason[TLM_ERR_OUT_OF_RANGE] == 1);
    /* the old 2-byte arm frame: wrong length */
    push_rx(&can_ctx, 0x101, 2, arm_bad);
    run(1, &s, NULL);
    CHECK(app.ncmd == 4 && T.st.refused_by_reason[TLM_ERR_WRONG_LENGTH] == 2);
    /* the application refuses: answered with its reason */
    app.answer = 13;
    a = 3.0f;
    push_keyed(&can_ctx, 0x101, 3, mk(arm_s, &a, TLM_OFF_CMD_ARM));
    run(1, &s, NULL);
    e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(app.ncmd == 5 && T.st.refused_by_reason[TLM_ERR_REFUSED] == 1);
    CHECK(e && sig(e, "ErrReason") == (float)TLM_ERR_REFUSED && sig(e, "ErrDetail") == 13.0f &&
          sig(e, "OffendingId") == 1.0f);
    app.answer = -4; /* anything outside 1..254 is sent as 255 */
    push_keyed(&can_ctx, 0x101, 3, mk(arm_s, &a, TLM_OFF_CMD_ARM));
    run(1, &s, NULL);
    e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(e && sig(e, "ErrDetail") == 255.0f && T.st.refused_by_reason[TLM_ERR_REFUSED] == 2);
    app.answer = 0;
    app.ncmd = 4;

    /* unknown id in the command range, conflicting and foreign ids */
    push_rx(&can_ctx, 0x105, 8, bad_key);
    run(1, &s, NULL);
    CHECK(T.st.refused_by_reason[TLM_ERR_UNKNOWN_ID] == 1);
    uint32_t refused = T.st.refused;
    push_rx(&can_ctx, 0x100 + TLM_OFF_ATTITUDE, 8, bad_key); /* someone else sends our telemetry */
    push_rx(&can_ctx, 0x120, 2, bad_key);                    /* another vehicle */
    push_rx(&can_ctx, 0x100 | HAL_CAN_EFF, 2, bad_key);      /* extended */
    run(1, &s, NULL);
    CHECK(T.st.refused == refused && T.st.rx_conflict == 1 && T.st.rx_ignored == 2 && app.ncmd == 4);
    /* length > 8 from a broken backend */
    push_rx(&can_ctx, 0x100, 9, bad_key);
    run(1, &s, NULL);
    CHECK(T.st.refused == refused + 1 && T.st.refused_by_reason[TLM_ERR_WRONG_LENGTH] == 3);
}

static const hal_can_frame_t *param(uint8_t op, uint16_t id, float v)
{
    const char *ps[] = {"ParamOp", "ParamId", "ParamValue", NULL};
    float vals[3] = {(float)op, (float)id, v};
    uint32_t n0 = can_ctx.ntx;
    mk(ps, vals, TLM_OFF_PARAM_REQ);
    tlm_sig_put_raw(tlm_msg_sig(tlm_msg_by_offset(TLM_OFF_PARAM_REQ), 0), op, d8); /* unclamped */
    push_keyed(&can_ctx, 0x103, 8, d8);
    fw_snapshot_t s = snap0();
    tlm_step(&T, &s, NULL);
    for (uint32_t i = n0; i < can_ctx.ntx; i++)
        if (can_ctx.tx[i].id == 0x100 + TLM_OFF_PARAM_RESP) return &can_ctx.tx[i];
    return NULL;
}

static void test_params(void)
{
    setup(500, 0x100);
    const hal_can_frame_t *r = param(TLM_PARAM_OP_GET, 1, 0.0f);
    CHECK(r && sig(r, "ParamStatus") == 0.0f && sig(r, "ParamValue") == 3.0f && sig(r, "ParamId") == 1.0f &&
          sig(r, "ParamOp") == 1.0f);
    r = param(TLM_PARAM_OP_SET, 1, 7.25f);
    CHECK(r && sig(r, "ParamStatus") == 0.0f && sig(r, "ParamValue") == 7.25f && app.p1 == 7.25f);
    CHECK(T.st.refused == 0);
    r = param(TLM_PARAM_OP_SET, 1, 11.0f); /* out of range: refused, old value answered */
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_RANGE && sig(r, "ParamValue") == 7.25f && app.p1 == 7.25f);
    CHECK(T.st.refused_by_reason[TLM_ERR_OUT_OF_RANGE] == 1);
    const hal_can_frame_t *e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(e && sig(e, "ErrReason") == (float)TLM_ERR_OUT_OF_RANGE && sig(e, "OffendingId") == 3.0f);
    r = param(TLM_PARAM_OP_SET, 99, 1.0f);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_UNKNOWN && T.st.refused_by_reason[TLM_ERR_UNKNOWN_PARAM] == 1);
    r = param(TLM_PARAM_OP_GET, 99, 0.0f);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_UNKNOWN && T.st.refused_by_reason[TLM_ERR_UNKNOWN_PARAM] == 2);
    int nset = app.nset;
    r = param(TLM_PARAM_OP_SET, 1, NAN);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_MALFORMED && app.nset == nset && app.p1 == 7.25f);
    r = param(TLM_PARAM_OP_SET, 1, INFINITY);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_MALFORMED && app.nset == nset);
    r = param(3, 1, 1.0f); /* bad op: refused, no answer */
    CHECK(r == NULL && T.st.refused_by_reason[TLM_ERR_MALFORMED] == 3);
    r = param(TLM_PARAM_OP_SET, 2, 1.0f); /* the application failed */
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_FAILED && T.st.refused_by_reason[TLM_ERR_PARAM_FAILED] == 1);
    /* local parameters */
    r = param(TLM_PARAM_OP_SET, TLM_PARAM_CMD_TIMEOUT_MS, 5.0f);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_RANGE && T.cfg.cmd_timeout_ms == 500u);
    r = param(TLM_PARAM_OP_SET, TLM_PARAM_CMD_TIMEOUT_MS, 200.0f);
    CHECK(r && sig(r, "ParamStatus") == 0.0f && T.cfg.cmd_timeout_ms == 200u && sig(r, "ParamValue") == 200.0f);
    r = param(TLM_PARAM_OP_SET, TLM_PARAM_IMU_DECIM, 2.5f);
    CHECK(r && sig(r, "ParamStatus") == (float)TLM_PST_RANGE && T.cfg.imu_decim == 0u);
    r = param(TLM_PARAM_OP_GET, TLM_PARAM_CMD_LOSS_ACTION, 0.0f);
    CHECK(r && sig(r, "ParamStatus") == 0.0f && sig(r, "ParamValue") == 0.0f);
    /* answers carry their own rolling counter */
    CHECK(sig(r, "Counter") == (float)((T.st.msg_sent[TLM_OFF_PARAM_RESP] - 1u) & 15u));
}

static void test_imu_frames(void)
{
    setup(500, 0x100);
    fw_snapshot_t s = snap0();
    hal_imu_sample_t imu = {
        123456789u, {0.1f, -0.2f, 0.3f}, {0.5f, -9.81f, 1.0f}, {20.0f, -30.0f, 40.0f}, HAL_IMU_MAG_VALID};
    run(500, &s, &imu);
    CHECK(count_off(0x100, TLM_OFF_IMU_GYRO, 0) == 0u);
    const hal_can_frame_t *r = param(TLM_PARAM_OP_SET, TLM_PARAM_IMU_DECIM, 5.0f);
    CHECK(r && sig(r, "ParamStatus") == 0.0f);
    uint32_t n0 = can_ctx.ntx;
    run(500, &s, &imu); /* 1 s at 500 Hz, every 5th step: 100 samples */
    CHECK(count_off(0x100, TLM_OFF_IMU_GYRO, n0) == 100u && count_off(0x100, TLM_OFF_IMU_TIME, n0) == 100u);
    CHECK(count_off(0x100, TLM_OFF_IMU_ACC, n0) == 100u && count_off(0x100, TLM_OFF_IMU_MAG, n0) == 100u);
    /* the four frames of a sample share Seq, the time frame comes last */
    const hal_can_frame_t *g = NULL, *ac = NULL, *mg = NULL, *tm = NULL;
    for (uint32_t i = n0; i < can_ctx.ntx; i++) {
        uint32_t off = can_ctx.tx[i].id - 0x100;
        if (off == TLM_OFF_IMU_GYRO) {
            g = &can_ctx.tx[i];
            ac = mg = NULL;
        }
        if (off == TLM_OFF_IMU_ACC) ac = &can_ctx.tx[i];
        if (off == TLM_OFF_IMU_MAG) mg = &can_ctx.tx[i];
        if (off == TLM_OFF_IMU_TIME) {
            tm = &can_ctx.tx[i];
            CHECK(g && ac && mg);
        }
    }
    CHECK(g && ac && mg && tm);
    if (g && ac && mg && tm) {
        CHECK(sig(g, "Seq") == sig(tm, "Seq") && sig(ac, "Seq") == sig(tm, "Seq") && sig(mg, "Seq") == sig(tm, "Seq"));
        CHECK(fabsf(sig(g, "GyrY") + 0.2f) <= 0.0005f && fabsf(sig(ac, "AccY") + 9.81f) <= 0.0025f &&
              fabsf(sig(mg, "MagZ") - 40.0f) <= 0.01f);
        CHECK(tlm_sig_get_raw(tlm_msg_sig(tlm_msg_by_offset(TLM_OFF_IMU_TIME), 0), tm->data) == 123456789u);
        CHECK(sig(tm, "MagValid") == 1.0f);
    }
}

static void drive(float lean, float yaw)
{
    const char *ds[] = {"LeanSetpoint", "YawRateSetpoint", NULL};
    float v[2] = {lean, yaw};
    push_keyed(&can_ctx, 0x102, 6, mk(ds, v, TLM_OFF_CMD_DRIVE));
}

static void test_stream_loss(uint8_t action)
{
    setup(500, 0x100);
    T.cfg.cmd_loss_action = action;
    fw_snapshot_t s = snap0();
    run(10, &s, NULL);
    CHECK(app.lean == 0.0f && app.nsetpoint == 10);
    for (int k = 0; k < 20; k++) {
        drive(0.1f, -0.5f);
        run(25, &s, NULL);
    } /* 20 Hz for 1 s */
    CHECK(fabsf(app.lean - 0.1f) < 1e-4f && fabsf(app.yaw + 0.5f) < 1e-3f && T.st.stream_losses == 0);
    uint32_t n0 = can_ctx.ntx;
    run(220, &s, NULL); /* 25 + 220 steps = 490 ms since the last frame: still in force */
    CHECK(T.st.stream_losses == 0 && fabsf(app.lean - 0.1f) < 1e-4f);
    run(10, &s, NULL); /* 510 ms > 500 ms */
    CHECK(T.st.stream_losses == 1 && app.lean == 0.0f && app.yaw == 0.0f);
    const hal_can_frame_t *sup = last_off(0x100, TLM_OFF_SUPERVISOR);
    CHECK(sup && sig(sup, "CmdStreamLost") == 1.0f && count_off(0x100, TLM_OFF_SUPERVISOR, n0) >= 1u);
    if (action == TLM_LOSS_STOP)
        CHECK(app.ncmd == 1 && app.cmds[0] == FW_CMD_OPERATOR_STOP);
    else
        CHECK(app.ncmd == 0); /* keeps balancing */
    /* set-points latched at 0 until a zero frame */
    drive(0.2f, 0.0f);
    run(25, &s, NULL);
    CHECK(app.lean == 0.0f);
    drive(0.0f, 0.0f);
    run(25, &s, NULL);
    drive(0.2f, 0.0f);
    run(25, &s, NULL);
    CHECK(fabsf(app.lean - 0.2f) < 1e-4f && T.st.stream_losses == 1);
    sup = last_off(0x100, TLM_OFF_SUPERVISOR);
    CHECK(sup && sig(sup, "CmdStreamLost") == 0.0f);
    /* out-of-range drive refused, set-point unchanged */
    uint8_t raw[6] = {0x70, 0x17, 0, 0, 0, 0}; /* 6000 * 0.0001 = 0.6 rad > 0.5 */
    push_keyed(&can_ctx, 0x102, 6, raw);
    run(1, &s, NULL);
    CHECK(fabsf(app.lean - 0.2f) < 1e-4f && T.st.refused_by_reason[TLM_ERR_OUT_OF_RANGE] == 1);
    /* the loss-stop only acts while the motors are enabled */
    if (action == TLM_LOSS_STOP) {
        s.motors_enabled = 0;
        run(300, &s, NULL);
        CHECK(T.st.stream_losses == 2 && app.ncmd == 1);
    }
}

/* a source that has a new sample every other read */
static uint32_t src_n;
static hal_status_t src_read(void *ctx, hal_imu_sample_t *out)
{
    (void)ctx;
    src_n++;
    if (src_n % 2u) return HAL_E_AGAIN;
    memset(out, 0, sizeof *out);
    out->t_us = src_n * 1000u;
    out->gyr[2] = 0.001f * (float)src_n;
    return HAL_OK;
}

static void test_imu_tap_hook(void)
{
    setup(500, 0x100);
    hal_imu_t src = {src_read, NULL};
    tlm_imu_tap_t tap;
    tlm_imu_tap_init(&tap, &src);
    tlm_set_imu_tap(&T, &tap);
    T.cfg.imu_decim = 1;
    fw_snapshot_t s = snap0();
    hal_imu_sample_t x;
    for (int i = 0; i < 100; i++) {
        (void)tap.imu.read(tap.imu.ctx, &x); /* what the step does */
        tlm_fw_hook(&T, &s);                 /* then the hook */
    }
    CHECK(tap.reads == 50u);
    CHECK(count_off(0x100, TLM_OFF_IMU_TIME, 0) == 50u && count_off(0x100, TLM_OFF_IMU_GYRO, 0) == 50u);
    const hal_can_frame_t *tm = last_off(0x100, TLM_OFF_IMU_TIME), *g = last_off(0x100, TLM_OFF_IMU_GYRO);
    CHECK(tm && tlm_sig_get_raw(tlm_msg_sig(tlm_msg_by_offset(TLM_OFF_IMU_TIME), 0), tm->data) == 100000u);
    CHECK(g && fabsf(sig(g, "GyrZ") - 0.1f) < 0.0006f);
    CHECK(count_off(0x100, TLM_OFF_ATTITUDE, 0) == 20u); /* the hook is a full tlm_step */
    hal_imu_t none = {NULL, NULL};
    tlm_imu_tap_init(&tap, &none);
    CHECK(tap.imu.read(tap.imu.ctx, &x) == HAL_E_NODEV);
}

static void test_burst_and_txfull(void)
{
    setup(500, 0x100);
    fw_snapshot_t s = snap0();
    uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    for (int i = 0; i < 100; i++) push_rx(&can_ctx, 0x100 + (uint32_t)(i % 4), (uint8_t)(i % 2 ? 7 : 1), junk);
    run(20, &s, NULL); /* TLM_RX_PER_STEP_DEFAULT per step */
    CHECK(T.st.rx_frames == 100 && T.st.refused == 100 && app.ncmd == 0);
    CHECK(T.st.errors_sent ==
          (100u + TLM_RX_PER_STEP_DEFAULT - 1u) / TLM_RX_PER_STEP_DEFAULT); /* one per step with refusals */
    const hal_can_frame_t *e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(e && sig(e, "ErrorCount") == 100.0f);
    /* full transmit queue: dropped frames are counted and show as counter gaps */
    setup(500, 0x100);
    can_ctx.tx_cap = 10;
    run(500, &s, NULL);
    CHECK(T.st.tx_frames == 10 && T.st.tx_dropped > 200);
}

/* An independent model of the key and counter rules (tlm.h): a bitwise
 * CRC-8/SAE-J1850 checked against its published check value, and the
 * window. */
static uint8_t ref_crc8(const uint8_t *p, size_t n)
{
    uint8_t c = 0xFF;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (uint8_t)(c & 0x80 ? (c << 1) ^ 0x1D : c << 1);
    }
    return (uint8_t)(c ^ 0xFF);
}
static const int key_at[4] = {-1, 2, 5, 3}; /* the key byte of each command offset */
static int ref_key_ok(uint32_t id, uint8_t len, const uint8_t *d)
{
    uint32_t off = id & 0x1Fu;
    uint8_t buf[10];
    size_t n = 0;
    buf[n++] = (uint8_t)(id & 0xFF);
    buf[n++] = (uint8_t)(id >> 8);
    for (int i = 0; i < len; i++)
        if (i != key_at[off]) buf[n++] = d[i];
    return d[key_at[off]] == ref_crc8(buf, n);
}
typedef struct {
    uint8_t last[4], have[4];
} ref_fresh_t;
/* 1 when a well-formed keyed frame is fresh (and then takes its counter) */
static int ref_fresh(ref_fresh_t *r, uint32_t off, uint8_t ctr)
{
    uint8_t d = (uint8_t)((ctr - r->last[off]) & 15u);
    if (r->have[off] && (d == 0u || d > 7u)) return 0;
    r->have[off] = 1;
    r->last[off] = ctr;
    return 1;
}
static uint8_t ctr_of(uint32_t off, const uint8_t *d)
{
    return off == 3u ? (uint8_t)(d[0] >> 4) : (uint8_t)(d[off == 1u ? 1 : 4] & 15u);
}

/* Random frames: every frame is accounted for exactly once (accepted,
 * refused, ignored or conflict), and only well-formed command frames reach
 * the application: an arm request only from 0x101, length 3, ArmAction 1,
 * the right key and a fresh counter; a stop from 0x100, length 1..8,
 * StopKey. Half the frames are sealed with the right key. */
static void test_random_frames(void)
{
    setup(500, 0x100);
    fw_snapshot_t s = snap0();
    uint32_t rng = 99u;
    int want_arm = 0, want_stop = 0;
    ref_fresh_t ref;
    memset(&ref, 0, sizeof ref);
    for (int i = 0; i < 20000; i++) {
        uint8_t d[8];
        for (int b = 0; b < 8; b++) {
            rng = rng * 1103515245u + 12345u;
            d[b] = (uint8_t)(rng >> 16);
        }
        rng = rng * 1103515245u + 12345u;
        uint32_t id = 0x0F0u + ((rng >> 16) % 0x50u); /* around our block */
        if ((rng >> 8) % 7u == 0u) id |= HAL_CAN_EFF;
        uint8_t len = (uint8_t)((rng >> 4) % 10u); /* 0..9 */
        if (((rng >> 20) & 3u) == 0u) {            /* a quarter: commands of the right length */
            id = 0x100u + ((rng >> 22) % 4u);
            len = id == 0x100u ? 2u : id == 0x101u ? 3u : id == 0x102u ? 6u : 8u;
        }
        if (i % 3 == 0) d[0] = (uint8_t)(i % 4); /* some plausible ArmAction / ParamOp values */
        if (i % 5 == 0) d[0] = TLM_STOP_KEY;
        hal_can_frame_t f = {id, len, {0}};
        memcpy(f.data, d, 8);
        if ((rng >> 25) & 1u) (void)tlm_cmd_seal(&f, 0x100);
        memcpy(d, f.data, 8);
        uint32_t off = id - 0x100u;
        if (id == 0x101u && len == 3u && ref_key_ok(id, len, d) && ref_fresh(&ref, 1u, ctr_of(1u, d)) && d[0] == 1u)
            want_arm++;
        else if (id >= 0x102u && id <= 0x103u && len == (off == 2u ? 6u : 8u) && ref_key_ok(id, len, d))
            (void)ref_fresh(&ref, off, ctr_of(off, d));
        else if (id == 0x101u && len == 3u && ref_key_ok(id, len, d))
            (void)ref_fresh(&ref, 1u, ctr_of(1u, d));
        if (id == 0x100u && len >= 1u && len <= 8u && d[0] == TLM_STOP_KEY) want_stop++;
        push_rx(&can_ctx, id, len, d);
        if (i % 8 == 7) run(1, &s, NULL);
        if (can_ctx.ntx > QN - 100) can_ctx.ntx = 0;
    }
    run(10, &s, NULL);
    const tlm_stats_t *st = tlm_stats(&T);
    printf("random frames: %u read, %u accepted, %u refused (%u bad key, %u replay), %u ignored, %u conflicts, "
           "%d commands (%d arm requests, %d stops expected)\n",
           st->rx_frames, st->cmds_accepted, st->refused, st->refused_by_reason[TLM_ERR_BAD_KEY],
           st->refused_by_reason[TLM_ERR_REPLAY], st->rx_ignored, st->rx_conflict, app.ncmd, want_arm, want_stop);
    CHECK(st->rx_frames == 20000u);
    CHECK(st->rx_frames == st->cmds_accepted + st->refused + st->rx_ignored + st->rx_conflict);
    CHECK(want_arm > 0 && want_stop > 0);
    CHECK(st->refused_by_reason[TLM_ERR_BAD_KEY] > 0 && st->refused_by_reason[TLM_ERR_REPLAY] > 0);
    CHECK(app.ncmd >= want_arm + want_stop);
}

static int arm_count, stop_count;
static int m_cmd_count(void *ctx, fw_command_t c)
{
    (void)ctx;
    arm_count += c == FW_CMD_ARM_REQUEST;
    stop_count += c == FW_CMD_OPERATOR_STOP;
    return 0;
}

/* Exactly the valid arm requests reach the application: right id, length,
 * action, key (half the frames sealed) and a fresh counter, by the model. */
static void test_only_valid_arm(void)
{
    setup(500, 0x100);
    T.ops.command = m_cmd_count;
    arm_count = 0;
    fw_snapshot_t s = snap0();
    uint32_t rng = 7u;
    int want = 0;
    ref_fresh_t ref;
    memset(&ref, 0, sizeof ref);
    for (int i = 0; i < 20000; i++) {
        uint8_t d[8];
        for (int b = 0; b < 8; b++) {
            rng = rng * 1103515245u + 12345u;
            d[b] = (uint8_t)(rng >> 16);
        }
        rng = rng * 1103515245u + 12345u;
        uint32_t id = 0x101u + ((rng >> 16) % 3u);
        uint8_t len = (uint8_t)((rng >> 4) % 9u);
        if ((rng >> 12) % 4u) len = id == 0x101u ? 3u : id == 0x102u ? 6u : 8u;
        d[0] = (uint8_t)((rng >> 9) % 4u);
        if (id == 0x103u) d[0] = (uint8_t)((d[0] & 0xF0u) | 1u); /* parameter gets */
        hal_can_frame_t f = {id, len, {0}};
        memcpy(f.data, d, 8);
        if (i % 2 == 0) (void)tlm_cmd_seal(&f, 0x100);
        memcpy(d, f.data, 8);
        uint32_t off = id - 0x100u;
        uint8_t dlc = off == 1u ? 3u : off == 2u ? 6u : 8u;
        if (len == dlc && ref_key_ok(id, len, d) && ref_fresh(&ref, off, ctr_of(off, d)) && off == 1u && d[0] == 1u)
            want++;
        push_rx(&can_ctx, id, len, d);
        run(1, &s, NULL);
        if (can_ctx.ntx > QN - 100) can_ctx.ntx = 0;
    }
    printf("arm requests: %d passed on, %d valid frames\n", arm_count, want);
    CHECK(want > 100 && arm_count == want);
}

/* Keys and counters (issue 11: "ARM and CLEAR need no key", "the rolling
 * counter is never checked, so replayed frames are accepted"). */
static void test_keys(void)
{
    /* the CRC is CRC-8/SAE-J1850 (check value of "123456789": 0x4B), and
     * tlm_cmd_key is it over id and payload without the key byte */
    CHECK(ref_crc8((const uint8_t *)"123456789", 9) == 0x4Bu);
    uint32_t rng = 3u;
    int same = 0;
    for (int i = 0; i < 300; i++) {
        hal_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = 0x100u + 1u + (uint32_t)(i % 3);
        f.len = (uint8_t)(f.id == 0x101u ? 3 : f.id == 0x102u ? 6 : 8);
        for (int b = 0; b < 8; b++) {
            rng = rng * 1103515245u + 12345u;
            f.data[b] = (uint8_t)(rng >> 16);
        }
        CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
        same += ref_key_ok(f.id, f.len, f.data);
    }
    CHECK(same == 300);
    hal_can_frame_t nk = {0x100u, 2u, {TLM_STOP_KEY}};
    uint8_t k;
    CHECK(tlm_cmd_key(&nk, 0x100u, &k) == -1); /* stop: no key byte */
    nk.id = 0x111u;
    nk.len = 8u;
    CHECK(tlm_cmd_key(&nk, 0x100u, &k) == -1); /* telemetry */
    nk.id = 0x101u;
    nk.len = 2u;
    CHECK(tlm_cmd_key(&nk, 0x100u, &k) == -1); /* wrong length */
    nk.id = 0x121u;
    nk.len = 3u;
    CHECK(tlm_cmd_key(&nk, 0x100u, &k) == -1 && tlm_cmd_key(&nk, 0x120u, &k) == 0);

    setup(500, 0x100);
    fw_snapshot_t s = snap0();
    const tlm_msg_desc_t *am = tlm_msg_by_offset(TLM_OFF_CMD_ARM);
    hal_can_frame_t f = {0x101u, 3u, {TLM_ARM_CLEAR, 5u, 0}};
    /* a wrong key: refused, and it does not take the counter */
    f.data[2] = 0x00;
    uint8_t right;
    CHECK(tlm_cmd_key(&f, 0x100u, &right) == 0);
    f.data[2] = (uint8_t)(right ^ 0x01u);
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    CHECK(app.ncmd == 0 && T.st.refused_by_reason[TLM_ERR_BAD_KEY] == 1 && T.cmd_have[TLM_OFF_CMD_ARM] == 0);
    /* the first keyed frame after start-up sets the reference (counter 5) */
    CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    CHECK(app.ncmd == 1 && app.cmds[0] == FW_CMD_CLEAR_FAULT);
    /* the same frame again: a replay, refused, ErrDetail the last counter */
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    const hal_can_frame_t *e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(app.ncmd == 1 && T.st.refused_by_reason[TLM_ERR_REPLAY] == 1);
    CHECK(e && sig(e, "ErrReason") == (float)TLM_ERR_REPLAY && sig(e, "ErrDetail") == 5.0f &&
          sig(e, "OffendingId") == 1.0f);
    /* window: 1..7 ahead accepted, 8..15 ahead (= behind) refused */
    static const struct {
        uint8_t ctr;
        int ok;
    } w[] = {
        {6, 1}, {14, 0}, {13, 1}, {13, 0}, {12, 0}, {5, 0}, {4, 1}, {11, 1}, {3, 0}, {2, 1},
    };
    int n = 1;
    for (size_t i = 0; i < sizeof w / sizeof w[0]; i++) {
        tlm_sig_put_raw(tlm_msg_sig(am, am->counter_sig), w[i].ctr, f.data);
        CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
        push_rx(&can_ctx, f.id, f.len, f.data);
        run(1, &s, NULL);
        n += w[i].ok;
        if (app.ncmd != n) printf("  counter %u: %s\n", w[i].ctr, w[i].ok ? "refused" : "accepted");
        CHECK(app.ncmd == n);
    }
    /* a frame sealed for another vehicle (base 0x120) sent to us: bad key */
    hal_can_frame_t o = {0x121u, 3u, {TLM_ARM_CLEAR, 3u, 0}};
    CHECK(tlm_cmd_seal(&o, 0x120u) == 0);
    push_rx(&can_ctx, 0x101u, 3u, o.data);
    run(1, &s, NULL);
    CHECK(app.ncmd == n && T.st.refused_by_reason[TLM_ERR_BAD_KEY] == 2);
    /* host reset: its counter starts again at 0 (behind): refused, then it
     * continues from ErrDetail + 1 */
    tlm_sig_put_raw(tlm_msg_sig(am, am->counter_sig), 0u, f.data);
    CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    e = last_off(0x100, TLM_OFF_ERROR);
    CHECK(app.ncmd == n && e && sig(e, "ErrReason") == (float)TLM_ERR_REPLAY && sig(e, "ErrDetail") == 2.0f);
    tlm_sig_put_raw(tlm_msg_sig(am, am->counter_sig), (uint32_t)sig(e, "ErrDetail") + 1u, f.data);
    CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    CHECK(app.ncmd == n + 1);
    /* vehicle reset: any counter is taken first, the replay of it is not */
    setup(500, 0x100);
    push_rx(&can_ctx, f.id, f.len, f.data);
    push_rx(&can_ctx, f.id, f.len, f.data);
    run(1, &s, NULL);
    CHECK(app.ncmd == 1 && T.st.refused_by_reason[TLM_ERR_REPLAY] == 1);
    /* counters are per command: a drive frame does not advance the arm's */
    drive(0.0f, 0.0f);
    run(1, &s, NULL);
    CHECK(T.st.refused == 1);

    /* a replayed drive frame neither sets a set-point nor keeps a lost
     * stream alive */
    setup(500, 0x100);
    drive(0.1f, 0.0f);
    hal_can_frame_t last_drive = can_ctx.rx[(can_ctx.rx_tail - 1u) % QN];
    run(25, &s, NULL);
    CHECK(fabsf(app.lean - 0.1f) < 1e-4f);
    for (int i = 0; i < 20; i++) {
        push_rx(&can_ctx, last_drive.id, last_drive.len, last_drive.data);
        run(25, &s, NULL);
    }
    CHECK(T.st.stream_losses == 1 && app.lean == 0.0f && T.st.refused_by_reason[TLM_ERR_REPLAY] == 20);
    /* a replayed parameter set is not applied again */
    setup(500, 0x100);
    CHECK(param(TLM_PARAM_OP_SET, 1, 4.0f) != NULL && app.p1 == 4.0f);
    int nset = app.nset;
    hal_can_frame_t pset = can_ctx.rx[(can_ctx.rx_tail - 1u) % QN];
    app.p1 = 3.0f;
    push_rx(&can_ctx, pset.id, pset.len, pset.data);
    run(1, &s, NULL);
    CHECK(app.nset == nset && app.p1 == 3.0f && T.st.refused_by_reason[TLM_ERR_REPLAY] == 1);

    /* garbage never blocks a stop: a step's worth of bad keys, replays and
     * wrong lengths first, the stop in the same read, the same stop again */
    setup(500, 0x100);
    T.ops.command = m_cmd_count;
    stop_count = 0;
    uint8_t junk[8] = {0x00, 0xFF, 0, 0, 0, 0, 0, 0};
    push_rx(&can_ctx, 0x100, 2, junk);   /* unkeyed-looking stop */
    push_rx(&can_ctx, 0x101, 3, junk);   /* bad key */
    push_rx(&can_ctx, 0x101, 3, f.data); /* reference */
    push_rx(&can_ctx, 0x101, 3, f.data); /* replay */
    push_rx(&can_ctx, 0x103, 7, junk);   /* wrong length */
    uint8_t stop[2] = {TLM_STOP_KEY, 0};
    push_rx(&can_ctx, 0x100, 2, stop);
    push_rx(&can_ctx, 0x100, 2, stop); /* the same stop: still a stop */
    run(1, &s, NULL);
    CHECK(stop_count == 2);

    /* a flood on the command ids as fast as a 500 kbit/s bus can carry
     * (21.3 shortest frames per 2 ms step) for 1 s: a stop sent in the
     * middle of it is acted on within the step it arrives in, or the next */
    setup(500, 0x100);
    T.ops.command = m_cmd_count;
    stop_count = 0;
    uint32_t got_at = 0;
    for (uint32_t step = 0; step < 500u; step++) {
        uint32_t per_step = 21u + (step % 3u == 0u ? 1u : 0u);
        for (uint32_t i = 0; i < per_step; i++) push_rx(&can_ctx, 0x101u + i % 3u, 0, junk);
        if (step == 250u) push_rx(&can_ctx, 0x100, 2, stop);
        run(1, &s, NULL);
        if (stop_count && !got_at) got_at = step;
        if (can_ctx.ntx > QN - 100) can_ctx.ntx = 0;
    }
    printf("flood: the stop sent at step 250 acted on at step %u\n", got_at);
    CHECK(stop_count == 1 && got_at >= 250u && got_at <= 251u);
}

int main(void)
{
    test_config();
    test_schedule(500);
    test_schedule(1000);
    test_schedule(333);
    test_schedule(50);
    test_pack_roundtrip();
    test_commands();
    test_params();
    test_imu_frames();
    test_stream_loss(TLM_LOSS_KEEP_BALANCING);
    test_stream_loss(TLM_LOSS_STOP);
    test_burst_and_txfull();
    test_imu_tap_hook();
    test_random_frames();
    test_only_valid_arm();
    test_keys();
    return check_report("test_tlm");
}
