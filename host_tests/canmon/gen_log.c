/* SPDX-License-Identifier: Apache-2.0 */
/* gen_log — writes a candump -L log of a synthetic ride packed by
 * upright_telemetry (tlm_step on a fake CAN port), with known defects:
 * dropped frames (counter gaps), a 1 s outage of one message (stale),
 * malformed lines and frames, error frames, foreign frames. Also writes
 * what the monitor must find:
 *   EXPECT.csv   t_s,msg,signal,value  (value as packed, before quantisation)
 *   EXPECT.json  counts (lost per message, bad frames, bus errors, ...)
 *   IMU.csv      the raw IMU samples sent (t_us, gyr, acc, mag, mag_valid)
 * usage: gen_log LOG EXPECT_PREFIX [--base-id ID] [--seconds S] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fusion.h" /* FUSION_FLAG_* */
#include "tlm.h"

#define MAXF 256
static hal_can_frame_t q[MAXF];
static unsigned nq;
static hal_status_t f_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    if (nq >= MAXF) return HAL_E_AGAIN;
    q[nq++] = *f;
    return HAL_OK;
}
static hal_status_t f_recv(void *ctx, hal_can_frame_t *f)
{
    (void)ctx;
    (void)f;
    return HAL_E_AGAIN;
}
static hal_status_t f_status(void *ctx, hal_can_status_t *st)
{
    (void)ctx;
    memset(st, 0, sizeof *st);
    return HAL_OK;
}

static FILE *lg, *ex, *imuf;
static unsigned long sent_per[TLM_ID_BLOCK], lost_per[TLM_ID_BLOCK];

/* decimal factor as in the DBC (the C table holds floats) */
static double dec(float v)
{
    char b[32];
    snprintf(b, sizeof b, "%.7g", (double)v);
    return strtod(b, NULL);
}

static void logline(double t, const char *rest)
{
    fprintf(lg, "(%.6f) can0 %s\n", t, rest);
}

