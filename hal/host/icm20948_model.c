/* SPDX-License-Identifier: Apache-2.0 */
/*
 * icm20948_model.c — register-level ICM-20948 + AK09916 model (host only).
 * See icm20948_model.h. Register addresses are written out here on purpose
 * (not taken from the driver's header), from DS-000189 and the AK09916 map,
 * so that a wrong address in the driver shows up as a failing test.
 */
#include "icm20948_model.h"

#include <string.h>

/* bank 0 */
#define B0_WHO_AM_I       0x00u
#define B0_USER_CTRL      0x03u
#define B0_LP_CONFIG      0x05u
#define B0_PWR_MGMT_1     0x06u
#define B0_I2C_MST_STATUS 0x17u
#define B0_INT_STATUS_1   0x1Au
#define B0_ACCEL_XOUT_H   0x2Du
#define B0_GYRO_XOUT_H    0x33u
#define B0_TEMP_OUT_H     0x39u
#define B0_EXT_SENS_00    0x3Bu
#define B0_EXT_SENS_23    0x52u
/* bank 2 */
#define B2_GYRO_CONFIG_1  0x01u
#define B2_ACCEL_CONFIG   0x14u
/* bank 3 */
#define B3_SLV0_ADDR      0x03u
#define B3_SLV0_REG       0x04u
#define B3_SLV0_CTRL      0x05u
#define B3_SLV4_ADDR      0x13u
#define B3_SLV4_REG       0x14u
#define B3_SLV4_CTRL      0x15u
#define B3_SLV4_DO        0x16u
#define B3_SLV4_DI        0x17u
#define BANK_SEL          0x7Fu

#define PWR1_RESET      0x80u
#define PWR1_SLEEP      0x40u
#define USER_I2C_MST_EN 0x20u
#define MST_SLV0_NACK   0x01u
#define MST_SLV4_NACK   0x10u
#define MST_SLV4_DONE   0x40u

/* AK09916 */
#define AK_ADDR    0x0Cu
#define AK_ST1     0x10u
#define AK_HXL     0x11u
#define AK_ST2     0x18u
#define AK_CNTL2   0x31u
#define AK_CNTL3   0x32u
#define AK_DRDY    0x01u
#define AK_DOR     0x02u
#define AK_HOFL    0x08u
#define AK_MAX_RAW 32752

#define RAD2DEG 57.29577951308232f
#define STD_G   9.80665f

static const float k_gyro_lsb_per_dps[4] = {131.0f, 65.5f, 32.8f, 16.4f};
static const float k_accel_lsb_per_g[4] = {16384.0f, 8192.0f, 4096.0f, 2048.0f};

static void chip_reset(icm20948_model_t *m)
{
    memset(m->regs, 0, sizeof m->regs);
    m->bank = 0;
    m->regs[0][B0_WHO_AM_I] = 0xEAu;
    m->regs[0][B0_LP_CONFIG] = 0x40u;
    m->regs[0][B0_PWR_MGMT_1] = 0x41u;
    m->regs[2][B2_GYRO_CONFIG_1] = 0x01u;
    m->regs[2][B2_ACCEL_CONFIG] = 0x01u;
}

static void ak_reset(icm20948_model_t *m)
{
    memset(m->ak, 0, sizeof m->ak);
    m->ak[0x00] = 0x48u; /* WIA1 */
    m->ak[0x01] = 0x09u; /* WIA2 */
}

void icm20948_model_init(icm20948_model_t *m)
{
    memset(m, 0, sizeof(*m));
    chip_reset(m);
    ak_reset(m);
    m->wrong_id = 0x71u;
    m->fail_status = HAL_E_NACK;
}

void icm20948_model_bus(icm20948_model_t *m, hal_bus_t *bus)
{
    bus->read = icm20948_model_read;
    bus->write = icm20948_model_write;
    bus->delay_us = icm20948_model_delay_us;
    bus->ctx = m;
}

int16_t icm20948_model_to_raw(float value, float lsb_per_unit)
{
    float x = value * lsb_per_unit;
    if (!(x == x)) {
        return 0;
    }
    if (x >= 32767.0f) {
        return 32767;
    }
    if (x <= -32768.0f) {
        return -32768;
    }
    int32_t r = (int32_t)(x >= 0.0f ? x + 0.5f : x - 0.5f);
    return (int16_t)r;
}

uint8_t icm20948_model_peek(const icm20948_model_t *m, uint8_t bank, uint8_t reg)
{
    if (bank > 3u || reg > 0x7Fu) {
        return 0;
    }
    return m->regs[bank][reg];
}

