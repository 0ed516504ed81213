/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_status.c — the one error convention (hal/hal_status.h): every init
 * of the firmware paths answers HAL_OK for its defaults and the documented
 * hal_status_t code for a bad argument or setting, and the modules' local
 * names are those codes.
 */
#include <math.h>
#include <stddef.h>

#include "../common/tcase.h"
#include "ctl_balance.h"
#include "ctl_supervisor.h"
#include "fusion.h"
#include "fw_app.h"
#include "sim_board.h"
#include "tlm.h"

static void test_names(void)
{
    CHECK_EQ(FUSION_OK, HAL_OK);
    CHECK_EQ(CTL_OK, HAL_OK);
    CHECK_EQ(TLM_OK, HAL_OK);
    CHECK_EQ(FUSION_E_SETTINGS, HAL_E_RANGE);
    CHECK_EQ(CTL_E_SETTINGS, HAL_E_RANGE);
    CHECK_EQ(TLM_E_CONFIG, HAL_E_RANGE);
    CHECK_EQ(FUSION_E_CONSTRAINT, HAL_E_CONSTRAINT);
    CHECK_EQ(CTL_E_CONSTRAINT, HAL_E_CONSTRAINT);
}

static void test_modules(void)
{
    fusion_settings_t fs;
    fusion_settings_default(&fs);
    static fusion_t f;
    CHECK_EQ(fusion_init(&f, &fs), HAL_OK);
    fs.rate_hz = NAN;
    CHECK_EQ(fusion_init(&f, &fs), HAL_E_RANGE);
    CHECK_EQ(fusion_settings_check(&fs), HAL_E_RANGE);
    fusion_settings_default(&fs);
    fs.init_time_s = fs.init_timeout_s; /* each in range, joint check init_before_timeout fails */
    CHECK_EQ(fusion_init(&f, &fs), HAL_E_CONSTRAINT);

    ctl_balance_settings_t bs;
    ctl_balance_settings_default(&bs);
    ctl_balance_t b;
    CHECK_EQ(ctl_balance_init(&b, &bs, 0.002f), HAL_OK);
    CHECK_EQ(ctl_balance_init(&b, &bs, 1.0f), HAL_E_RANGE); /* dt beyond 1/20 s */
    bs.kp = -1.0f;
    CHECK_EQ(ctl_balance_set(&b, &bs), HAL_E_RANGE);

    ctl_sup_settings_t ss;
    ctl_sup_settings_default(&ss);
    ctl_supervisor_t s;
    CHECK_EQ(ctl_sup_init(&s, &ss, 0.002f), HAL_OK);
    CHECK_EQ(ctl_sup_init(&s, NULL, 0.002f), HAL_E_RANGE);
    ss.supply_max_v = ss.supply_min_v; /* each in range, the supply window empty */
    CHECK_EQ(ctl_sup_set(&s, &ss), HAL_E_CONSTRAINT);

    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops = {0};
    static tlm_t t;
    CHECK_EQ(tlm_init(&t, &tc, &ops, NULL), HAL_OK);
    tc.base_id = 0x101u; /* not a multiple of 0x20 */
    CHECK_EQ(tlm_init(&t, &tc, &ops, NULL), HAL_E_RANGE);
}

static void test_fw_app_init(void)
{
    static sim_board_t bd;
    static fw_app_t app;
    fw_config_t c;
    fw_config_default(&c);
    sim_board_init(&bd, 1);
    CHECK_EQ(fw_app_init(&app, &c, &bd.board), HAL_OK);
    CHECK_EQ(fw_app_init(NULL, &c, &bd.board), HAL_E_PARAM);
    hal_board_t nb = bd.board;
    nb.motor = NULL;
    CHECK_EQ(fw_app_init(&app, &c, &nb), HAL_E_PARAM);
    fw_config_t b = c;
    b.rate_hz = 10.0f;
    CHECK_EQ(fw_app_init(&app, &b, &bd.board), HAL_E_RANGE);
    b = c;
    b.watchdog_ms = 1u;
    CHECK_EQ(fw_app_init(&app, &b, &bd.board), HAL_E_RANGE);
    b = c;
    b.fusion.gyr_noise = NAN; /* refused by fusion_init: its code passes through */
    CHECK_EQ(fw_app_init(&app, &b, &bd.board), HAL_E_RANGE);
    b = c;
    b.sup.stale_time_s = 0.0f;
    CHECK_EQ(fw_app_init(&app, &b, &bd.board), HAL_E_RANGE);
    b = c;
    b.sup.tilt_pitch_limit = 0.05f; /* in range, below arm_pitch_max: a joint constraint fails */
    CHECK_EQ(fw_app_init(&app, &b, &bd.board), HAL_E_CONSTRAINT);
    b = c;
    b.require_power = 1;
    nb = bd.board;
    nb.power = NULL;
    CHECK_EQ(fw_app_init(&app, &b, &nb), HAL_E_PARAM);
}

int main(int argc, char **argv)
{
    static const struct tcase cases[] = {
        {"names", test_names}, {"modules", test_modules}, {"fw_app_init", test_fw_app_init}};
    return tcase_main(cases, sizeof cases / sizeof cases[0], argc, argv);
}
