/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_tlm_cmd — libFuzzer target: the CAN command path, frame in to motor
 * out: hal_host CAN -> tlm (firmware/telemetry/tlm.c, tlm_fw_hook) -> the real
 * fw_app (fusion, supervisor, control, parameters) on a host board
 * (hal/host) whose IMU sees a motionless, upright vehicle.
 *
 * Set-up once: the board, fw_app_init, tlm_init, 3 s of still samples (the
 * fusion initialises): start 0, DISARMED; then a keyed ARM and the arming
 * time: start 1, BALANCING. Each input's byte 0 picks the start (bit 0),
 * which it runs from (a copy of it), then is a list of 11-byte records:
 *   byte 0   the frame's id: bits 0..4 the offset in the vehicle's block of
 *            0x20, bit 5 an extended id, bit 6 an id outside the block,
 *            bit 7 "as a host tool sends it": the message's own length, its
 *            Counter advanced by one, its key sealed (tlm_cmd_seal), so
 *            keyed commands pass the key and counter checks (without bit 7
 *            they mostly do not: those checks are fuzzed too);
 *   byte 1   length (low 4 bits; 9..15 taken as 8, the most a classic
 *            frame has);
 *   2..9     data;
 *   byte 10  steps to run after it (1 + its low 3 bits); every fourth
 *            record also sets the tilt of the still vehicle to byte 10
 *            (degrees, signed), so arming and stopping paths are reached.
 * Inputs are at most 1 + 256 records (FUZZ_MAX_LEN_fuzz_tlm_cmd, 2817 B):
 * up to 4 s of steps each.
 * Invariants after every step (abort on failure): no non-finite duty, none
 * clamped by the motor driver (|duty| <= 1 from the control), the motors on
 * only while the supervisor is BALANCING, or for the one step after a
 * command left it (a command is read by the telemetry hook at the end of a
 * step; the next step's motor stage switches off), the snapshot's attitude
 * finite,
 * every telemetry frame the vehicle sends in its block with length 0..8.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "ctl_supervisor.h"
#include "fuzz_check.h"
#include "fw_app.h"
#include "hal_host.h"
#include "tlm.h"
#include "tlm_fw_app.h"

/* The state a run starts from: every object the step touches lives at a
 * fixed address, so a copy restores it exactly. */
typedef struct start {
    hal_host_t h;
    fw_app_t app;
    tlm_t t;
    uint32_t k;
    uint8_t cnt[TLM_ID_BLOCK];
} start_t;

static hal_host_t H;
static hal_board_t board;
static fw_app_t app;
static tlm_t T;
static uint32_t k;
static float tilt;
static int g_late;                  /* steps in a row with the motors on outside BALANCING */
static uint8_t g_cnt[TLM_ID_BLOCK]; /* the host's counter per command */
static start_t g_start[2];          /* DISARMED, BALANCING */
static int g_ready;

static void push_imu(void)
{
    hal_imu_sample_t x;
    memset(&x, 0, sizeof x);
    x.t_us = H.clock.now_us + 2000u;
    float n1 = 0.002f * (float)((k * 7u) % 5u) - 0.004f, n2 = 0.002f * (float)((k * 3u) % 7u) - 0.006f;
    x.acc[0] = -9.81f * sinf(tilt) + n1;
    x.acc[1] = n2;
    x.acc[2] = 9.81f * cosf(tilt) + n1 - n2;
    x.gyr[0] = 0.0002f * n1;
    x.gyr[1] = 0.0002f * n2;
    x.gyr[2] = 0.0001f * (n1 + n2);
    hal_host_imu_push(&H.imu, &x);
    k++;
}

static void step_checked(void)
{
    push_imu();
    (void)fw_app_step(&app);
    const fw_snapshot_t *s = fw_app_snapshot(&app);
    FUZZ_CHECK(isfinite(H.motor.duty[0]) && isfinite(H.motor.duty[1]));
    FUZZ_CHECK(H.motor.rejected == 0u && H.motor.clamped == 0u);
    FUZZ_CHECK(!H.motor.enabled == !s->motors_enabled);
    g_late = (H.motor.enabled && s->sup_state != CTL_SUP_BALANCING) ? g_late + 1 : 0;
    FUZZ_CHECK(g_late <= 1);
    FUZZ_CHECK(isfinite(s->pitch) && isfinite(s->roll) && isfinite(s->cmd[0]) && isfinite(s->cmd[1]));
    hal_can_frame_t f;
    while (hal_host_can_take(&H.can, &f) == HAL_OK) {
        FUZZ_CHECK(f.len <= 8u && !(f.id & HAL_CAN_EFF));
        FUZZ_CHECK(f.id >= TLM_BASE_ID_DEFAULT && f.id < TLM_BASE_ID_DEFAULT + TLM_ID_BLOCK);
    }
}

/* One 11-byte record: its frame into the vehicle's CAN, then its steps. */
static void run_record(const uint8_t *r, size_t index)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = TLM_BASE_ID_DEFAULT + (r[0] & 0x1Fu) + ((r[0] & 0x40u) ? TLM_ID_BLOCK : 0u);
    if (r[0] & 0x20u) {
        f.id |= HAL_CAN_EFF;
    }
    f.len = (uint8_t)((r[1] & 15u) > 8u ? 8u : (r[1] & 15u));
    memcpy(f.data, r + 2, 8);
    const tlm_msg_desc_t *m = tlm_msg_by_offset(r[0] & 0x1Fu);
    if ((r[0] & 0x80u) && !(r[0] & 0x60u) && m != NULL && m->dir == TLM_DIR_TO_VEHICLE) {
        uint32_t off = r[0] & 0x1Fu;
        f.len = m->dlc;
        memset(f.data + f.len, 0, sizeof f.data - f.len);
        g_cnt[off] = (uint8_t)((g_cnt[off] + 1u) & 15u);
        tlm_sig_put_raw(tlm_msg_sig(m, m->counter_sig), g_cnt[off], f.data);
        (void)tlm_cmd_seal(&f, TLM_BASE_ID_DEFAULT); /* -1 for the stop: it has no key */
    }
    (void)hal_host_can_inject(&H.can, &f);
    if (index % 4u == 3u) {
        tilt = (float)(int8_t)r[10] * (3.14159265f / 180.0f);
    }
    int n = 1 + (r[10] & 7);
    for (int s = 0; s < n; s++) {
        step_checked();
    }
}

