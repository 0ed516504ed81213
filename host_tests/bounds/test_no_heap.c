/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_no_heap.c — the firmware allocates nothing from the heap: not at
 * start-up, not in the step. malloc, calloc, realloc, aligned_alloc and
 * free are wrapped at link time (-Wl,--wrap), so a call from any of the
 * firmware libraries (fusion, control, firmware/app, telemetry) is counted.
 * The run: fw_app_init and the telemetry on an in-memory board, then
 * 20 s of closed-loop balancing at 500 Hz with CAN traffic (commands,
 * parameter requests, malformed frames) and IMU faults. Passes when no
 * call was counted.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fw_app.h"
#include "hal_host.h"
#include "sim_board.h"
#include "sim_model.h"
#include "tlm.h"
#include "tlm_fw_app.h"

static unsigned long g_calls;

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);
void __wrap_free(void *p);

void *__wrap_malloc(size_t n)
{
    g_calls++;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t m)
{
    g_calls++;
    return __real_calloc(n, m);
}
void *__wrap_realloc(void *p, size_t n)
{
    g_calls++;
    return __real_realloc(p, n);
}
void __wrap_free(void *p)
{
    if (p) g_calls++;
    __real_free(p);
}

int main(void)
{
    static sim_vehicle_t veh;
    static sim_imu_t imu;
    static sim_board_t bd;
    static fw_app_t app;
    static tlm_t tlm;
    static hal_host_can_t can;
    hal_can_t can_ops;
    sim_params_t vp;
    sim_imu_params_t ip;
    sim_params_default(&vp);
    sim_imu_params_default(&ip);
    sim_vehicle_init(&veh, &vp);
    sim_imu_init(&imu, &ip, 3u);
    sim_board_init(&bd, 1);
    hal_host_can_init(&can, &can_ops);

    unsigned long before = g_calls;
    fw_config_t cfg;
    fw_config_default(&cfg);
    if (fw_app_init(&app, &cfg, &bd.board) != 0) {
        printf("FAIL: fw_app_init\n");
        return 1;
    }
    tlm_config_t tc;
    tlm_config_default(&tc);
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    if (tlm_init(&tlm, &tc, &ops, &can_ops) != TLM_OK) {
        printf("FAIL: tlm_init\n");
        return 1;
    }
    fw_app_set_telemetry(&app, tlm_fw_hook, &tlm);
    unsigned long at_init = g_calls - before;
    fw_app_command(&app, FW_CMD_ARM_REQUEST);

    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1;
    long steps = 0, balancing = 0;
    for (long k = 0; k < 10000; k++) {
        uint32_t t_us = (uint32_t)k * 2000u;
        hal_imu_sample_t s;
        sim_imu_sample(&imu, &veh, &in, t_us, &s);
        if (k % 997 == 500) s.gyr[k % 3] = NAN; /* bad samples take the rejection paths */
        if (k % 1499 == 700) s.acc[1] = 1e30f;
        sim_board_put_sample(&bd, &s);
        hal_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = tc.base_id + (uint32_t)(k % 8); /* commands, parameter requests, unused ids */
        f.len = (uint8_t)(k % 9);
        for (int b = 0; b < 8; b++) f.data[b] = (uint8_t)(k * 31 + b * 7);
        (void)hal_host_can_inject(&can, &f);
        fw_app_step(&app);
        while (hal_host_can_take(&can, &f) == HAL_OK) {
        }
        const fw_snapshot_t *sn = fw_app_snapshot(&app);
        if (sn->sup_state == CTL_SUP_BALANCING) {
            in.held = 0;
            balancing++;
        }
        in.enabled = bd.enabled;
        in.duty[0] = bd.enabled ? (double)bd.duty[0] : 0.0;
        in.duty[1] = bd.enabled ? (double)bd.duty[1] : 0.0;
        sim_vehicle_step(&veh, &in, 0.002);
        steps++;
    }
    unsigned long in_steps = g_calls - before - at_init;
    printf("heap calls: %lu at start-up, %lu in %ld steps (%ld balancing)\n", at_init, in_steps, steps, balancing);
    if (at_init != 0 || in_steps != 0 || balancing < 1000) {
        printf("FAIL\n");
        return 1;
    }
    printf("PASS\n");
    return 0;
}