/* ---- AK09916 ---------------------------------------------------------- */

static int ak_missing(const icm20948_model_t *m, uint8_t id)
{
    return id != AK_ADDR || (m->fault & ICM20948_MODEL_F_MAG_MISSING);
}

static uint8_t ak_read_byte(icm20948_model_t *m, uint8_t r)
{
    uint8_t v = r < ICM20948_MODEL_AK_REGS ? m->ak[r] : 0u;
    if (r == AK_ST2) {
        m->ak[AK_ST1] &= (uint8_t) ~(AK_DRDY | AK_DOR); /* end of the data read */
    }
    return v;
}

static void ak_write_byte(icm20948_model_t *m, uint8_t r, uint8_t v)
{
    if (r == AK_CNTL2) {
        m->ak[AK_CNTL2] = (uint8_t)(v & 0x1Fu);
    } else if (r == AK_CNTL3) {
        if (v & 0x01u) {
            ak_reset(m);
        }
    }
    /* everything else is read-only */
}

static void put_le16(uint8_t *p, int16_t v)
{
    uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)(u & 0xFFu);
    p[1] = (uint8_t)(u >> 8);
}

static void put_be16(uint8_t *p, int16_t v)
{
    uint16_t u = (uint16_t)v;
    p[0] = (uint8_t)(u >> 8);
    p[1] = (uint8_t)(u & 0xFFu);
}

void icm20948_model_set_mag(icm20948_model_t *m, const float mag[3])
{
    uint8_t mode = m->ak[AK_CNTL2];
    if (!(mode == 0x01u || mode == 0x02u || mode == 0x04u || mode == 0x06u || mode == 0x08u)) {
        return; /* power-down, self-test or invalid: no measurement */
    }
    /* chip frame -> AK09916 axes: X, -Y, -Z */
    const float ak_axes[3] = {mag[0], -mag[1], -mag[2]};
    uint8_t st2 = 0;
    for (unsigned i = 0; i < 3u; i++) {
        int16_t r = icm20948_model_to_raw(ak_axes[i], 1.0f / 0.15f);
        if (r > AK_MAX_RAW || r < -AK_MAX_RAW) {
            st2 = AK_HOFL;
            r = r > 0 ? (int16_t)AK_MAX_RAW : (int16_t)-AK_MAX_RAW;
        }
        put_le16(&m->ak[AK_HXL + 2 * i], r);
    }
    m->ak[AK_ST2] = st2;
    if (m->ak[AK_ST1] & AK_DRDY) {
        m->ak[AK_ST1] |= AK_DOR; /* previous measurement was never read */
    }
    m->ak[AK_ST1] |= AK_DRDY;
    if (mode == 0x01u) {
        m->ak[AK_CNTL2] = 0; /* single measurement: back to power-down */
    }
    m->mag_samples++;
}

/* ---- ICM data path ------------------------------------------------------ */

static int awake(const icm20948_model_t *m);
static void slv4_transaction(icm20948_model_t *m);
static uint32_t sample_period_us(const icm20948_model_t *m);

