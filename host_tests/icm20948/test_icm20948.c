/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_icm20948.c — the ICM-20948 driver (hal/icm20948) against the
 * register-level model (hal/host/icm20948_model). One ctest per case:
 *   test_icm20948 <case>
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hal_host.h"
#include "icm20948.h"
#include "icm20948_model.h"

#include "tcase.h"

#define PI_F 3.14159265358979f
#define G_F  9.80665f

static icm20948_model_t g_model;
static icm20948_t g_dev;
static hal_bus_t g_bus;

static void fresh(void)
{
    icm20948_model_init(&g_model);
    icm20948_model_bus(&g_model, &g_bus);
    memset(&g_dev, 0, sizeof g_dev);
}

static hal_status_t init_default(void)
{
    icm20948_config_t c;
    icm20948_config_default(&c);
    return icm20948_init(&g_dev, &g_bus, &c, NULL);
}

static const float k_zero3[3] = {0.0f, 0.0f, 0.0f};

/* ------------------------------------------------------------------------ */

static void t_probe_config(void)
{
    fresh();
    /* Start from an awkward state: bank 3 selected, junk in config registers. */
    g_model.bank = 3;
    g_model.regs[2][0x01] = 0xFF;
    g_model.regs[2][0x00] = 0x77;
    CHECK_EQ(init_default(), HAL_OK);
    CHECK(icm20948_mag_present(&g_dev));
    CHECK(g_model.bus_calls <= ICM20948_INIT_MAX_BUS_CALLS);
    CHECK(g_model.bus_calls >= 20u);
    /* awake, auto clock */
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x06), 0x01);
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x07), 0x00);
    /* +-2000 dps, DLPF 3, FCHOICE 1 ; +-16 g DLPF 3 */
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x01), (3 << 3) | (3 << 1) | 1);
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x14), (3 << 3) | (3 << 1) | 1);
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x00), 1); /* gyro divider */
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x10), 0); /* accel divider MSB */
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x11), 1); /* accel divider LSB */
    CHECK_NEAR(icm20948_odr_hz(&g_dev), 562.5f, 1e-3f);
    /* data-ready interrupt */
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x11), 0x01);
    /* aux master on, slave 0 reads 9 bytes from AK09916 ST1 */
    CHECK(icm20948_model_peek(&g_model, 0, 0x03) & 0x20);
    CHECK_EQ(icm20948_model_peek(&g_model, 3, 0x03), 0x80 | 0x0C);
    CHECK_EQ(icm20948_model_peek(&g_model, 3, 0x04), 0x10);
    CHECK_EQ(icm20948_model_peek(&g_model, 3, 0x05), 0x80 | 9);
    /* AK09916 in continuous mode 4 (100 Hz) */
    CHECK_EQ(g_model.ak[0x31], 0x08);
    CHECK(g_model.slv4_transactions >= 4u);
    /* bank 0 left selected */
    CHECK_EQ(g_model.bank, 0);
    /* the driver waited for the reset and the start-up (bounded delays) */
    CHECK(g_model.delay_us_total >= 10000u);
    CHECK(g_model.delay_us_total <= 200000u);
    printf("init: %u bus calls, %llu us of delays\n", (unsigned)g_model.bus_calls,
           (unsigned long long)g_model.delay_us_total);
}

static void t_config_matrix(void)
{
    static const uint16_t gfs[4] = {250, 500, 1000, 2000};
    static const uint8_t afs[4] = {2, 4, 8, 16};
    static const uint16_t odr[5] = {5, 100, 500, 1000, 1125};
    static const uint8_t divs[5] = {224, 10, 1, 0, 0};
    for (unsigned i = 0; i < 4u; i++) {
        for (uint8_t dl = 0; dl < 8u; dl++) {
            fresh();
            icm20948_config_t c;
            icm20948_config_default(&c);
            c.gyro_fs_dps = gfs[i];
            c.accel_fs_g = afs[3u - i];
            c.gyro_dlpf = dl;
            c.accel_dlpf = (uint8_t)(7u - dl);
            c.odr_hz = odr[(i + dl) % 5u];
            c.use_mag = (uint8_t)(dl & 1u);
            c.spi = (uint8_t)(i & 1u);
            CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
            CHECK_EQ((icm20948_model_peek(&g_model, 0, 0x03) & 0x10) != 0, i & 1u); /* I2C_IF_DIS on SPI */
            CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x01), ((unsigned)dl << 3) | (i << 1) | 1u);
            CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x14), ((7u - dl) << 3) | ((3u - i) << 1) | 1u);
            CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x00), divs[(i + dl) % 5u]);
            CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x11), divs[(i + dl) % 5u]);
            CHECK_EQ(icm20948_mag_present(&g_dev), dl & 1u);
            CHECK_EQ((icm20948_model_peek(&g_model, 0, 0x03) & 0x20) != 0, dl & 1u);
        }
    }
}

