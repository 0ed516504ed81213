/* SPDX-License-Identifier: Apache-2.0 */
/* bench_tlm — figures for upright_telemetry (a benchmark, not a test):
 * time per tlm_step on this host with the default telemetry, with raw-IMU
 * frames at every step, and with 8 command frames per step to decode;
 * sizes of the state. Prints figures only. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "tlm.h"

static unsigned long n_tx;
static hal_status_t f_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    (void)f;
    n_tx++;
    return HAL_OK;
}
static int rx_per_step;
static int rx_left;
static hal_status_t f_recv(void *ctx, hal_can_frame_t *f)
{
    (void)ctx;
    if (rx_left <= 0) return HAL_E_AGAIN;
    rx_left--;
    memset(f, 0, sizeof *f);
    f->id = 0x103;
    f->len = 8;
    f->data[0] = TLM_PARAM_OP_GET;
    f->data[1] = 0x01;
    f->data[2] = 0xF0; /* local parameter 0xF001 */
    return HAL_OK;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void bench(const char *what, uint16_t imu_decim, int rx)
{
    hal_can_t can = {f_send, f_recv, NULL, NULL};
    tlm_config_t c;
    tlm_config_default(&c);
    c.imu_decim = imu_decim;
    static tlm_t t;
    tlm_init(&t, &c, NULL, &can);
    fw_snapshot_t s;
    memset(&s, 0, sizeof s);
    hal_imu_sample_t imu;
    memset(&imu, 0, sizeof imu);
    rx_per_step = rx;
    const unsigned long N = 2000000ul;
    n_tx = 0;
    double t0 = now();
    for (unsigned long k = 0; k < N; k++) {
        s.sample_counter = (uint32_t)k;
        s.pitch = (float)(k % 1000u) * 1e-3f;
        rx_left = rx_per_step;
        tlm_step(&t, &s, &imu);
    }
    double dt = now() - t0;
    printf("bench_tlm: %-34s %7.1f ns/step  %.3f frames/step\n", what, dt / (double)N * 1e9, (double)n_tx / (double)N);
}

int main(void)
{
    printf("bench_tlm: sizeof(tlm_t) = %zu bytes, sizeof(tlm_imu_tap_t) = %zu bytes\n", sizeof(tlm_t),
           sizeof(tlm_imu_tap_t));
    bench("default telemetry, 500 Hz", 0, 0);
    bench("+ raw IMU every step", 1, 0);
    bench("+ 8 parameter requests per step", 0, 8);
    return 0;
}