void icm20948_model_set_imu(icm20948_model_t *m, const float gyr[3], const float acc[3], float temp_c)
{
    m->samples++;
    if (!awake(m)) {
        return; /* asleep (or stuck in reset): nothing is sampled */
    }
    if (m->slv4_pending && m->time_us + sample_period_us(m) >= m->slv4_due_us) {
        slv4_transaction(m); /* a sample tick: the aux master runs it */
    }
    if (m->fault & ICM20948_MODEL_F_STUCK) {
        return; /* frozen output registers */
    }
    const float g_lsb = k_gyro_lsb_per_dps[(m->regs[2][B2_GYRO_CONFIG_1] >> 1) & 3u];
    const float a_lsb = k_accel_lsb_per_g[(m->regs[2][B2_ACCEL_CONFIG] >> 1) & 3u];
    for (unsigned i = 0; i < 3u; i++) {
        int16_t ra = icm20948_model_to_raw(acc[i] / STD_G, a_lsb);
        int16_t rg = icm20948_model_to_raw(gyr[i] * RAD2DEG, g_lsb);
        if (m->fault & ICM20948_MODEL_F_SATURATE) {
            ra = 32767;
            rg = 32767;
        }
        put_be16(&m->regs[0][B0_ACCEL_XOUT_H + 2 * i], ra);
        put_be16(&m->regs[0][B0_GYRO_XOUT_H + 2 * i], rg);
    }
    put_be16(&m->regs[0][B0_TEMP_OUT_H], icm20948_model_to_raw(temp_c - 21.0f, 333.87f));
    m->regs[0][B0_INT_STATUS_1] |= 0x01u;

    /* aux I2C master, slave 0 read */
    uint8_t addr = m->regs[3][B3_SLV0_ADDR];
    uint8_t ctrl = m->regs[3][B3_SLV0_CTRL];
    if ((m->regs[0][B0_USER_CTRL] & USER_I2C_MST_EN) && (ctrl & 0x80u) && (addr & 0x80u) &&
        !(m->fault & ICM20948_MODEL_F_AUX_HANG)) {
        if (ak_missing(m, (uint8_t)(addr & 0x7Fu))) {
            m->regs[0][B0_I2C_MST_STATUS] |= MST_SLV0_NACK;
        } else {
            uint8_t len = (uint8_t)(ctrl & 0x0Fu);
            uint8_t r0 = m->regs[3][B3_SLV0_REG];
            for (uint8_t i = 0; i < len && B0_EXT_SENS_00 + i <= B0_EXT_SENS_23; i++) {
                m->regs[0][B0_EXT_SENS_00 + i] = ak_read_byte(m, (uint8_t)(r0 + i));
            }
        }
    }
}

static int awake(const icm20948_model_t *m)
{
    return (m->regs[0][B0_PWR_MGMT_1] & (PWR1_SLEEP | PWR1_RESET)) == 0u;
}

static uint32_t sample_period_us(const icm20948_model_t *m)
{
    return (1000000u * (1u + (uint32_t)m->regs[2][0x00]) + 562u) / 1125u;
}

static void slv4_transaction(icm20948_model_t *m)
{
    m->slv4_pending = 0;
    m->slv4_transactions++;
    uint8_t addr = m->regs[3][B3_SLV4_ADDR];
    uint8_t reg = m->regs[3][B3_SLV4_REG];
    if (ak_missing(m, (uint8_t)(addr & 0x7Fu))) {
        m->regs[0][B0_I2C_MST_STATUS] |= (uint8_t)(MST_SLV4_NACK | MST_SLV4_DONE);
    } else {
        if (addr & 0x80u) {
            m->regs[3][B3_SLV4_DI] = ak_read_byte(m, reg);
        } else {
            ak_write_byte(m, reg, m->regs[3][B3_SLV4_DO]);
        }
        m->regs[0][B0_I2C_MST_STATUS] |= MST_SLV4_DONE;
    }
    m->regs[3][B3_SLV4_CTRL] &= 0x7Fu; /* EN clears after the transfer */
}

static uint32_t mag_period_us(uint8_t mode)
{
    switch (mode) {
    case 0x02u:
        return 100000u;
    case 0x04u:
        return 50000u;
    case 0x06u:
        return 20000u;
    case 0x08u:
        return 10000u;
    default:
        return 0u; /* not continuous */
    }
}

uint32_t icm20948_model_run(icm20948_model_t *m, uint32_t dt_us, const icm20948_model_input_t *in)
{
    const uint64_t end = m->time_us + dt_us;
    uint32_t n = 0;
    if (m->next_sample_us < m->time_us) {
        /* first run, or chip time moved on through delay_us(): resync */
        m->next_sample_us = m->time_us + sample_period_us(m);
    }
    while (m->next_sample_us <= end) {
        m->time_us = m->next_sample_us;
        m->next_sample_us += sample_period_us(m);
        uint32_t mp = mag_period_us(m->ak[AK_CNTL2]);
        if (mp == 0u) {
            m->next_mag_us = m->time_us; /* not measuring: start at once when switched on */
        } else if (m->next_mag_us <= m->time_us) {
            /* the AK09916 runs on its own clock: measurements every mp us
             * exactly, picked up at the next ICM sample */
            icm20948_model_set_mag(m, in->mag);
            m->next_mag_us += mp;
            if (m->next_mag_us <= m->time_us) {
                m->next_mag_us = m->time_us + mp; /* far behind (long pause): resync */
            }
        }
        icm20948_model_set_imu(m, in->gyr, in->acc, in->temp_c);
        n++;
    }
    m->time_us = end;
    return n;
}

/* ---- register file ------------------------------------------------------ */