static void t_bad_config(void)
{
    icm20948_config_t good, c;
    icm20948_config_default(&good);
    for (int k = 0; k < 7; k++) {
        fresh();
        c = good;
        switch (k) {
        case 0:
            c.gyro_fs_dps = 300;
            break;
        case 1:
            c.accel_fs_g = 3;
            break;
        case 2:
            c.gyro_dlpf = 8;
            break;
        case 3:
            c.accel_dlpf = 9;
            break;
        case 4:
            c.odr_hz = 4;
            break;
        case 5:
            c.odr_hz = 1126;
            break;
        default:
            c.timeout_us = 0;
            break;
        }
        CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_E_PARAM);
        CHECK_EQ(g_model.bus_calls, 0); /* refused before touching the bus */
    }
    fresh();
    CHECK_EQ(icm20948_init(&g_dev, NULL, &good, NULL), HAL_E_PARAM);
    CHECK_EQ(icm20948_init(NULL, &g_bus, &good, NULL), HAL_E_PARAM);
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, NULL, NULL), HAL_E_PARAM);
}

/* Full-scale physical values per setting and the size of one LSB. */
static void t_scaling(void)
{
    static const uint16_t gfs[4] = {250, 500, 1000, 2000};
    static const float glsb[4] = {131.0f, 65.5f, 32.8f, 16.4f};
    static const uint8_t afs[4] = {2, 4, 8, 16};
    static const float alsb[4] = {16384.0f, 8192.0f, 4096.0f, 2048.0f};
    unsigned checked = 0;
    for (unsigned gi = 0; gi < 4u; gi++) {
        for (unsigned ai = 0; ai < 4u; ai++) {
            fresh();
            icm20948_config_t c;
            icm20948_config_default(&c);
            c.gyro_fs_dps = gfs[gi];
            c.accel_fs_g = afs[ai];
            CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
            const float g_max = 32767.0f / glsb[gi] * (PI_F / 180.0f); /* rad/s */
            const float a_max = 32767.0f / alsb[ai] * G_F;             /* m/s^2 */
            const float g_step = (PI_F / 180.0f) / glsb[gi];
            const float a_step = G_F / alsb[ai];
            for (int k = -20; k <= 20; k++) {
                float f = (float)k / 20.0f * 0.999f;
                /* different value on every axis, signs mixed */
                float gyr[3] = {f * g_max, -0.61f * f * g_max, 0.37f * f * g_max + 0.3f * g_step};
                float acc[3] = {-0.83f * f * a_max, f * a_max, 0.52f * f * a_max - 0.4f * a_step};
                float mag[3] = {f * 4800.0f, -0.7f * f * 4800.0f + 0.05f, 0.33f * f * 4800.0f};
                icm20948_model_set_mag(&g_model, mag);
                icm20948_model_set_imu(&g_model, gyr, acc, 20.0f + 10.0f * f);
                icm20948_sample_t s;
                CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
                for (int i = 0; i < 3; i++) {
                    CHECK_NEAR(s.gyr[i], gyr[i], g_step * 1.0001f);
                    CHECK_NEAR(s.acc[i], acc[i], a_step * 1.0001f);
                    CHECK_NEAR(s.mag[i], mag[i], 0.15f * 1.0001f);
                }
                CHECK_NEAR(s.temp_c, 20.0f + 10.0f * f, 1.0f / 333.87f + 1e-4f);
                CHECK_EQ(s.flags & (HAL_IMU_GYR_OVERRANGE | HAL_IMU_ACC_OVERRANGE | HAL_IMU_MAG_OVERRANGE), 0);
                CHECK(s.flags & HAL_IMU_MAG_VALID);
                checked++;
            }
        }
    }
    printf("scaling: %u samples x 9 axes within 1 LSB\n", checked);
}

