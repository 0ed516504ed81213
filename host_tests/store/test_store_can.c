/* SPDX-License-Identifier: Apache-2.0 */
/* test_store_can — the store command over CAN (UPR_ParamReq, ParamOp 3 =
 * Store with ParamId = TLM_STORE_KEY) on the real firmware step, host HAL
 * and the RAM flash: a parameter set over CAN then stored reaches the
 * flash and loads back; the next store goes to the other copy with the
 * next sequence number; a wrong key is refused (error frame, nothing
 * written); while balancing the store is refused as busy and nothing is
 * erased; a board without a store answers "failed"; an erase that blocks
 * the loop for 1.5 s (as a 128 KB sector does) is counted in the overruns
 * but faults nothing, and the watchdog ran with the long timeout meanwhile;
 * the calibration (cal.*) is set, refused and stored like any parameter. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "../common/tcase.h"
#include "ctl_supervisor.h"
#include "flash_ram.h"
#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"
#include "hal_host.h"
#include "tlm.h"
#include "tlm_fw_app.h"

static hal_host_t H;
static hal_board_t board;
static host_flash_t fl;
static fw_app_t app;
static tlm_t T;
static uint32_t k;
static hal_can_frame_t last[TLM_ID_BLOCK];
static uint32_t seen[TLM_ID_BLOCK];

static void step(int n)
{
    for (int i = 0; i < n; i++) {
        hal_imu_sample_t x;
        memset(&x, 0, sizeof x);
        x.t_us = H.clock.now_us + 2000u;
        float n1 = 0.002f * (float)((k * 7u) % 5u) - 0.004f, n2 = 0.002f * (float)((k * 3u) % 7u) - 0.006f;
        x.acc[0] = n1;
        x.acc[1] = n2;
        x.acc[2] = 9.81f + n1 - n2;
        x.gyr[0] = 0.0002f * n1;
        x.gyr[1] = 0.0002f * n2;
        x.gyr[2] = 0.0001f * (n1 + n2);
        hal_host_imu_push(&H.imu, &x);
        (void)fw_app_step(&app);
        k++;
        hal_can_frame_t f;
        while (hal_host_can_take(&H.can, &f) == HAL_OK) {
            uint32_t off = f.id - 0x100u;
            if (off < TLM_ID_BLOCK) {
                last[off] = f;
                seen[off]++;
            }
        }
    }
}

static float sig(uint32_t off, const char *name)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
    for (size_t i = 0; i < m->n_sigs; i++) {
        if (strcmp(tlm_msg_sig(m, i)->name, name) == 0) return tlm_sig_get(tlm_msg_sig(m, i), last[off].data);
    }
    return NAN;
}

/* The host's rolling counter (tlm.h: every keyed command advances it). */
static uint8_t g_cnt;

/* A parameter request as a host tool sends it: counted and keyed. */
static void seal(hal_can_frame_t *f)
{
    g_cnt = (uint8_t)((g_cnt + 1u) & 15u);
    f->data[0] = (uint8_t)((f->data[0] & 0x0Fu) | ((unsigned)g_cnt << 4));
    CHECK(tlm_cmd_seal(f, 0x100u) == 0);
}

static void param(uint8_t op, uint16_t id, float v)
{
    uint8_t d[8] = {op, (uint8_t)(id & 0xFFu), (uint8_t)(id >> 8), 0};
    memcpy(&d[4], &v, 4);
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x100u + TLM_OFF_PARAM_REQ;
    f.len = 8;
    memcpy(f.data, d, 8);
    seal(&f);
    CHECK(hal_host_can_inject(&H.can, &f) == HAL_OK);
    step(2);
}

/* A flash whose erase takes 1.5 s of the board's time (the MCU stalls). */
static hal_flash_t slow;
static uint32_t wd_during_erase;
static hal_status_t slow_erase(void *ctx, uint32_t slot)
{
    (void)ctx;
    wd_during_erase = (H.watchdog.timeout_us / 1000u);
    hal_host_clock_advance(&H.clock, 1500000u);
    return fl.hal.erase(fl.hal.ctx, slot);
}

static void start(int with_flash)
{
    static fw_config_t cfg;
    fw_config_default(&cfg);
    memset(seen, 0, sizeof seen);
    CHECK(hal_host_board(&H, 0u, 2000u, 36.0f, NULL, &board) == HAL_OK);
    CHECK(host_flash_init(&fl, 4096u) == HAL_OK);
    board.flash = with_flash ? &fl.hal : NULL;
    CHECK(fw_app_init(&app, &cfg, &board) == 0);
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    CHECK(tlm_init(&T, &tc, &ops, board.can) == TLM_OK);
    fw_app_set_telemetry(&app, tlm_fw_hook, &T);
    step(10);
}

static void test_store_over_can(void)
{
    start(1);
    param(TLM_PARAM_OP_SET, 100, 950.5f); /* ctl.kp (inside the stable region) */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamOp") == (float)TLM_PARAM_OP_STORE);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamValue") == 1.0f);
    fw_config_t d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&fl.hal, &d, &st), FW_STORE_OK);
    CHECK(d.ctl.kp == 950.5f && st.source == 0 && st.seq == 1u);
    /* the next store: copy B, seq 2 */
    param(TLM_PARAM_OP_SET, 101, 99.0f); /* ctl.kd */
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamValue") == 2.0f);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&fl.hal, &d, &st), FW_STORE_OK);
    CHECK(d.ctl.kd == 99.0f && st.source == 1 && st.seq == 2u);
    CHECK(fw_app_snapshot(&app)->store_status == FW_STORE_OK);
}

