/* SPDX-License-Identifier: Apache-2.0 */
/* ride_to_can — sends an IMU trace (CSV, read with hal/host/trace_csv.h)
 * through upright_telemetry's raw-IMU frames, one sample per step
 * (TLM_PARAM_IMU_DECIM = 1), and writes the frames as a candump -L log:
 * what a vehicle streaming its raw IMU over CAN would put on the bus.
 * usage: ride_to_can TRACE.csv OUT.log RATE_HZ */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tlm.h"
#include "trace_csv.h"

static FILE *out;
static double t_now;
static hal_status_t f_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    fprintf(out, "(%.6f) can0 %03X#", t_now, f->id);
    for (unsigned i = 0; i < f->len; i++) fprintf(out, "%02X", f->data[i]);
    fputc('\n', out);
    return HAL_OK;
}
static hal_status_t f_recv(void *ctx, hal_can_frame_t *f)
{
    (void)ctx;
    (void)f;
    return HAL_E_AGAIN;
}

int main(int argc, char **argv)
{
    static trace_csv_t r;
    if (argc != 4) {
        fprintf(stderr, "usage: ride_to_can TRACE.csv OUT.log RATE_HZ\n");
        return 2;
    }
    if (trace_csv_open(&r, argv[1]) != 0) {
        fprintf(stderr, "%s\n", trace_csv_error(&r));
        return 1;
    }
    out = fopen(argv[2], "w");
    if (!out) {
        perror(argv[2]);
        return 1;
    }
    hal_can_t can = {f_send, f_recv, NULL, NULL};
    tlm_config_t c;
    tlm_config_default(&c);
    c.rate_hz = (uint32_t)atoi(argv[3]);
    c.imu_decim = 1;
    tlm_t t;
    if (tlm_init(&t, &c, NULL, &can) != TLM_OK) {
        fprintf(stderr, "bad rate\n");
        return 2;
    }
    fw_snapshot_t s;
    memset(&s, 0, sizeof s);
    int rc;
    unsigned long n = 0;
    while ((rc = trace_csv_next(&r)) == TRACE_CSV_ROW) {
        const hal_imu_sample_t *x = trace_csv_sample(&r);
        t_now = 1700000000.0 + r.t_s;
        s.sample_counter = (uint32_t)++n;
        s.t_us = x->t_us;
        tlm_step(&t, &s, x);
    }
    if (rc == TRACE_CSV_ERR) {
        fprintf(stderr, "%s\n", trace_csv_error(&r));
        return 1;
    }
    trace_csv_close(&r);
    fclose(out);
    fprintf(stderr, "ride_to_can: %lu samples, %u frames\n", n, t.st.tx_frames);
    return 0;
}