/* The AK09916 axes as the chip holds them: independent of the driver. */
static void t_mag_axes(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    const float mag[3] = {15.0f, 30.0f, -45.0f}; /* uT, accel/gyro frame */
    icm20948_model_set_mag(&g_model, mag);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    /* EXT_SLV_SENS_DATA_00.. = ST1, HXL, HXH, HYL, HYH, HZL, HZH, TMPS, ST2 */
    const uint8_t *e = &g_model.regs[0][0x3B];
    CHECK_EQ(e[0] & 1, 1);
    CHECK_EQ((int16_t)(uint16_t)(e[1] | (e[2] << 8)), 100);  /* X = +X */
    CHECK_EQ((int16_t)(uint16_t)(e[3] | (e[4] << 8)), -200); /* Y_ak = -Y */
    CHECK_EQ((int16_t)(uint16_t)(e[5] | (e[6] << 8)), 300);  /* Z_ak = -Z */
    icm20948_sample_t s;
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK_EQ(s.mag_raw[0], 100);
    CHECK_EQ(s.mag_raw[1], -200);
    CHECK_EQ(s.mag_raw[2], 300);
    CHECK_NEAR(s.mag[0], 15.0f, 1e-4f);
    CHECK_NEAR(s.mag[1], 30.0f, 1e-4f);
    CHECK_NEAR(s.mag[2], -45.0f, 1e-4f);
}

/* Driver conversion from hand-made raw bytes (no model involved). */
static void t_convert_raw(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK); /* +-2000 dps, +-16 g */
    uint8_t raw[ICM20948_BURST_LEN] = {0};
    /* accel x = 2048 (1 g), y = -4096 (-2 g), z = 32767 (saturated) */
    raw[0] = 0x08;
    raw[1] = 0x00;
    raw[2] = 0xF0;
    raw[3] = 0x00;
    raw[4] = 0x7F;
    raw[5] = 0xFF;
    /* gyro x = 164 (10 dps), y = -32768 (saturated), z = -1 */
    raw[6] = 0x00;
    raw[7] = 0xA4;
    raw[8] = 0x80;
    raw[9] = 0x00;
    raw[10] = 0xFF;
    raw[11] = 0xFF;
    /* temp 3339 -> 21 + 10.001 degC */
    raw[12] = 0x0D;
    raw[13] = 0x0B;
    /* AK: ST1 DRDY, HX=1000, HY=-2000, HZ=500, TMPS, ST2=0 */
    raw[14] = 0x01;
    raw[15] = 0xE8;
    raw[16] = 0x03;
    raw[17] = 0x30;
    raw[18] = 0xF8;
    raw[19] = 0xF4;
    raw[20] = 0x01;
    icm20948_sample_t s;
    icm20948_convert(&g_dev, raw, &s);
    CHECK_NEAR(s.acc[0], G_F, 1e-4f);
    CHECK_NEAR(s.acc[1], -2.0f * G_F, 1e-4f);
    CHECK_NEAR(s.gyr[0], 10.0f * PI_F / 180.0f, 1e-5f);
    CHECK_NEAR(s.gyr[2], -(PI_F / 180.0f) / 16.4f, 1e-7f);
    CHECK_NEAR(s.temp_c, 21.0f + 3339.0f / 333.87f, 1e-4f);
    CHECK(s.flags & HAL_IMU_ACC_OVERRANGE);
    CHECK(s.flags & HAL_IMU_GYR_OVERRANGE);
    CHECK(s.flags & HAL_IMU_MAG_VALID);
    CHECK_NEAR(s.mag[0], 150.0f, 1e-3f); /* X */
    CHECK_NEAR(s.mag[1], 300.0f, 1e-3f); /* -HY */
    CHECK_NEAR(s.mag[2], -75.0f, 1e-3f); /* -HZ */
    /* HOFL: over-range, not valid */
    raw[22] = 0x08;
    icm20948_convert(&g_dev, raw, &s);
    CHECK(s.flags & HAL_IMU_MAG_OVERRANGE);
    CHECK(!(s.flags & HAL_IMU_MAG_VALID));
    /* no DRDY: not valid */
    raw[22] = 0x00;
    raw[14] = 0x00;
    icm20948_convert(&g_dev, raw, &s);
    CHECK(!(s.flags & HAL_IMU_MAG_VALID));
    /* one below full scale is not over-range */
    raw[4] = 0x7F;
    raw[5] = 0xFE;
    raw[8] = 0x80;
    raw[9] = 0x01;
    icm20948_convert(&g_dev, raw, &s);
    CHECK(!(s.flags & (HAL_IMU_ACC_OVERRANGE | HAL_IMU_GYR_OVERRANGE)));
}

