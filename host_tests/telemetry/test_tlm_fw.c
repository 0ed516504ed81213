/* SPDX-License-Identifier: Apache-2.0 */
/* test_tlm_fw — telemetry on the real firmware step (upright_app on the host
 * HAL backend, CAN through hal_host_can_t): commands over CAN only request,
 * the supervisor decides; operator stop; parameters set and refused;
 * command-stream loss; the telemetry carries the firmware's own state. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "ctl_supervisor.h"
#include "fw_app.h"
#include "hal_host.h"
#include "tlm.h"
#include "tlm_fw_app.h"

#include "../common/tcase.h"

static hal_host_t H;
static hal_board_t board;
static fw_app_t app;
static tlm_t T;
static float tilt; /* pitch of the simulated (motionless) vehicle [rad] */
static uint32_t k;
static hal_can_frame_t last[TLM_ID_BLOCK];
static uint32_t seen[TLM_ID_BLOCK];

static void step(int n)
{
    for (int i = 0; i < n; i++) {
        hal_imu_sample_t x;
        memset(&x, 0, sizeof x);
        x.t_us = H.clock.now_us + 2000u;
        /* small deterministic noise: a real sensor is never bit-identical (stuck-sensor check) */
        float n1 = 0.002f * (float)((k * 7u) % 5u) - 0.004f, n2 = 0.002f * (float)((k * 3u) % 7u) - 0.006f;
        x.acc[0] = -9.81f * sinf(tilt) + n1;
        x.acc[1] = n2;
        x.acc[2] = 9.81f * cosf(tilt) + n1 - n2;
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

/* A command as a host sends it: keyed commands with their own advancing
 * counter and the key (tlm.h, "Command keys and counters"). */
static uint8_t ctr[8];
static void inject(uint32_t off, uint8_t len, const uint8_t *d)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = 0x100u + off;
    f.len = len;
    memcpy(f.data, d, len);
    const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
    if (off != TLM_OFF_CMD_STOP && m && m->dir == TLM_DIR_TO_VEHICLE) {
        ctr[off] = (uint8_t)((ctr[off] + 1u) & 15u);
        tlm_sig_put_raw(tlm_msg_sig(m, m->counter_sig), ctr[off], f.data);
        CHECK(tlm_cmd_seal(&f, 0x100u) == 0);
    }
    CHECK(hal_host_can_inject(&H.can, &f) == HAL_OK);
}

static float sig(uint32_t off, const char *name)
{
    const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
    for (size_t i = 0; i < m->n_sigs; i++) {
        if (strcmp(tlm_msg_sig(m, i)->name, name) == 0) return tlm_sig_get(tlm_msg_sig(m, i), last[off].data);
    }
    return NAN;
}

static void param(uint8_t op, uint16_t id, float v)
{
    uint8_t d[8] = {op, (uint8_t)(id & 0xFFu), (uint8_t)(id >> 8), 0};
    memcpy(&d[4], &v, 4);
    inject(TLM_OFF_PARAM_REQ, 8, d);
    step(2);
}

int main(void)
{
    static fw_config_t cfg;
    fw_config_default(&cfg);
    cfg.rate_hz = 500.0f;
    CHECK(hal_host_board(&H, 0u, 2000u, 36.0f, NULL, &board) == HAL_OK);
    CHECK(fw_app_init(&app, &cfg, &board) == 0);
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    CHECK(tlm_init(&T, &tc, &ops, board.can) == TLM_OK);
    fw_app_set_telemetry(&app, tlm_fw_hook, &T);

    /* tilted 0.3 rad (beyond the arming limit): arm requests over CAN are refused by the supervisor */
    tilt = 0.3f;
    step(2500);
    const uint8_t arm[3] = {TLM_ARM_REQUEST, 0, 0};
    for (int i = 0; i < 10; i++) {
        inject(TLM_OFF_CMD_ARM, 3, arm);
        step(100);
    }
    printf("tilted: state %s, pitch %.3f rad (telemetry %.4f), motors %d\n",
           ctl_sup_state_name(fw_app_snapshot(&app)->sup_state), (double)fw_app_snapshot(&app)->pitch,
           (double)sig(TLM_OFF_ATTITUDE, "Pitch"), H.motor.enabled);
    /* the first request is taken (ARMING = waiting for the preconditions),
     * the others refused while ARMING (ErrDetail 255: not in this state) */
    CHECK(T.st.cmds_accepted == 1u && T.st.refused_by_reason[TLM_ERR_REFUSED] == 9u);
    CHECK(sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_REFUSED && sig(TLM_OFF_ERROR, "ErrDetail") == 255.0f);
    /* it never balances, motors off; ARMING expires after arm_timeout_s */
    CHECK(fw_app_snapshot(&app)->sup_state != CTL_SUP_BALANCING);
    CHECK(!fw_app_snapshot(&app)->motors_enabled && !H.motor.enabled);
    CHECK(seen[TLM_OFF_ATTITUDE] > 0 && fabsf(fabsf(sig(TLM_OFF_ATTITUDE, "Pitch")) - 0.3f) < 0.02f);
    CHECK(sig(TLM_OFF_SUPERVISOR, "MotorsEnabled") == 0.0f);
    step((int)(cfg.sup.arm_timeout_s * 500.0f));
    CHECK(fw_app_snapshot(&app)->sup_state == CTL_SUP_DISARMED &&
          fw_app_snapshot(&app)->stop_reason == CTL_STOP_ARM_TIMEOUT);
    CHECK(sig(TLM_OFF_SUPERVISOR, "StopReason") == (float)CTL_STOP_ARM_TIMEOUT);

    /* CLEAR over CAN while the driver fault line is asserted: refused,
     * ErrDetail names the cause; a replay of an accepted frame: refused */
    CHECK(hal_host_gpio_set_input(&H.gpio, HAL_GPIO_MOTOR_FAULT, 1) == HAL_OK);
    step(2);
    inject(TLM_OFF_CMD_ARM, 3, (const uint8_t[3]){TLM_ARM_CLEAR, 0, 0});
    step(2);
    CHECK(sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_REFUSED &&
          sig(TLM_OFF_ERROR, "ErrDetail") == (float)CTL_STOP_MOTOR_FAULT);
    CHECK(fw_app_snapshot(&app)->stop_reason == CTL_STOP_ARM_TIMEOUT);
    CHECK(hal_host_gpio_set_input(&H.gpio, HAL_GPIO_MOTOR_FAULT, 0) == HAL_OK);
    const uint32_t refused = T.st.refused;
    hal_can_frame_t again;
    memset(&again, 0, sizeof again);
    again.id = 0x101u;
    again.len = 3u;
    again.data[0] = TLM_ARM_REQUEST;
    again.data[1] = ctr[TLM_OFF_CMD_ARM]; /* the counter already used */
    CHECK(tlm_cmd_seal(&again, 0x100u) == 0);
    CHECK(hal_host_can_inject(&H.can, &again) == HAL_OK);
    step(2);
    CHECK(T.st.refused == refused + 1u && sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_REPLAY);
    CHECK(fw_app_snapshot(&app)->sup_state == CTL_SUP_DISARMED);

    /* upright: the same request arms */
    inject(TLM_OFF_CMD_ARM, 3, (const uint8_t[3]){TLM_ARM_DISARM, 0, 0});
    step(10);
    tilt = 0.0f;
    for (int i = 0; i < 20 && fabsf(fw_app_snapshot(&app)->pitch) > 0.02f; i++) step(500);
    printf("upright: pitch %.4f after %u steps, state %s\n", (double)fw_app_snapshot(&app)->pitch, k,
           ctl_sup_state_name(fw_app_snapshot(&app)->sup_state));
    inject(TLM_OFF_CMD_ARM, 3, (const uint8_t[3]){TLM_ARM_CLEAR, 0, 0});
    step(2);
    inject(TLM_OFF_CMD_ARM, 3, arm);
    step(1000);
    uint8_t st = fw_app_snapshot(&app)->sup_state;
    printf("upright: state %s, motors %d, telemetry SupState %.0f\n", ctl_sup_state_name(st), H.motor.enabled,
           (double)sig(TLM_OFF_SUPERVISOR, "SupState"));
    CHECK(st == CTL_SUP_BALANCING || st == CTL_SUP_ARMING);
    CHECK(sig(TLM_OFF_SUPERVISOR, "SupState") == (float)st && sig(TLM_OFF_SUPERVISOR, "MotorsEnabled") == 1.0f);

    /* parameters: ctl.kp (100) is live, but only inside the stable region */
    param(TLM_PARAM_OP_SET, 100, 42.5f);
    float v = 0.0f;
    CHECK(fw_param_get(&app, 100, &v) == HAL_OK && v == 900.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_UNSTABLE &&
          sig(TLM_OFF_PARAM_RESP, "ParamValue") == 900.0f);
    param(TLM_PARAM_OP_SET, 100, 850.0f);
    CHECK(fw_param_get(&app, 100, &v) == HAL_OK && v == 850.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK &&
          sig(TLM_OFF_PARAM_RESP, "ParamValue") == 850.0f);
    /* this IMU does not move with the motors: without the speed loop the
     * open-loop torque stays small (it saturated within 1 s with it) */
    param(TLM_PARAM_OP_SET, 103, 0.0f);
    param(TLM_PARAM_OP_SET, 104, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_OK && app.ctl.s.speed_kp == 0.0f);
    param(TLM_PARAM_OP_SET, 106, 5.0f); /* ctl.lean_max 0..0.35: refused */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_RANGE);
    CHECK(seen[TLM_OFF_ERROR] >= 1u && sig(TLM_OFF_ERROR, "ErrReason") == (float)TLM_ERR_OUT_OF_RANGE);
    param(TLM_PARAM_OP_SET, 110, 0.5f); /* ctl.duty_max: DISARMED only */
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_BUSY);
    param(TLM_PARAM_OP_SET, 1, 250.0f); /* sys.rate_hz: boot only */
    printf("rate_hz while armed: status %.0f\n", (double)sig(TLM_OFF_PARAM_RESP, "ParamStatus"));
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_BOOT_ONLY && app.dt == 1.0f / 500.0f);
    param(TLM_PARAM_OP_GET, 9999, 0.0f);
    CHECK(sig(TLM_OFF_PARAM_RESP, "ParamStatus") == (float)TLM_PST_UNKNOWN);

    /* drive set-points reach the step; losing the stream with action "stop" stops */
    param(TLM_PARAM_OP_SET, TLM_PARAM_CMD_LOSS_ACTION, 1.0f);
    const uint8_t drive[6] = {0xF4, 0x01, 0, 0, 0, 0}; /* lean 0.05 rad */
    for (int i = 0; i < 10; i++) {
        inject(TLM_OFF_CMD_DRIVE, 6, drive);
        step(25);
    }
    printf("drive: app lean %.3f\n", (double)app.lean_cmd);
    CHECK(fabsf(app.lean_cmd - 0.05f) < 1e-3f);
    step(400); /* > 500 ms without drive frames */
    st = fw_app_snapshot(&app)->sup_state;
    printf("stream lost: state %s, reason %s, lean %.3f\n", ctl_sup_state_name(st),
           ctl_sup_reason_name(fw_app_snapshot(&app)->stop_reason), (double)app.lean_cmd);
    CHECK(T.st.stream_losses == 1u && app.lean_cmd == 0.0f);
    CHECK(st == CTL_SUP_STOPPED && fw_app_snapshot(&app)->stop_reason == CTL_STOP_OPERATOR && !H.motor.enabled);
    CHECK(sig(TLM_OFF_SUPERVISOR, "CmdStreamLost") == 1.0f &&
          sig(TLM_OFF_SUPERVISOR, "StopReason") == (float)CTL_STOP_OPERATOR);

    /* re-arm (clear, zero drive frame, arm), then an operator stop over CAN */
    const uint8_t clear[3] = {TLM_ARM_CLEAR, 0, 0}, zero[6] = {0};
    inject(TLM_OFF_CMD_ARM, 3, clear);
    inject(TLM_OFF_CMD_DRIVE, 6, zero);
    step(10);
    inject(TLM_OFF_CMD_ARM, 3, arm);
    for (int i = 0; i < 40; i++) {
        inject(TLM_OFF_CMD_DRIVE, 6, zero);
        step(25);
    }
    CHECK(H.motor.enabled);
    const uint8_t stop[2] = {TLM_STOP_KEY, 0};
    inject(TLM_OFF_CMD_STOP, 2, stop);
    step(2);
    printf("operator stop: state %s, motors %d\n", ctl_sup_state_name(fw_app_snapshot(&app)->sup_state),
           H.motor.enabled);
    CHECK(fw_app_snapshot(&app)->sup_state == CTL_SUP_STOPPED && !H.motor.enabled);
    CHECK(sig(TLM_OFF_SUPERVISOR, "SupState") == (float)CTL_SUP_STOPPED);

    return check_report("test_tlm_fw");
}
