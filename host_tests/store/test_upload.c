/* SPDX-License-Identifier: Apache-2.0 */
/* test_upload — upright-canmon --upload (tools/canmon/upload.h) against the
 * real firmware step and CAN handler (host HAL, RAM flash), through an
 * in-memory link whose clock is the board's virtual clock: a parameter file
 * is set and stored (values in force and in the flash); a parameter the
 * vehicle refuses (not while balancing) stops the upload before the store
 * command, nothing stored; the store refused while balancing is reported;
 * no answer times out (virtual time); a bad file sends nothing; a
 * calibration (cal.*) is set and stored, its matrix finished in a second
 * pass when an element alone would break the determinant constraint, and
 * refused while balancing. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../common/tcase.h"
#include "flash_ram.h"
#include "fw_app.h"
#include "fw_store.h"
#include "hal_host.h"
#include "tlm.h"
#include "tlm_fw_app.h"
#include "upload.h"

static hal_host_t H;
static hal_board_t board;
static host_flash_t fl;
static fw_app_t app;
static tlm_t T;
static uint32_t k, n_sent;
static int drop_all;
static FILE *out;

static void step1(void)
{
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
}

static int l_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    n_sent++;
    if (!drop_all) (void)hal_host_can_inject(&H.can, f);
    return 0;
}

static uint32_t l_now(void *ctx)
{
    (void)ctx;
    return H.clock.now_us / 1000u;
}

static int l_recv(void *ctx, hal_can_frame_t *f, int timeout_ms)
{
    uint32_t t0 = l_now(ctx);
    for (;;) {
        if (hal_host_can_take(&H.can, f) == HAL_OK) return 1;
        if (l_now(ctx) - t0 >= (uint32_t)timeout_ms) return 0;
        step1();
    }
}

static const canmon_link_t g_link = {l_send, l_recv, l_now, NULL};

static void start(void)
{
    static fw_config_t cfg;
    fw_config_default(&cfg);
    CHECK(hal_host_board(&H, 0u, 2000u, 36.0f, NULL, &board) == HAL_OK);
    CHECK(host_flash_init(&fl, 4096u) == HAL_OK);
    board.flash = &fl.hal;
    CHECK(fw_app_init(&app, &cfg, &board) == 0);
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    CHECK(tlm_init(&T, &tc, &ops, board.can) == TLM_OK);
    fw_app_set_telemetry(&app, tlm_fw_hook, &T);
    n_sent = 0;
    drop_all = 0;
    for (int i = 0; i < 300; i++) step1();
}

static const char *write_file(const char *name, const char *text)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%ld_%s", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid(), name);
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
    return path;
}

static void test_upload_and_store(void)
{
    start();
    const char *p =
        write_file("upright_upload_ok.txt", "upright-params 1\nctl.kp = 950.5 N*m/rad\nctl.kd = 97 N*m*s/rad\n"
                                            "sup.deadline_miss_max = 7 ticks\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 0);
    float v;
    CHECK(fw_param_get(&app, 100, &v) == HAL_OK && v == 950.5f);
    CHECK(fw_param_get(&app, 208, &v) == HAL_OK && v == 7.0f);
    fw_config_t d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&fl.hal, &d, &st), FW_STORE_OK);
    CHECK(d.ctl.kp == 950.5f && d.ctl.kd == 97.0f && d.sup.deadline_miss_max == 7u && st.seq == 1u);
    CHECK_EQ(n_sent, 4u);
    /* --no-store: set only */
    p = write_file("upright_upload_ok2.txt", "upright-params 1\nctl.kp = 951 N*m/rad\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 0, out), 0);
    CHECK_EQ(fl.n_erase, 1u);
    remove(p);
}

/* A calibration file: every cal.* set and stored; a matrix whose
 * determinant passes out of its range on the way (0.5 x 1 x 1, then 0.5 x
 * 0.5: 0.25 < 0.5) is finished by the second pass (2 last: 0.5 x 0.5 x 2). */