static void t_wrong_whoami(void)
{
    fresh();
    g_model.fault = ICM20948_MODEL_F_WRONG_ID;
    CHECK_EQ(init_default(), HAL_E_NODEV);
    CHECK(g_model.bus_calls <= 2u);                         /* bank select + WHO_AM_I, nothing written after */
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x06), 0x41); /* not reset, not woken */
    /* a few other wrong identities */
    static const uint8_t ids[4] = {0x00, 0xFF, 0xE1, 0xEB};
    for (int i = 0; i < 4; i++) {
        fresh();
        g_model.fault = ICM20948_MODEL_F_WRONG_ID;
        g_model.wrong_id = ids[i];
        CHECK_EQ(init_default(), HAL_E_NODEV);
    }
}

/* Make transfer number k fail, for every k a good init uses: init must
 * return that error, after exactly k+1 transfers (no retry, no carrying on). */
static void t_bus_fail_every_step(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    const uint32_t n_good = g_model.bus_calls;
    static const hal_status_t codes[3] = {HAL_E_NACK, HAL_E_TIMEOUT, HAL_E_BUS};
    for (int ci = 0; ci < 3; ci++) {
        for (uint32_t k = 0; k < n_good; k++) {
            fresh();
            g_model.fault = ICM20948_MODEL_F_FAIL;
            g_model.fail_after = k;
            g_model.fail_status = codes[ci];
            hal_status_t st = init_default();
            if (st != codes[ci] || g_model.bus_calls != k + 1u) {
                fprintf(stderr, "fail at transfer %u code %d: init returned %d after %u transfers\n", (unsigned)k,
                        (int)codes[ci], (int)st, (unsigned)g_model.bus_calls);
                g_fail++;
            }
            if (codes[ci] == HAL_E_TIMEOUT) {
                CHECK(g_model.elapsed_us <= ICM20948_DEFAULT_TIMEOUT_US);
            }
        }
    }
    printf("bus failure injected at each of %u init transfers x 3 codes\n", (unsigned)n_good);
}

static void t_reset_timeout(void)
{
    fresh();
    g_model.fault = ICM20948_MODEL_F_RESET_STUCK;
    CHECK_EQ(init_default(), HAL_E_TIMEOUT);
    CHECK(g_model.bus_calls <= 16u);
    CHECK(g_model.delay_us_total <= 50000u);
}

/* Reset that takes a while: up to the poll bound it is waited for, one
 * more and init gives up with HAL_E_TIMEOUT. */
static void t_reset_slow(void)
{
    fresh();
    g_model.reset_busy_reads = 9;
    CHECK_EQ(init_default(), HAL_OK);
    CHECK(icm20948_mag_present(&g_dev));
    fresh();
    g_model.reset_busy_reads = 10;
    CHECK_EQ(init_default(), HAL_E_TIMEOUT);
}

/* Aux I2C master that never completes: magnetometer given up, the ICM part
 * still configured; and the worst case of both slow paths stays within the
 * documented bound on transfers. */
static void t_aux_hang(void)
{
    fresh();
    g_model.fault = ICM20948_MODEL_F_AUX_HANG;
    g_model.reset_busy_reads = 9;
    CHECK_EQ(init_default(), HAL_OK);
    CHECK(!icm20948_mag_present(&g_dev));
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x03) & 0x20, 0);
    CHECK_EQ(icm20948_model_peek(&g_model, 2, 0x01), (3 << 3) | (3 << 1) | 1);
    CHECK(g_model.bus_calls <= ICM20948_INIT_MAX_BUS_CALLS);
    CHECK(g_model.delay_us_total <= 200000u);
    printf("worst-case init: %u bus calls (bound %u), %llu us of delays\n", (unsigned)g_model.bus_calls,
           (unsigned)ICM20948_INIT_MAX_BUS_CALLS, (unsigned long long)g_model.delay_us_total);
    icm20948_sample_t s;
    const float gyr[3] = {0.3f, 0.0f, 0.0f};
    icm20948_model_set_imu(&g_model, gyr, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK_NEAR(s.gyr[0], 0.3f, 0.0011f);
    CHECK(!(s.flags & HAL_IMU_MAG_VALID));
}

