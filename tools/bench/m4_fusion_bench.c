/* SPDX-License-Identifier: Apache-2.0 */
/*
 * m4_fusion_bench.c — instructions per fusion_step on the Cortex-M4F with
 * the vehicle features on (odometry, slip rejection, start in motion), and
 * the proof that the MCU computes the same bits as the host.
 *
 * One program, two builds:
 *   - upright-m4-fusion-bench (host, tools/bench): prints the CRC-32 of every
 *     step's output;
 *   - upright-m4-fusion-bench.elf (the stm32f405-qemu build, fusion/
 *     CMakeLists.txt), run by tools/bench/qemu-bench under
 *     qemu-system-arm -M netduinoplus2 -icount shift=0 (TIM2 counts
 *     instructions): prints the same CRC and min / mean / max instructions
 *     per fusion_step, overall and per Kalman phase, on semihosting stderr.
 *
 * The input is generated in the program, in single precision with + - * /
 * and fusion_sinf/cosf only (the same bits on both targets): a vehicle
 * riding 20 s at 500 Hz, 9D, with the wheel speed (accelerating, braking,
 * turning, its body rocking about the axle, the IMU 0.15 m above it, noise
 * from an integer generator), started in motion, a wheel slipping for 1 s
 * at 8 s (rejection path), a 0.2 s gap at 13 s (re-initialisation while
 * riding) and odometry missing from 16 to 17 s. The kinematics are
 * approximate (the truth is not scored here): only the work counts.
 * Output: "crc 0x........ steps N" and, on the MCU, "fusion step min A mean B
 * max C (sample K), converged max D" (converged: after the fast-convergence
 * phase) and per Kalman phase "phase P max E, converged F" (phase 4: before
 * the first attitude). Exit 0.
 */
#include <stdint.h>
#include <string.h>

#include "fusion.h"
#include "fusion_math.h"

#define RATE 500.0f
#ifndef STEPS
#define STEPS 10000u
#endif

static uint32_t s_rng = 0x2545F491u;

/* roughly normal: the sum of four uniforms, unit variance */
static float noise(void)
{
    float acc = 0.0f;
    for (int i = 0; i < 4; i++) {
        s_rng ^= s_rng << 13;
        s_rng ^= s_rng >> 17;
        s_rng ^= s_rng << 5;
        acc += (float)(s_rng >> 8) * (1.0f / 16777216.0f);
    }
    return (acc - 2.0f) * 1.7320508f;
}

/* Sample k of the ride (false: a gap, no sample). */
static int ride(uint32_t k, fusion_sample_t *x)
{
    const float t = (float)k / RATE, g = 9.81f, h = 0.15f;
    if (t >= 13.0f && t < 13.2f) return 0;
    const float wv = 0.628f * t, th = 0.05f * fusion_sinf(5.0f * t) + 0.03f * fusion_sinf(0.628f * t + 1.0f);
    const float thd = 0.25f * fusion_cosf(5.0f * t) + 0.0188f * fusion_cosf(0.628f * t + 1.0f);
    const float thdd = -1.25f * fusion_sinf(5.0f * t);
    const float v = 3.0f * fusion_sinf(wv), vd = 1.884f * fusion_cosf(wv), yr = 0.4f * fusion_sinf(0.2f * t);
    const float c = fusion_cosf(th), s = fusion_sinf(th);
    /* heading frame (forward, left, up): axle + lever arm, then into the body */
    const float ax = vd + h * (thdd * c - thd * thd * s), ay = (v + h * thd * c) * yr;
    const float az = h * (-thdd * s - thd * thd * c) + g;
    const float psi = 0.7f + 0.4f * (1.0f - fusion_cosf(0.2f * t)) / 0.2f;
    const float mx = 20.0f * fusion_sinf(psi), my = 20.0f * fusion_cosf(psi), mz = -44.0f;
    x->t_us = k * 2000u;
    x->gyr[0] = -s * yr + 0.003f + 0.004f * noise();
    x->gyr[1] = thd - 0.002f + 0.004f * noise();
    x->gyr[2] = c * yr + 0.004f + 0.004f * noise();
    x->acc[0] = c * ax - s * az + 0.03f * noise();
    x->acc[1] = ay + 0.03f * noise();
    x->acc[2] = s * ax + c * az + 0.03f * noise();
    x->mag[0] = c * mx - s * mz + 0.4f * noise();
    x->mag[1] = my + 0.4f * noise();
    x->mag[2] = s * mx + c * mz + 0.4f * noise();
    x->mag_valid = (uint8_t)(k % 5u == 0u);
    x->wheel_v = v + (t >= 8.0f && t < 9.0f ? 2.0f * (t - 8.0f < 0.1f ? (t - 8.0f) * 10.0f : 1.0f) : 0.0f);
    x->wheel_v_valid = (uint8_t) !(t >= 16.0f && t < 17.0f);
    return 1;
}