static uint8_t reg_read(icm20948_model_t *m, uint8_t r)
{
    if (r == BANK_SEL) {
        return (uint8_t)(m->bank << 4);
    }
    uint8_t v = m->regs[m->bank][r];
    if (m->bank == 0u) {
        if (r == B0_WHO_AM_I && (m->fault & ICM20948_MODEL_F_WRONG_ID)) {
            v = m->wrong_id;
        } else if (r == B0_INT_STATUS_1 || r == B0_I2C_MST_STATUS) {
            m->regs[0][r] = 0; /* clear on read */
        } else if (r == B0_PWR_MGMT_1 && m->reset_busy_left > 0u) {
            if (--m->reset_busy_left == 0u) {
                m->regs[0][B0_PWR_MGMT_1] &= (uint8_t)~PWR1_RESET; /* reset finished */
            }
        }
    }
    return v;
}

static void reg_write(icm20948_model_t *m, uint8_t r, uint8_t v)
{
    if (r == BANK_SEL) {
        m->bank = (uint8_t)((v >> 4) & 3u);
        return;
    }
    if (m->bank == 0u) {
        if (r == B0_WHO_AM_I || r == B0_I2C_MST_STATUS || (r >= 0x19u && r <= B0_EXT_SENS_23)) {
            return; /* read-only / read-to-clear */
        }
        if (r == B0_PWR_MGMT_1 && (v & PWR1_RESET)) {
            if (m->fault & ICM20948_MODEL_F_RESET_STUCK) {
                m->regs[0][B0_PWR_MGMT_1] = (uint8_t)(PWR1_RESET | 0x41u);
            } else {
                chip_reset(m);
                if (m->reset_busy_reads > 0u) {
                    m->regs[0][B0_PWR_MGMT_1] |= PWR1_RESET;
                    m->reset_busy_left = m->reset_busy_reads;
                }
            }
            return;
        }
        if (r == B0_PWR_MGMT_1 && (m->regs[0][B0_PWR_MGMT_1] & PWR1_RESET)) {
            return; /* stuck in reset: ignores writes */
        }
        if (r == B0_USER_CTRL) {
            v &= (uint8_t)~0x0Eu; /* DMP_RST, SRAM_RST, I2C_MST_RST clear themselves */
        }
    }
    m->regs[m->bank][r] = v;
    if (m->bank == 3u && r == B3_SLV4_CTRL && (v & 0x80u) && (m->regs[0][B0_USER_CTRL] & USER_I2C_MST_EN) &&
        !(m->fault & ICM20948_MODEL_F_AUX_HANG)) {
        m->slv4_pending = 1;
        m->slv4_due_us = m->time_us + sample_period_us(m) + m->aux_latency_us;
    }
}

static hal_status_t transfer_gate(icm20948_model_t *m, uint8_t reg, size_t len, uint32_t timeout_us)
{
    m->bus_calls++;
    if (m->fault & ICM20948_MODEL_F_FAIL) {
        if (m->fail_after > 0u) {
            m->fail_after--;
        } else {
            if (m->fail_status == HAL_E_TIMEOUT) {
                m->elapsed_us += timeout_us;
            }
            return m->fail_status;
        }
    }
    if (len == 0u || (size_t)reg + len > 128u) {
        return HAL_E_BUS;
    }
    return HAL_OK;
}

hal_status_t icm20948_model_read(void *ctx, uint8_t reg, uint8_t *data, size_t len, uint32_t timeout_us)
{
    icm20948_model_t *m = (icm20948_model_t *)ctx;
    hal_status_t st = transfer_gate(m, reg, len, timeout_us);
    if (st != HAL_OK) {
        return st;
    }
    m->reads++;
    for (size_t i = 0; i < len; i++) {
        data[i] = reg_read(m, (uint8_t)(reg + i));
    }
    return HAL_OK;
}

hal_status_t icm20948_model_write(void *ctx, uint8_t reg, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    icm20948_model_t *m = (icm20948_model_t *)ctx;
    hal_status_t st = transfer_gate(m, reg, len, timeout_us);
    if (st != HAL_OK) {
        return st;
    }
    m->writes++;
    for (size_t i = 0; i < len; i++) {
        reg_write(m, (uint8_t)(reg + i), data[i]);
    }
    return HAL_OK;
}

void icm20948_model_delay_us(void *ctx, uint32_t us)
{
    icm20948_model_t *m = (icm20948_model_t *)ctx;
    m->delay_us_total += us;
    m->time_us += us;
    if (m->slv4_pending && m->time_us >= m->slv4_due_us && awake(m)) {
        slv4_transaction(m);
    }
}