/* Every slow path at its limit: reset done at the last poll, each aux
 * transaction done at (about) the last status poll. Still succeeds, within
 * the documented transfer bound. One poll too slow: magnetometer dropped. */
static void t_init_worst_case(void)
{
    fresh();
    g_model.reset_busy_reads = 9;
    g_model.aux_latency_us = 8000; /* + one sample period (889 us): done just before the 10th poll */
    icm20948_config_t c;
    icm20948_config_default(&c);
    c.spi = 1;
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
    CHECK(icm20948_mag_present(&g_dev));
    CHECK(g_model.bus_calls <= ICM20948_INIT_MAX_BUS_CALLS);
    CHECK(g_model.bus_calls >= ICM20948_INIT_MAX_BUS_CALLS - 12u); /* the bound is close, not a guess */
    printf("slowest successful init: %u bus calls (bound %u), %llu us of delays\n", (unsigned)g_model.bus_calls,
           (unsigned)ICM20948_INIT_MAX_BUS_CALLS, (unsigned long long)g_model.delay_us_total);
    fresh();
    g_model.aux_latency_us = 9200;
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
    CHECK(!icm20948_mag_present(&g_dev));
    CHECK(g_model.bus_calls <= ICM20948_INIT_MAX_BUS_CALLS);
}

static void t_read_errors(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    static const hal_status_t codes[3] = {HAL_E_NACK, HAL_E_TIMEOUT, HAL_E_BUS};
    for (int ci = 0; ci < 3; ci++) {
        g_model.fault = ICM20948_MODEL_F_FAIL;
        g_model.fail_after = 0;
        g_model.fail_status = codes[ci];
        uint32_t before = g_model.bus_calls;
        CHECK_EQ(icm20948_read(&g_dev, &s), codes[ci]);
        CHECK_EQ(g_model.bus_calls - before, 1);
        g_model.fault = 0;
        /* recovers: the bank is re-selected once, then one transfer per read */
        before = g_model.bus_calls;
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK_EQ(g_model.bus_calls - before, 2);
        before = g_model.bus_calls;
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK_EQ(g_model.bus_calls - before, 1);
    }
    CHECK_EQ(icm20948_stats(&g_dev)->bus_errors, 3);
    /* hal_imu path propagates too */
    hal_imu_t imu;
    hal_imu_sample_t hs;
    icm20948_bind_imu(&g_dev, &imu);
    g_model.fault = ICM20948_MODEL_F_FAIL;
    g_model.fail_after = 0;
    g_model.fail_status = HAL_E_TIMEOUT;
    CHECK_EQ(imu.read(imu.ctx, &hs), HAL_E_TIMEOUT);
}

static void t_stuck(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    float gyr[3] = {0.1f, 0.2f, 0.3f}, acc[3] = {0.0f, 0.0f, G_F};
    icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK_EQ(icm20948_stats(&g_dev)->same_raw_run, 0);
    g_model.fault = ICM20948_MODEL_F_STUCK;
    for (int i = 1; i <= 7; i++) {
        gyr[0] += 0.01f;
        icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK_EQ(icm20948_stats(&g_dev)->same_raw_run, i);
        CHECK_NEAR(s.gyr[0], 0.1f, 0.001f); /* frozen value keeps coming */
    }
    g_model.fault = 0;
    gyr[0] += 0.01f;
    icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK_EQ(icm20948_stats(&g_dev)->same_raw_run, 0);
    CHECK_EQ(icm20948_stats(&g_dev)->same_raw_max, 7);
}