static void save(start_t *st)
{
    st->h = H;
    st->app = app;
    st->t = T;
    st->k = k;
    memcpy(st->cnt, g_cnt, sizeof st->cnt);
}

static void restore(const start_t *st)
{
    H = st->h;
    app = st->app;
    T = st->t;
    k = st->k;
    memcpy(g_cnt, st->cnt, sizeof g_cnt);
}

static void setup(void)
{
    static fw_config_t cfg;
    fw_config_default(&cfg);
    cfg.rate_hz = 500.0f;
    FUZZ_CHECK(hal_host_board(&H, 0u, 2000u, 36.0f, NULL, &board) == HAL_OK);
    FUZZ_CHECK(fw_app_init(&app, &cfg, &board) == 0);
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    FUZZ_CHECK(tlm_init(&T, &tc, &ops, board.can) == TLM_OK);
    fw_app_set_telemetry(&app, tlm_fw_hook, &T);
    for (int i = 0; i < 1500; i++) {
        step_checked();
    }
    FUZZ_CHECK(!(fw_app_snapshot(&app)->fusion_flags & 1u)); /* initialised */
    FUZZ_CHECK(fw_app_snapshot(&app)->sup_state == CTL_SUP_DISARMED);
    save(&g_start[0]);
    /* a keyed ARM request as a host tool sends it, then the arming time */
    const uint8_t arm[11] = {0x80u | TLM_OFF_CMD_ARM, 8u, TLM_ARM_REQUEST, 0, 0, 0, 0, 0, 0, 0, 7u};
    run_record(arm, 0);
    for (int i = 0; i < 500 && fw_app_snapshot(&app)->sup_state != CTL_SUP_BALANCING; i++) {
        step_checked();
    }
    FUZZ_CHECK(fw_app_snapshot(&app)->sup_state == CTL_SUP_BALANCING && H.motor.enabled);
    save(&g_start[1]);
    g_ready = 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_ready) {
        setup();
    }
    if (size < 1) {
        return 0;
    }
    restore(&g_start[data[0] & 1u]);
    tilt = 0.0f;
    g_late = 0;
    for (size_t i = 1; i + 11u <= size; i += 11u) {
        run_record(data + i, (i - 1u) / 11u);
    }
    return 0;
}
