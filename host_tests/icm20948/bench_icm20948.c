/* SPDX-License-Identifier: Apache-2.0 */
/*
 * bench_icm20948.c — figures for the ICM-20948 driver (not a test: prints
 * numbers, asserts nothing). Run: build/<dir>/host_tests/icm20948/bench_icm20948
 *   - bus transfers and start-up delay of icm20948_init
 *   - transfers / bytes per sample, and the I2C time they cost at 400 kHz
 *     (estimate: (address+register+address+data bytes + 1) x 9 bit clocks)
 *   - host time per icm20948_read (driver + register model) and per
 *     icm20948_convert (driver scaling only)
 *   - RAM of the driver / model / host backend state
 * Instruction counts: valgrind --tool=callgrind --toggle-collect=icm20948_convert
 *   bench_icm20948 10000   (then callgrind_annotate; divide by 10000)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hal_host.h"
#include "icm20948.h"
#include "icm20948_model.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static double i2c_read_us(unsigned data_bytes, double bus_hz)
{
    /* START, addr+W, reg, RESTART, addr+R, data..., STOP: 3 + n bytes of 9 clocks */
    return (double)((3u + data_bytes) * 9u + 2u) / bus_hz * 1e6;
}

int main(int argc, char **argv)
{
    static icm20948_model_t m;
    static icm20948_t dev;
    hal_bus_t bus;
    icm20948_config_t c;

    icm20948_model_init(&m);
    icm20948_model_bus(&m, &bus);
    icm20948_config_default(&c);
    if (icm20948_init(&dev, &bus, &c, NULL) != HAL_OK) {
        fprintf(stderr, "init failed\n");
        return 1;
    }
    printf("init: %u bus transfers (bound %u), %.1f ms of start-up delays, %u aux (slave 4) transactions\n",
           (unsigned)m.bus_calls, (unsigned)ICM20948_INIT_MAX_BUS_CALLS, (double)m.delay_us_total / 1000.0,
           (unsigned)m.slv4_transactions);
    printf("odr: %.1f Hz (config %u Hz)\n", (double)icm20948_odr_hz(&dev), (unsigned)c.odr_hz);

    const float gyr[3] = {0.1f, -0.2f, 0.3f}, acc[3] = {0.5f, -0.4f, 9.7f}, mag[3] = {20.0f, 3.0f, -40.0f};
    icm20948_model_set_mag(&m, mag);
    icm20948_model_set_imu(&m, gyr, acc, 30.0f);
    uint32_t calls = m.bus_calls;
    icm20948_sample_t s;
    (void)icm20948_read(&dev, &s);
    printf("per sample: %u transfer, %u bytes; I2C 400 kHz ~%.0f us, 1 MHz ~%.0f us "
           "(with data-ready polling: +1 transfer of 1 byte, ~%.0f us at 400 kHz)\n",
           (unsigned)(m.bus_calls - calls), (unsigned)ICM20948_BURST_LEN, i2c_read_us(ICM20948_BURST_LEN, 400e3),
           i2c_read_us(ICM20948_BURST_LEN, 1e6), i2c_read_us(1u, 400e3));

    const int n = argc > 1 ? atoi(argv[1]) : 2000000; /* small n for callgrind */
    if (n <= 0) {
        fprintf(stderr, "usage: bench_icm20948 [iterations > 0]\n");
        return 2;
    }
    volatile float sink = 0.0f;
    double t0 = now_s();
    for (int i = 0; i < n; i++) {
        (void)icm20948_read(&dev, &s);
        sink += s.gyr[0];
    }
    double t1 = now_s();
    uint8_t raw[ICM20948_BURST_LEN];
    memcpy(raw, &m.regs[0][0x2D], sizeof raw);
    for (int i = 0; i < n; i++) {
        raw[1] = (uint8_t)i;
        icm20948_convert(&dev, raw, &s);
        sink += s.acc[0];
    }
    double t2 = now_s();
    printf("host: icm20948_read (driver + model) %.1f ns, icm20948_convert %.1f ns (mean of %d)\n", (t1 - t0) / n * 1e9,
           (t2 - t1) / n * 1e9, n);
    /* free-running chip read by a fixed-rate loop: how many samples get through */
    static const unsigned loops[3] = {250u, 500u, 1000u};
    for (int li = 0; li < 3; li++) {
        icm20948_model_init(&m);
        icm20948_model_bus(&m, &bus);
        if (icm20948_init(&dev, &bus, &c, NULL) != HAL_OK) return 1;
        icm20948_model_input_t in;
        memset(&in, 0, sizeof in);
        in.acc[2] = 9.8f;
        in.temp_c = 30.0f;
        unsigned produced = 0, got_mag = 0, same = 0;
        const unsigned period = 1000000u / loops[li];
        for (unsigned k = 0; k < loops[li] * 10u; k++) { /* 10 s */
            in.gyr[0] = 0.01f * (float)(k % 97u);        /* changing input, > 1 LSB per step */
            in.mag[1] = 0.2f * (float)(k % 89u);
            produced += icm20948_model_run(&m, period, &in);
            (void)icm20948_read(&dev, &s);
            got_mag += (s.flags & HAL_IMU_MAG_VALID) != 0;
            same += icm20948_stats(&dev)->same_raw_run > 0;
        }
        printf(
            "loop %4u Hz, ODR %.1f Hz: %.1f accel/gyro samples/s produced, %.1f mag samples/s reach the loop (of 100), "
            "%.1f %% of reads repeat the previous sample\n",
            loops[li], (double)icm20948_odr_hz(&dev), produced / 10.0, got_mag / 10.0,
            100.0 * same / (loops[li] * 10.0));
    }
    printf("ram: icm20948_t %zu B, icm20948_model_t %zu B, hal_host_t %zu B\n", sizeof(icm20948_t),
           sizeof(icm20948_model_t), sizeof(hal_host_t));
    (void)sink;
    return 0;
}