static void t_saturation(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK); /* +-2000 dps = 34.9 rad/s, +-16 g */
    icm20948_sample_t s;
    const float gsat = 32767.0f / 16.4f * PI_F / 180.0f;
    const float asat = 32767.0f / 2048.0f * G_F;
    /* each axis in turn, each sign */
    for (int ax = 0; ax < 3; ax++) {
        for (int sg = -1; sg <= 1; sg += 2) {
            float gyr[3] = {0.1f, 0.1f, 0.1f}, acc[3] = {0.0f, 0.0f, G_F};
            gyr[ax] = (float)sg * 50.0f;
            icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
            CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
            CHECK(s.flags & HAL_IMU_GYR_OVERRANGE);
            CHECK(!(s.flags & HAL_IMU_ACC_OVERRANGE));
            CHECK_NEAR(s.gyr[ax], (float)sg * gsat, 0.002f);
            gyr[ax] = 0.1f;
            acc[ax] = (float)sg * 200.0f;
            icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
            CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
            CHECK(s.flags & HAL_IMU_ACC_OVERRANGE);
            CHECK(!(s.flags & HAL_IMU_GYR_OVERRANGE));
            CHECK_NEAR(s.acc[ax], (float)sg * asat, 0.01f);
        }
    }
    /* just inside the range: no flag */
    float gyr[3] = {0.99f * gsat, -0.99f * gsat, 0.0f}, acc[3] = {0.99f * asat, -0.99f * asat, 0.0f};
    icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(!(s.flags & (HAL_IMU_GYR_OVERRANGE | HAL_IMU_ACC_OVERRANGE)));
    /* injected saturation fault */
    g_model.fault = ICM20948_MODEL_F_SATURATE;
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_GYR_OVERRANGE);
    CHECK(s.flags & HAL_IMU_ACC_OVERRANGE);
    CHECK(icm20948_stats(&g_dev)->gyr_overrange >= 7u);
    CHECK(icm20948_stats(&g_dev)->acc_overrange >= 7u);
}

static void t_mag_overflow(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    const float big[3] = {10.0f, -6000.0f, 20.0f};
    icm20948_model_set_mag(&g_model, big);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_MAG_OVERRANGE);
    CHECK(!(s.flags & HAL_IMU_MAG_VALID));
    CHECK_EQ(icm20948_stats(&g_dev)->mag_overflows, 1);
    /* back in range: valid again */
    const float ok[3] = {10.0f, -60.0f, 20.0f};
    icm20948_model_set_mag(&g_model, ok);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(!(s.flags & HAL_IMU_MAG_OVERRANGE));
    CHECK(s.flags & HAL_IMU_MAG_VALID);
    CHECK_NEAR(s.mag[1], -60.0f, 0.15f);
}

static void t_mag_missing(void)
{
    fresh();
    g_model.fault = ICM20948_MODEL_F_MAG_MISSING;
    CHECK_EQ(init_default(), HAL_OK);
    CHECK(!icm20948_mag_present(&g_dev));
    CHECK_EQ(icm20948_model_peek(&g_model, 0, 0x03) & 0x20, 0); /* aux master off */
    CHECK(g_model.bus_calls <= ICM20948_INIT_MAX_BUS_CALLS);
    icm20948_sample_t s;
    for (int i = 0; i < 10; i++) {
        float gyr[3] = {0.01f * (float)i, 0.5f, -0.5f}, acc[3] = {1.0f, 2.0f, G_F};
        const float mag[3] = {20.0f, 5.0f, -40.0f};
        icm20948_model_set_mag(&g_model, mag);
        icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK(!(s.flags & HAL_IMU_MAG_VALID));
        CHECK_NEAR(s.gyr[0], gyr[0], 0.0011f);
        CHECK_NEAR(s.acc[2], G_F, 0.005f);
    }
}

/* Magnetometer stops answering while running: the ICM keeps its last copied
 * bytes (with DRDY set); they must not be reported as new measurements. */
static void t_mag_lost_running(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    const float mag[3] = {20.0f, 5.0f, -40.0f};
    icm20948_model_set_mag(&g_model, mag);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_MAG_VALID);
    g_model.fault = ICM20948_MODEL_F_MAG_MISSING;
    for (int i = 0; i < 5; i++) {
        const float mag2[3] = {21.0f + (float)i, 5.0f, -40.0f};
        icm20948_model_set_mag(&g_model, mag2);
        icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK(!(s.flags & HAL_IMU_MAG_VALID));
    }
    CHECK(icm20948_model_peek(&g_model, 0, 0x17) & 0x01); /* SLV0 NACK seen by the chip */
    CHECK_EQ(icm20948_stats(&g_dev)->mag_new, 1);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_stale, 5);
    /* it answers again: new measurements are accepted at once */
    g_model.fault = 0;
    icm20948_model_set_mag(&g_model, mag);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_MAG_VALID);
}

/* A constant, noise-free field from a working magnetometer is not "stale":
 * every one of its measurements is a new sample. */