static void test_upload_calibration(void)
{
    start();
    const char *p =
        write_file("upright_upload_cal.txt", "upright-params 1\ncal.gyr_bias_z = -0.0125 rad/s\ncal.acc_m_00 = 0.5\n"
                                             "cal.acc_m_11 = 0.5\ncal.acc_m_22 = 2\ncal.mag_hard_y = 12.5 uT\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 0);
    CHECK_EQ(n_sent, 7u); /* 5 sets, acc_m_11 again, the store */
    CHECK(app.cfg.cal.gyr_bias[2] == -0.0125f && app.cfg.cal.acc_m[0] == 0.5f && app.cfg.cal.acc_m[4] == 0.5f &&
          app.cfg.cal.acc_m[8] == 2.0f && app.cfg.cal.mag_hard[1] == 12.5f);
    fw_config_t d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&fl.hal, &d, &st), FW_STORE_OK);
    CHECK(memcmp(&d.cal, &app.cfg.cal, sizeof d.cal) == 0);
    remove(p);
}

/* A calibration while balancing: its first line is refused (class
 * DISARMED), the upload stops before the store. */
static void test_calibration_refused_while_balancing(void)
{
    start();
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    for (int i = 0; i < 600; i++) step1();
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING);
    const char *p = write_file("upright_upload_calb.txt", "upright-params 1\ncal.gyr_bias_x = 0.01 rad/s\n"
                                                          "cal.gyr_bias_y = 0.01 rad/s\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 1);
    CHECK_EQ(n_sent, 1u);
    CHECK_EQ(fl.n_erase, 0u);
    CHECK(app.cfg.cal.gyr_bias[0] == 0.0f && app.cal_identity == 1u);
    remove(p);
}

static void test_refused_while_balancing(void)
{
    start();
    fw_app_command(&app, FW_CMD_ARM_REQUEST);
    for (int i = 0; i < 600; i++) step1();
    CHECK_EQ(fw_app_snapshot(&app)->sup_state, CTL_SUP_BALANCING);
    /* ctl.torque_per_duty is not live: refused, the upload stops, nothing stored */
    const char *p =
        write_file("upright_upload_busy.txt", "upright-params 1\nctl.kp = 952 N*m/rad\nctl.torque_per_duty = 40 N*m\n"
                                              "ctl.kd = 90 N*m*s/rad\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 1);
    CHECK_EQ(n_sent, 2u); /* kp, then the refused one; not kd, not the store */
    CHECK_EQ(fl.n_erase, 0u);
    /* all live: set, but the store is refused while balancing */
    p = write_file("upright_upload_busy2.txt", "upright-params 1\nctl.kp = 953 N*m/rad\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 1);
    CHECK_EQ(fl.n_erase, 0u);
    float v;
    CHECK(fw_param_get(&app, 100, &v) == HAL_OK && v == 953.0f);
    remove(p);
}

static void test_no_answer_and_bad_file(void)
{
    start();
    drop_all = 1;
    const char *p = write_file("upright_upload_t.txt", "upright-params 1\nctl.kp = 952 N*m/rad\n");
    uint32_t t0 = H.clock.now_us;
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 1);
    CHECK(H.clock.now_us - t0 >= UPLOAD_TIMEOUT_MS * 1000u); /* waited its timeout, in the board's time */
    CHECK_EQ(n_sent, 1u);
    drop_all = 0;
    n_sent = 0;
    p = write_file("upright_upload_bad.txt", "upright-params 1\nctl.kp = 952 N*m/rad\nctl.kp = 1e9 N*m/rad\n");
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 2);
    p = write_file("upright_upload_bad.txt", "upright-params 1\ncal.acc_m_00 = 3\n"); /* range 0.5 .. 2 */
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 2);
    p = write_file("upright_upload_bad.txt", "upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\n"
                                             "cal.acc_m_22 = 0.6\n"); /* det 0.216 */
    CHECK_EQ(canmon_upload(&g_link, 0x100u, p, 1, out), 2);
    CHECK_EQ(canmon_upload(&g_link, 0x100u, "/nonexistent/params.txt", 1, out), 2);
    CHECK_EQ(n_sent, 0u);
    remove(p);
}

static const struct tcase k_cases[] = {
    {"upload_and_store", test_upload_and_store},
    {"refused_while_balancing", test_refused_while_balancing},
    {"upload_calibration", test_upload_calibration},
    {"calibration_refused_while_balancing", test_calibration_refused_while_balancing},
    {"no_answer_and_bad_file", test_no_answer_and_bad_file},
};

int main(int argc, char **argv)
{
    out = stdout;
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