static uint32_t crc32(uint32_t crc, const void *p, uint32_t n)
{
    const uint8_t *b = p;
    crc = ~crc;
    while (n--) {
        crc ^= *b++;
        for (int k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static fusion_t s_f;

#if defined(__arm__)
#include "hal_stm32f405.h"
static uint32_t s_kmax, s_mx_conv, s_ph_conv[5];
#else
#include <stdio.h>
#endif
#if defined(__arm__)

static void put_u32(const char *pre, uint32_t v)
{
    char buf[64];
    uint32_t n = 0;
    while (pre[n] && n < 40u) {
        buf[n] = pre[n];
        n++;
    }
    char d[12];
    uint32_t m = 0;
    do {
        d[m++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    while (m) buf[n++] = d[--m];
    buf[n] = '\0';
    stm32_sh_puts(buf);
}

static void put_hex(const char *pre, uint32_t v)
{
    char buf[64];
    uint32_t n = 0;
    while (pre[n] && n < 40u) {
        buf[n] = pre[n];
        n++;
    }
    for (int i = 7; i >= 0; i--) buf[n++] = "0123456789abcdef"[(v >> (4 * i)) & 15u];
    buf[n] = '\0';
    stm32_sh_puts(buf);
}
#endif

int main(void)
{
    fusion_settings_t s;
    fusion_settings_default(&s);
    s.rate_hz = RATE;
    s.imu_height = 0.15f;
    if (fusion_init(&s_f, &s) != FUSION_OK) return 2;
    uint32_t crc = 0u, steps = 0u;
#if defined(__arm__)
    (void)stm32_clock_init();
    uint32_t ovh = 0xFFFFFFFFu;
    for (int i = 0; i < 16; i++) {
        const uint32_t a = stm32_cycles(), b = stm32_cycles();
        if (b - a < ovh) ovh = b - a;
    }
    uint32_t mn = 0xFFFFFFFFu, mx = 0u, ph_max[5] = {0u, 0u, 0u, 0u, 0u};
    uint64_t sum = 0u;
#endif
    for (uint32_t k = 0; k < STEPS; k++) {
        fusion_sample_t x;
        memset(&x, 0, sizeof x);
        if (!ride(k, &x)) continue;
#if defined(__arm__)
        const uint32_t ph = s_f.initialised ? s_f.kf_count : 4u;
        const uint32_t t0 = stm32_cycles();
#endif
        uint32_t fl = fusion_step(&s_f, &x);
#if defined(__arm__)
        const uint32_t d = stm32_cycles() - t0 - ovh;
        if (d < mn) mn = d;
        if (d > mx) {
            mx = d;
            s_kmax = k;
        }
        if (s_f.initialised == 2u && d > s_mx_conv) s_mx_conv = d;
        if (s_f.initialised == 2u && ph < 5u && d > s_ph_conv[ph]) s_ph_conv[ph] = d;
        sum += d;
        if (ph < 5u && d > ph_max[ph]) ph_max[ph] = d;
#endif
        float out[8];
        fusion_get_quat(&s_f, out);
        fusion_get_bias(&s_f, out + 4);
        memcpy(&out[7], &fl, sizeof fl);
        crc = crc32(crc, out, sizeof out);
        steps++;
    }
#if defined(__arm__)
    put_hex("crc 0x", crc);
    put_u32(" steps ", steps);
    stm32_sh_puts("\n");
    put_u32("fusion step min ", mn);
    put_u32(" mean ", (uint32_t)(sum / steps));
    put_u32(" max ", mx);
    put_u32(" (sample ", s_kmax);
    put_u32("), converged max ", s_mx_conv);
    stm32_sh_puts("\n");
    for (uint32_t p = 0; p < 5u; p++) {
        put_u32("phase ", p);
        put_u32(" max ", ph_max[p]);
        put_u32(", converged ", s_ph_conv[p]);
        stm32_sh_puts(p == 4u ? " (4: before initialisation)\n" : "\n");
    }
    stm32_sh_exit(0u);
#else
    printf("crc 0x%08x steps %u\n", (unsigned)crc, (unsigned)steps);
    return 0;
#endif
}