static void t_mag_constant_field(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    const float mag[3] = {20.0f, 5.0f, -40.0f};
    int valid = 0;
    for (int k = 0; k < 50; k++) {
        if (k % 5 == 0) icm20948_model_set_mag(&g_model, mag);
        icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK_EQ((s.flags & HAL_IMU_MAG_VALID) != 0, k % 5 == 0);
        valid += (s.flags & HAL_IMU_MAG_VALID) != 0;
    }
    CHECK_EQ(valid, 10);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_stale, 0);
}

static void t_mag_drdy(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    const float mag[3] = {20.0f, 5.0f, -40.0f};
    icm20948_model_set_mag(&g_model, mag);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_MAG_VALID);
    /* 562.5 Hz accel/gyro, 100 Hz mag: the next samples carry no new mag */
    for (int i = 0; i < 4; i++) {
        icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK(!(s.flags & HAL_IMU_MAG_VALID));
    }
    /* two measurements without a read in between: overrun counted */
    const float m2[3] = {21.0f, 5.0f, -40.0f}, m3[3] = {22.0f, 5.0f, -40.0f};
    icm20948_model_set_mag(&g_model, m2);
    icm20948_model_set_mag(&g_model, m3);
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    CHECK(s.flags & HAL_IMU_MAG_VALID);
    CHECK_NEAR(s.mag[0], 22.0f, 0.15f);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_overruns, 1);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_new, 2);
}

static void t_data_ready(void)
{
    fresh();
    icm20948_config_t c;
    icm20948_config_default(&c);
    c.poll_drdy = 1;
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
    hal_imu_t imu;
    hal_imu_sample_t hs;
    icm20948_bind_imu(&g_dev, &imu);
    CHECK_EQ(imu.read(imu.ctx, &hs), HAL_E_AGAIN);
    const float gyr[3] = {0.5f, 0.0f, 0.0f}, acc[3] = {0.0f, 0.0f, G_F};
    icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
    CHECK_EQ(imu.read(imu.ctx, &hs), HAL_OK);
    CHECK_NEAR(hs.gyr[0], 0.5f, 0.0011f);
    CHECK_EQ(imu.read(imu.ctx, &hs), HAL_E_AGAIN); /* INT_STATUS_1 cleared by the check */
    CHECK_EQ(icm20948_stats(&g_dev)->drdy_not_ready, 2);
    int ready = -1;
    CHECK_EQ(icm20948_data_ready(&g_dev, &ready), HAL_OK);
    CHECK_EQ(ready, 0);
    icm20948_model_set_imu(&g_model, gyr, acc, 25.0f);
    CHECK_EQ(icm20948_data_ready(&g_dev, &ready), HAL_OK);
    CHECK_EQ(ready, 1);
}

static void t_hal_imu(void)
{
    fresh();
    hal_host_clock_t clk;
    hal_clock_t clk_ops;
    CHECK_EQ(hal_host_clock_init(&clk, 1000u, 2000u, &clk_ops), HAL_OK);
    icm20948_config_t c;
    icm20948_config_default(&c);
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, &clk_ops), HAL_OK);
    hal_imu_t imu;
    icm20948_bind_imu(&g_dev, &imu);
    for (int i = 0; i < 20; i++) {
        uint32_t missed = 0;
        clk_ops.wait_tick(clk_ops.ctx, &missed);
        const float gyr[3] = {0.01f * (float)i, -0.02f, 0.03f};
        const float acc[3] = {0.1f, -0.2f, G_F};
        const float mag[3] = {22.0f + (float)i, 4.0f, -41.0f};
        int newmag = (i % 5) == 0;
        if (newmag) icm20948_model_set_mag(&g_model, mag);
        icm20948_model_set_imu(&g_model, gyr, acc, 30.0f);
        hal_imu_sample_t hs;
        CHECK_EQ(imu.read(imu.ctx, &hs), HAL_OK);
        CHECK_EQ(hs.t_us, clk.now_us);
        CHECK_NEAR(hs.gyr[0], gyr[0], 0.0011f);
        CHECK_NEAR(hs.acc[1], -0.2f, 0.005f);
        CHECK_EQ((hs.flags & HAL_IMU_MAG_VALID) != 0, newmag);
        if (newmag) {
            CHECK_NEAR(hs.mag[0], mag[0], 0.15f);
            CHECK_NEAR(hs.mag[2], mag[2], 0.15f);
        } else {
            CHECK_EQ(hs.mag[0] == 0.0f, 1);
        }
    }
    /* without a clock: nominal period, 1/562.5 Hz = 1778 us */
    fresh();
    CHECK_EQ(icm20948_init(&g_dev, &g_bus, &c, NULL), HAL_OK);
    icm20948_bind_imu(&g_dev, &imu);
    hal_imu_sample_t a, b;
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 30.0f);
    CHECK_EQ(imu.read(imu.ctx, &a), HAL_OK);
    CHECK_EQ(imu.read(imu.ctx, &b), HAL_OK);
    CHECK_EQ(b.t_us - a.t_us, 1778);
}