static void write_frame(double t, const hal_can_frame_t *f)
{
    fprintf(lg, "(%.6f) can0 %03X#", t, f->id);
    for (unsigned i = 0; i < f->len; i++) fprintf(lg, "%02X", f->data[i]);
    fputc('\n', lg);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: gen_log LOG EXPECT_PREFIX [--base-id ID] [--seconds S]\n");
        return 2;
    }
    uint32_t base = 0x100;
    double secs = 10.0;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--base-id") == 0)
            base = (uint32_t)strtoul(argv[i + 1], NULL, 0);
        else if (strcmp(argv[i], "--seconds") == 0)
            secs = atof(argv[i + 1]);
    }
    char p[512];
    lg = fopen(argv[1], "w");
    snprintf(p, sizeof p, "%s.csv", argv[2]);
    ex = fopen(p, "w");
    snprintf(p, sizeof p, "%s_imu.csv", argv[2]);
    imuf = fopen(p, "w");
    if (!lg || !ex || !imuf) {
        perror("gen_log");
        return 1;
    }
    fprintf(ex, "t_s,msg,signal,value\n");
    fprintf(imuf, "t_us,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,mag_valid\n");

    hal_can_t can = {f_send, f_recv, f_status, NULL};
    tlm_config_t c;
    tlm_config_default(&c);
    c.base_id = base;
    c.rate_hz = 500;
    c.imu_decim = 5; /* raw-IMU frames at 100 Hz */
    c.cycles_per_us = 168;
    tlm_t t;
    if (tlm_init(&t, &c, NULL, &can) != TLM_OK) {
        fprintf(stderr, "tlm_init failed\n");
        return 1;
    }
    fw_snapshot_t s;
    memset(&s, 0, sizeof s);
    hal_imu_sample_t imu;
    memset(&imu, 0, sizeof imu);
    const double t0 = 1700000000.0;
    unsigned long steps = (unsigned long)(secs * 500.0);
    unsigned long imu_rows = 0, imu_lost = 0, state_changes = 0;
    unsigned prev_state = 0;
    for (unsigned long k = 1; k <= steps; k++) {
        float ts = (float)k / 500.0f;
        s.sample_counter = (uint32_t)k;
        s.t_us = (uint32_t)(4294000000u + (uint32_t)k * 2000u); /* wraps after ~0.5 s */
        s.pitch = 0.3f * sinf(3.14159f * ts);
        s.roll = 0.1f * cosf(ts);
        s.yaw = remainderf(0.5f * ts, 6.2831853f);
        s.pitch_rate = 0.3f * 3.14159f * cosf(3.14159f * ts);
        s.cmd[0] = 0.8f * sinf(2.0f * ts);
        s.cmd[1] = -0.8f * sinf(2.0f * ts + 0.3f);
        s.pitch_setpoint = 0.01f * sinf(ts);
        s.speed_est = 2.0f * sinf(0.2f * ts);
        s.bias[0] = 0.001f * ts;
        s.bias[1] = -0.002f;
        s.bias[2] = 0.0003f * sinf(ts);
        s.fusion_flags = ((unsigned)(ts / 2.0f) & 1u) ? FUSION_FLAG_AT_REST : FUSION_FLAG_ACC_REJECTED;
        if (ts > 8.5f) s.fusion_flags |= FUSION_FLAG_FAULT;
        s.sup_state = ts < 2.0f ? 1 : ts < 6.0f ? 2 : 4;
        s.stop_reason = ts < 6.0f ? 0 : 3;
        s.motors_enabled = (s.sup_state == 2);
        s.overruns = (uint32_t)(ts * 2.0f);
        s.step_cycles = 16800u + (uint32_t)(k % 100u);
        if (k > 1 && s.sup_state != prev_state) state_changes++;
        prev_state = s.sup_state;
        imu.t_us = s.t_us;
        imu.gyr[0] = 2.0f * sinf(ts);
        imu.gyr[1] = -1.0f + 0.1f * ts;
        imu.gyr[2] = 0.05f;
        imu.acc[0] = 0.5f * sinf(ts);
        imu.acc[1] = 0.2f;
        imu.acc[2] = 9.81f + 0.1f * cosf(3.0f * ts);
        imu.mag[0] = 20.0f;
        imu.mag[1] = -30.0f * cosf(ts);
        imu.mag[2] = 40.0f;
        imu.flags = (k % 10u == 0u) ? HAL_IMU_MAG_VALID : 0u;
        nq = 0;
        tlm_step(&t, &s, &imu);
        double tf = t0 + (double)k / 500.0;
        int imu_dropped = 0;
        for (unsigned i = 0; i < nq; i++) {
            uint32_t off = q[i].id - base;
            unsigned long n = sent_per[off]++;
            int drop = 0;
            if (off == TLM_OFF_ATTITUDE && (n == 100 || n == 250 || n == 251 + 5 || n == 700)) drop = 1;
            if (off == TLM_OFF_CONTROL && (n == 333 || n == 334 - 200)) drop = 1;
            if (off == TLM_OFF_LOOP && n == 42) drop = 1;
            if (off == TLM_OFF_FUSION && ts > 3.0f && ts <= 4.0f) drop = 1; /* 1 s outage: stale */
            if (off == TLM_OFF_IMU_GYRO && n == 77) drop = 1;               /* one IMU sample incomplete */
            if (drop) {
                lost_per[off]++;
                if (off == TLM_OFF_IMU_GYRO) imu_dropped = 1;
                continue;
            }
            write_frame(tf, &q[i]);
            const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
            for (size_t j = 0; j < m->n_sigs; j++) {
                const tlm_sig_desc_t *sg = tlm_msg_sig(m, j);
                double v = sg->is_float ? (double)tlm_sig_get(sg, q[i].data)
                                        : (double)tlm_sig_get_int(sg, q[i].data) * dec(sg->factor);
                fprintf(ex, "%.6f,%s,%s,%.9g\n", tf, m->name, sg->name, v);
            }
            if (off == TLM_OFF_IMU_TIME) {
                if (imu_dropped)
                    imu_lost++;
                else {
                    fprintf(imuf, "%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", imu.t_us, (double)imu.gyr[0],
                            (double)imu.gyr[1], (double)imu.gyr[2], (double)imu.acc[0], (double)imu.acc[1],
                            (double)imu.acc[2], (double)imu.mag[0], (double)imu.mag[1], (double)imu.mag[2],
                            (imu.flags & HAL_IMU_MAG_VALID) ? 1 : 0);
                    imu_rows++;
                }
            }
        }
        /* defects, at fixed times */
        char b[128];
        if (k == 1000) {
            logline(tf, "hello world"); /* bad line */
            snprintf(b, sizeof b, "%03X#0102", base + TLM_OFF_ATTITUDE);
            logline(tf, b); /* wrong length */
            snprintf(b, sizeof b, "%03X#00", base + 0x05);
            logline(tf, b); /* unknown id */
            snprintf(b, sizeof b, "%03X#R", base + TLM_OFF_ATTITUDE);
            logline(tf, b); /* RTR */
            snprintf(b, sizeof b, "%03X##0112233", base + TLM_OFF_ATTITUDE);
            logline(tf, b);                           /* CAN FD */
            logline(tf, "20000004#0000080000000000"); /* error frame: controller */
            logline(tf, "12345678#00");               /* foreign, extended */
            logline(tf, "7FF#00");                    /* foreign */
            snprintf(b, sizeof b, "%03X#001122334455667788", base + TLM_OFF_ATTITUDE);
            logline(tf, b);                                             /* 9 bytes */
            fprintf(lg, "(abc) can0 111#00\n");                         /* bad time */
            logline(tf, "XYZ#00");                                      /* bad id */
            fprintf(lg, "(%.6f) can0 20000040#0000000000000000\n", tf); /* error frame: bus off */
            snprintf(b, sizeof b, "%03X#E803F4FF0000", base + TLM_OFF_CMD_DRIVE);
            logline(tf, b); /* host command (DLC 6) */
        }
    }
    fclose(lg);
    fclose(ex);
    fclose(imuf);
    snprintf(p, sizeof p, "%s.json", argv[2]);
    FILE *j = fopen(p, "w");
    if (!j) {
        perror(p);
        return 1;
    }
    unsigned long lost = 0;
    fprintf(j, "{\"lost_per\": {");
    int first = 1;
    for (uint32_t off = 0; off < TLM_ID_BLOCK; off++) {
        const tlm_msg_desc_t *m = tlm_msg_by_offset(off);
        if (!m || !sent_per[off]) continue;
        lost += lost_per[off];
        fprintf(j, "%s\"%s\": %lu", first ? "" : ", ", m->name, lost_per[off]);
        first = 0;
    }
    fprintf(j,
            "},\n \"lost\": %lu, \"bad\": 8, \"bad_line\": 4, \"bad_length\": 1, \"bad_unknown_id\": 1,"
            " \"bad_rtr\": 1, \"bad_fd\": 1, \"bus_errors\": 2, \"bus_off\": 1, \"foreign\": 2,"
            " \"imu_rows\": %lu, \"imu_lost\": %lu, \"state_changes\": %lu, \"stale_msg\": \"UPR_FusionStatus\"}\n",
            lost, imu_rows, imu_lost, state_changes);
    fclose(j);
    return 0;
}