static void test_wrong_key(void)
{
    start(1);
    uint32_t err0 = seen[TLM_OFF_ERROR];
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY ^ 1u, 0.0f);
    param(TLM_PARAM_OP_STORE, 0u, 0.0f);
    CHECK_EQ(fl.n_erase, 0u);
    CHECK(seen[TLM_OFF_ERROR] >= err0 + 2u && sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_MALFORMED);
    /* op 4 and above: malformed too */
    param(4u, TLM_STORE_KEY, 0.0f);
    CHECK_EQ(fl.n_erase, 0u);
}

static void test_busy_while_balancing(void)
{
    start(1);
    step(300);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    step(600);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING);
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_BUSY);
    CHECK_EQ(fl.n_erase, 0u);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING); /* the refused store changed nothing */
    /* disarmed again: accepted */
    fw_app_command(&app, FW_CMD_DISARM);
    step(2);
    fw_app_command(&app, FW_CMD_CLEAR_FAULT);
    step(2);
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    CHECK_EQ(fl.n_erase, 1u);
}

/* The calibration over CAN: cal.* rows (ids 400..) set while disarmed
 * (applied, the fusion started again), stored and loaded back; a matrix
 * whose determinant leaves its range refused with the constraint's
 * ParamStatus; any cal.* write while balancing refused as
 * NotWhileBalancing with the error frame, nothing changed. */
static void test_cal_over_can(void)
{
    start(1);
    step(300);
    CHECK(app.cal_identity == 1u && app.fusion.initialised != 0u);
    uint32_t err0 = seen[TLM_OFF_ERROR];
    param(TLM_PARAM_OP_SET, 400, 0.01f); /* cal.gyr_bias_x */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamValue") == 0.01f);
    CHECK(app.cfg.cal.gyr_bias[0] == 0.01f && app.cal_identity == 0u && app.raw_identity == 0u);
    CHECK(app.fusion.n_total <= 2u);    /* started again: what it learned came through the old calibration */
    param(TLM_PARAM_OP_SET, 406, 0.5f); /* cal.acc_m_00: det 0.5, at its end */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    param(TLM_PARAM_OP_SET, 410, 0.9f); /* cal.acc_m_11: in range, det 0.45 */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)(TLM_PST_JOINT + 80u));
    CHECK(strcmp(fw_param_status_name(TLM_PST_JOINT + 80u), "Joint.cal.acc_m_conditioned") == 0);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamValue") == 1.0f && app.cfg.cal.acc_m[4] == 1.0f);
    CHECK(seen[TLM_OFF_ERROR] == err0 + 1u && sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_PARAM_FAILED);
    param(TLM_PARAM_OP_SET, 406, 1.0f);
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    fw_config_t d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&fl.hal, &d, &st), FW_STORE_OK);
    CHECK(d.cal.gyr_bias[0] == 0.01f && d.cal.acc_m[0] == 1.0f && st.entries == fw_param_count());
    /* balancing: refused, the reason on the wire, nothing changed */
    step(300);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    step(600);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING);
    err0 = seen[TLM_OFF_ERROR];
    param(TLM_PARAM_OP_SET, 401, 0.02f); /* cal.gyr_bias_y */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_BUSY);
    CHECK(strcmp(fw_param_status_name(TLM_PST_BUSY), "NotWhileBalancing") == 0);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamValue") == 0.0f && app.cfg.cal.gyr_bias[1] == 0.0f);
    CHECK(seen[TLM_OFF_ERROR] == err0 + 1u && sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_PARAM_FAILED);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING);
}

static void test_no_store(void)
{
    start(0);
    param(TLM_PARAM_OP_STORE, TLM_STORE_KEY, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_FAILED);
}

static void inject_store(void)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x100u + TLM_OFF_PARAM_REQ;
    f.len = 8;
    f.data[0] = TLM_PARAM_OP_STORE;
    f.data[1] = (uint8_t)(TLM_STORE_KEY & 0xFFu);
    f.data[2] = (uint8_t)(TLM_STORE_KEY >> 8);
    seal(&f);
    CHECK(hal_host_can_inject(&H.can, &f) == HAL_OK);
}

static void test_slow_erase(void)
{
    start(1);
    slow = fl.hal;
    slow.erase = slow_erase;
    board.flash = &slow;
    step(600);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_DISARMED);
    uint32_t ov = fw_app_snapshot(&app)->overruns;
    inject_store();
    step(1); /* the store runs in this step's telemetry */
    CHECK(seen[TLM_OFF_PARAM_RESP] > 0 && sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK);
    CHECK_EQ(wd_during_erase, FW_STORE_WRITE_WATCHDOG_MS);
    CHECK_EQ(H.watchdog.timeout_us / 1000u, 50u); /* back to cfg.watchdog_ms */
    CHECK(!H.watchdog.expired);
    /* an arm request right after: the 1.5 s the store blocked is no deadline cause */
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    step(1);
    CHECK(fw_app_snapshot(&app)->overruns >= ov + 700u); /* 1.5 s at 500 Hz, counted */
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_ARMING);
    /* the loop stalling on its own is: a deadline fault, while arming too */
    fw_app_command(&app, FW_CMD_DISARM);
    step(2);
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    step(3);
    hal_host_clock_advance(&H.clock, 1500000u);
    step(1);
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_FAULT);
    CHECK_EQ(fw_app_snapshot(&app)->stop_reason, CTL_STOP_DEADLINE);
}

static const struct tcase k_cases[] = {
    {"store_over_can", test_store_over_can},
    {"wrong_key", test_wrong_key},
    {"busy_while_balancing", test_busy_while_balancing},
    {"cal_over_can", test_cal_over_can},
    {"no_store", test_no_store},
    {"slow_erase", test_slow_erase},
};

int main(int argc, char **argv)
{
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