/* Free-running model, driver read at a 500 Hz tick: samples arrive at
 * 562.5 Hz, the magnetometer at 100 Hz, values follow the input. */
static void t_free_run(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_model_input_t in;
    memset(&in, 0, sizeof in);
    in.temp_c = 30.0f;
    in.mag[0] = 20.0f;
    in.mag[2] = -40.0f;
    uint32_t produced = 0;
    int mag_valid = 0;
    icm20948_sample_t s;
    for (int k = 0; k < 500; k++) { /* 1 s */
        float t = (float)k * 0.002f;
        in.gyr[1] = 0.5f * sinf(6.0f * t);
        in.acc[0] = 1.0f + t;
        in.acc[2] = G_F;
        in.mag[1] = 5.0f + 10.0f * t;
        produced += icm20948_model_run(&g_model, 2000u, &in);
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
        CHECK_NEAR(s.gyr[1], in.gyr[1], 0.0011f);
        CHECK_NEAR(s.acc[0], in.acc[0], 0.005f);
        if (s.flags & HAL_IMU_MAG_VALID) {
            mag_valid++;
            CHECK_NEAR(s.mag[1], in.mag[1], 0.151f);
        }
    }
    CHECK(produced >= 561u && produced <= 563u);
    /* 100 mag measurements; reading at 500 Hz an ODR of 562.5 Hz, the copy
     * of about 1 in 9 is overwritten by the next sample before it is read */
    CHECK(mag_valid >= 85 && mag_valid <= 92);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_stale, 0);
    CHECK_EQ(icm20948_stats(&g_dev)->mag_overruns, 0);
    printf("free run 1 s: %u accel/gyro samples, %d new mag samples\n", (unsigned)produced, mag_valid);
}

static void t_one_burst(void)
{
    fresh();
    CHECK_EQ(init_default(), HAL_OK);
    icm20948_sample_t s;
    icm20948_model_set_imu(&g_model, k_zero3, k_zero3, 25.0f);
    uint32_t calls = g_model.bus_calls, reads = g_model.reads;
    for (int i = 0; i < 100; i++) {
        CHECK_EQ(icm20948_read(&g_dev, &s), HAL_OK);
    }
    CHECK_EQ(g_model.bus_calls - calls, 100);
    CHECK_EQ(g_model.reads - reads, 100);
    CHECK_EQ(ICM20948_BURST_LEN, 23);
}

/* ------------------------------------------------------------------------ */

static const struct tcase k_cases[] = {
    {"probe_config", t_probe_config},
    {"config_matrix", t_config_matrix},
    {"bad_config", t_bad_config},
    {"scaling", t_scaling},
    {"mag_axes", t_mag_axes},
    {"convert_raw", t_convert_raw},
    {"wrong_whoami", t_wrong_whoami},
    {"bus_fail_every_step", t_bus_fail_every_step},
    {"reset_timeout", t_reset_timeout},
    {"read_errors", t_read_errors},
    {"reset_slow", t_reset_slow},
    {"aux_hang", t_aux_hang},
    {"init_worst_case", t_init_worst_case},
    {"stuck", t_stuck},
    {"saturation", t_saturation},
    {"mag_overflow", t_mag_overflow},
    {"mag_missing", t_mag_missing},
    {"mag_lost_running", t_mag_lost_running},
    {"mag_drdy", t_mag_drdy},
    {"mag_constant_field", t_mag_constant_field},
    {"data_ready", t_data_ready},
    {"hal_imu", t_hal_imu},
    {"one_burst", t_one_burst},
    {"free_run", t_free_run},
};

int main(int argc, char **argv)
{
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
