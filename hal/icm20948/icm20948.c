/* SPDX-License-Identifier: Apache-2.0 */
/*
 * icm20948.c — ICM-20948 + AK09916 driver on hal_bus_t. See icm20948.h for
 * the contract, units and the datasheet references used for the register map.
 */
#include "icm20948.h"

#include <stddef.h>
#include <string.h>

#define DEG2RAD           0.017453292519943295f
#define STD_G             9.80665f
#define MAG_UT_PER_LSB    0.15f
#define TEMP_LSB_PER_DEGC 333.87f
#define TEMP_OFFSET_DEGC  21.0f
#define BASE_ODR_HZ       1125u

#define RESET_SETTLE_US 10000u /* wait after DEVICE_RESET before polling */
#define RESET_POLLS     10u    /* PWR_MGMT_1 polls, 1 ms apart */
#define WAKE_SETTLE_US  35000u /* gyro start-up time (datasheet: 35 ms typ) */
#define AUX_POLLS       10u    /* I2C_MST_STATUS polls for one slave-4 transaction */
#define AUX_POLL_US     1000u
#define AK_RESET_US     1000u

#define BANK_UNKNOWN 0xFFu

/* ---- bus helpers: every call bounded by cfg.timeout_us, never retried ---- */

static void dev_delay(icm20948_t *dev, uint32_t us)
{
    if (dev->bus.delay_us != NULL) {
        dev->bus.delay_us(dev->bus.ctx, us);
    }
}

static hal_status_t bus_fail(icm20948_t *dev, hal_status_t st)
{
    dev->stats.bus_errors++;
    dev->bank = BANK_UNKNOWN; /* we no longer know what the chip has selected */
    return st;
}

static hal_status_t select_bank(icm20948_t *dev, uint8_t bank)
{
    if (dev->bank == bank) {
        return HAL_OK;
    }
    uint8_t v = (uint8_t)(bank << 4);
    hal_status_t st = dev->bus.write(dev->bus.ctx, ICM20948_REG_BANK_SEL, &v, 1u, dev->cfg.timeout_us);
    if (st != HAL_OK) {
        return bus_fail(dev, st);
    }
    dev->bank = bank;
    return HAL_OK;
}

static hal_status_t reg_write(icm20948_t *dev, uint8_t bank, uint8_t reg, uint8_t val)
{
    hal_status_t st = select_bank(dev, bank);
    if (st != HAL_OK) {
        return st;
    }
    st = dev->bus.write(dev->bus.ctx, reg, &val, 1u, dev->cfg.timeout_us);
    return st == HAL_OK ? HAL_OK : bus_fail(dev, st);
}

static hal_status_t reg_read(icm20948_t *dev, uint8_t bank, uint8_t reg, uint8_t *buf, size_t len)
{
    hal_status_t st = select_bank(dev, bank);
    if (st != HAL_OK) {
        return st;
    }
    st = dev->bus.read(dev->bus.ctx, reg, buf, len, dev->cfg.timeout_us);
    return st == HAL_OK ? HAL_OK : bus_fail(dev, st);
}

/* Write and read back; HAL_E_IO when the chip does not hold the value. */
static hal_status_t reg_write_verify(icm20948_t *dev, uint8_t bank, uint8_t reg, uint8_t val)
{
    hal_status_t st = reg_write(dev, bank, reg, val);
    if (st != HAL_OK) {
        return st;
    }
    uint8_t rb = 0;
    st = reg_read(dev, bank, reg, &rb, 1u);
    if (st != HAL_OK) {
        return st;
    }
    return rb == val ? HAL_OK : HAL_E_IO;
}

/* One single-byte transaction on the auxiliary I2C bus through slave 4.
 * Returns the ICM bus status (errors of the host<->ICM link). *ak_ok tells
 * what happened on the aux bus: 1 done, 0 AK09916 NACK or the master never
 * reported done within AUX_POLLS polls. */
static hal_status_t aux_xfer(icm20948_t *dev, int is_read, uint8_t reg, uint8_t dout, uint8_t *din, int *ak_ok)
{
    hal_status_t st;
    uint8_t addr = (uint8_t)(AK09916_I2C_ADDR | (is_read ? ICM20948_I2C_SLV_RNW : 0u));
    *ak_ok = 0;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV4_ADDR, addr)) != HAL_OK) return st;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV4_REG, reg)) != HAL_OK) return st;
    if (!is_read && (st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV4_DO, dout)) != HAL_OK) return st;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV4_CTRL, ICM20948_I2C_SLV_EN)) != HAL_OK) return st;

    for (uint32_t i = 0; i < AUX_POLLS; i++) {
        uint8_t ms = 0;
        if ((st = reg_read(dev, 0u, ICM20948_B0_I2C_MST_STATUS, &ms, 1u)) != HAL_OK) return st;
        if (ms & ICM20948_MST_STATUS_SLV4_NACK) {
            return HAL_OK; /* AK did not answer */
        }
        if (ms & ICM20948_MST_STATUS_SLV4_DONE) {
            if (is_read && (st = reg_read(dev, 3u, ICM20948_B3_I2C_SLV4_DI, din, 1u)) != HAL_OK) return st;
            *ak_ok = 1;
            return HAL_OK;
        }
        dev_delay(dev, AUX_POLL_US);
    }
    return HAL_OK; /* aux transaction never completed */
}

/* ---- configuration ---------------------------------------------------- */

/* USER_CTRL bits that every write keeps: I2C_IF_DIS on an SPI bus (so the
 * chip never falls back to its I2C slave interface). */
static uint8_t user_ctrl_base(const icm20948_t *dev)
{
    return dev->cfg.spi ? ICM20948_USER_CTRL_I2C_IF_DIS : 0u;
}

void icm20948_config_default(icm20948_config_t *c)
{
    if (c == NULL) {
        return;
    }
    c->gyro_fs_dps = 2000u;
    c->accel_fs_g = 16u;
    c->gyro_dlpf = 3u;
    c->accel_dlpf = 3u;
    c->odr_hz = 500u; /* divider round(1125/500)-1 = 1: 562.5 Hz */
    c->use_mag = 1u;
    c->poll_drdy = 0u;
    c->spi = 0u;
    c->timeout_us = ICM20948_DEFAULT_TIMEOUT_US;
}

static int fs_code_gyro(uint16_t dps, float *lsb_per_dps)
{
    switch (dps) {
    case 250u:
        *lsb_per_dps = 131.0f;
        return 0;
    case 500u:
        *lsb_per_dps = 65.5f;
        return 1;
    case 1000u:
        *lsb_per_dps = 32.8f;
        return 2;
    case 2000u:
        *lsb_per_dps = 16.4f;
        return 3;
    default:
        return -1;
    }
}

static int fs_code_accel(uint8_t g, float *lsb_per_g)
{
    switch (g) {
    case 2u:
        *lsb_per_g = 16384.0f;
        return 0;
    case 4u:
        *lsb_per_g = 8192.0f;
        return 1;
    case 8u:
        *lsb_per_g = 4096.0f;
        return 2;
    case 16u:
        *lsb_per_g = 2048.0f;
        return 3;
    default:
        return -1;
    }
}

static hal_status_t setup_mag(icm20948_t *dev)
{
    hal_status_t st;
    /* I2C master: reset it, enable it, 345.6 kHz, stop between reads. */
    if ((st = reg_write(dev, 0u, ICM20948_B0_USER_CTRL,
                        (uint8_t)(user_ctrl_base(dev) | ICM20948_USER_CTRL_I2C_MST_RST))) != HAL_OK)
        return st;
    dev_delay(dev, 1000u);
    if ((st = reg_write_verify(dev, 0u, ICM20948_B0_USER_CTRL,
                               (uint8_t)(user_ctrl_base(dev) | ICM20948_USER_CTRL_I2C_MST_EN))) != HAL_OK)
        return st;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_MST_CTRL, (uint8_t)(0x10u | ICM20948_I2C_MST_CLK_345KHZ))) != HAL_OK)
        return st;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV0_CTRL, 0x00u)) != HAL_OK) return st;

    uint8_t wia2 = 0, mode = 0;
    int ok = 0;
    if ((st = aux_xfer(dev, 1, AK09916_WIA2, 0u, &wia2, &ok)) != HAL_OK) return st;
    if (ok && wia2 == AK09916_WIA2_VALUE) {
        if ((st = aux_xfer(dev, 0, AK09916_CNTL3, AK09916_CNTL3_SRST, NULL, &ok)) != HAL_OK) return st;
    } else {
        ok = 0;
    }
    if (ok) {
        dev_delay(dev, AK_RESET_US);
        if ((st = aux_xfer(dev, 0, AK09916_CNTL2, AK09916_CNTL2_CONT_100HZ, NULL, &ok)) != HAL_OK) return st;
    }
    if (ok) {
        if ((st = aux_xfer(dev, 1, AK09916_CNTL2, 0u, &mode, &ok)) != HAL_OK) return st;
        ok = ok && mode == AK09916_CNTL2_CONT_100HZ;
    }
    if (!ok) {
        /* No (or a foreign, or a misbehaving) magnetometer on the aux bus:
         * I2C master off, run 6-axis. */
        dev->mag_present = 0u;
        return reg_write(dev, 0u, ICM20948_B0_USER_CTRL, user_ctrl_base(dev));
    }

    /* Slave 0 copies ST1..ST2 into EXT_SLV_SENS_DATA_00..08 every sample;
     * reading ST2 releases the AK09916's data lock. */
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV0_ADDR, (uint8_t)(ICM20948_I2C_SLV_RNW | AK09916_I2C_ADDR))) !=
        HAL_OK)
        return st;
    if ((st = reg_write(dev, 3u, ICM20948_B3_I2C_SLV0_REG, AK09916_ST1)) != HAL_OK) return st;
    if ((st = reg_write_verify(dev, 3u, ICM20948_B3_I2C_SLV0_CTRL,
                               (uint8_t)(ICM20948_I2C_SLV_EN | AK09916_READ_LEN))) != HAL_OK)
        return st;
    dev->mag_present = 1u;
    return HAL_OK;
}

/* WHO_AM_I, then a device reset (all registers to defaults, bank 0, sleep)
 * with a bounded poll, then WHO_AM_I again (a glitching bus shows up
 * there). */
static hal_status_t reset_chip(icm20948_t *dev)
{
    hal_status_t st;
    uint8_t v = 0;
    if ((st = reg_read(dev, 0u, ICM20948_B0_WHO_AM_I, &v, 1u)) != HAL_OK) return st;
    if (v != ICM20948_WHO_AM_I_VALUE) return HAL_E_NODEV;

    if ((st = reg_write(dev, 0u, ICM20948_B0_PWR_MGMT_1, ICM20948_PWR1_DEVICE_RESET)) != HAL_OK) return st;
    dev->bank = 0u;
    dev_delay(dev, RESET_SETTLE_US);
    uint32_t polls = 0;
    for (;;) {
        if ((st = reg_read(dev, 0u, ICM20948_B0_PWR_MGMT_1, &v, 1u)) != HAL_OK) return st;
        if ((v & ICM20948_PWR1_DEVICE_RESET) == 0u) break;
        if (++polls >= RESET_POLLS) return HAL_E_TIMEOUT;
        dev_delay(dev, 1000u);
    }
    if ((st = reg_read(dev, 0u, ICM20948_B0_WHO_AM_I, &v, 1u)) != HAL_OK) return st;
    return v == ICM20948_WHO_AM_I_VALUE ? HAL_OK : HAL_E_NODEV;
}

/* Wake, auto-select the PLL clock, accel + gyro on, no duty cycling. */
static hal_status_t wake(icm20948_t *dev)
{
    hal_status_t st;
    if (dev->cfg.spi && (st = reg_write(dev, 0u, ICM20948_B0_USER_CTRL, user_ctrl_base(dev))) != HAL_OK) return st;
    if ((st = reg_write_verify(dev, 0u, ICM20948_B0_PWR_MGMT_1, ICM20948_PWR1_CLKSEL_AUTO)) != HAL_OK) return st;
    if ((st = reg_write(dev, 0u, ICM20948_B0_PWR_MGMT_2, 0x00u)) != HAL_OK) return st;
    if ((st = reg_write(dev, 0u, ICM20948_B0_LP_CONFIG, 0x00u)) != HAL_OK) return st;
    dev_delay(dev, WAKE_SETTLE_US);
    return HAL_OK;
}

/* Ranges (full-scale codes gfs, afs), low-pass and data rate (sample-rate
 * divider div; bank 2), then data-ready: INT1 active high, push-pull, 50 us
 * pulse; status cleared by reading INT_STATUS_1. */
static hal_status_t configure(icm20948_t *dev, uint32_t div, int gfs, int afs)
{
    const icm20948_config_t *cfg = &dev->cfg;
    hal_status_t st;
    if ((st = reg_write(dev, 2u, ICM20948_B2_GYRO_SMPLRT_DIV, (uint8_t)div)) != HAL_OK) return st;
    if ((st = reg_write_verify(dev, 2u, ICM20948_B2_GYRO_CONFIG_1,
                               (uint8_t)(((unsigned)cfg->gyro_dlpf << 3) | ((unsigned)gfs << 1) | 1u))) != HAL_OK)
        return st;
    if ((st = reg_write(dev, 2u, ICM20948_B2_ACCEL_SMPLRT_DIV_1, (uint8_t)((div >> 8) & 0x0Fu))) != HAL_OK) return st;
    if ((st = reg_write(dev, 2u, ICM20948_B2_ACCEL_SMPLRT_DIV_2, (uint8_t)(div & 0xFFu))) != HAL_OK) return st;
    if ((st = reg_write_verify(dev, 2u, ICM20948_B2_ACCEL_CONFIG,
                               (uint8_t)(((unsigned)cfg->accel_dlpf << 3) | ((unsigned)afs << 1) | 1u))) != HAL_OK)
        return st;
    if ((st = reg_write(dev, 2u, ICM20948_B2_ODR_ALIGN_EN, 0x01u)) != HAL_OK) return st;

    if ((st = reg_write(dev, 0u, ICM20948_B0_INT_PIN_CFG, 0x00u)) != HAL_OK) return st;
    return reg_write_verify(dev, 0u, ICM20948_B0_INT_ENABLE_1, ICM20948_INT1_RAW_DATA_RDY);
}

hal_status_t icm20948_init(icm20948_t *dev, const hal_bus_t *bus, const icm20948_config_t *cfg,
                           const hal_clock_t *clock)
{
    if (dev == NULL || bus == NULL || cfg == NULL || bus->read == NULL || bus->write == NULL) {
        return HAL_E_PARAM;
    }
    float gyr_lsb = 0.0f, acc_lsb = 0.0f;
    int gfs = fs_code_gyro(cfg->gyro_fs_dps, &gyr_lsb);
    int afs = fs_code_accel(cfg->accel_fs_g, &acc_lsb);
    if (gfs < 0 || afs < 0 || cfg->gyro_dlpf > 7u || cfg->accel_dlpf > 7u || cfg->odr_hz < 5u ||
        cfg->odr_hz > BASE_ODR_HZ || cfg->timeout_us == 0u || cfg->timeout_us > 100000u) {
        return HAL_E_PARAM;
    }

    memset(dev, 0, sizeof(*dev));
    dev->bus = *bus;
    dev->cfg = *cfg;
    dev->clock = clock;
    dev->bank = BANK_UNKNOWN;
    dev->gyr_scale = DEG2RAD / gyr_lsb;
    dev->acc_scale = STD_G / acc_lsb;
    uint32_t div = (BASE_ODR_HZ + cfg->odr_hz / 2u) / cfg->odr_hz - 1u;
    dev->smplrt_div = (uint16_t)div; /* 0..224 for odr 5..1125 */

    hal_status_t st;
    if ((st = reset_chip(dev)) != HAL_OK || (st = wake(dev)) != HAL_OK) return st;
    /* Magnetometer first, while the dividers still hold their reset value
     * (1.1 kHz): the aux I2C master runs its slave-4 transactions at the
     * sample rate, so a low configured ODR would make each one take up to a
     * sample period and outlast the bounded poll. */
    if (cfg->use_mag) {
        if ((st = setup_mag(dev)) != HAL_OK) return st;
    } else {
        if ((st = reg_write(dev, 0u, ICM20948_B0_USER_CTRL, user_ctrl_base(dev))) != HAL_OK) return st;
    }
    if ((st = configure(dev, div, gfs, afs)) != HAL_OK) return st;
    /* Leave bank 0 selected: every read after this is one transfer. */
    return select_bank(dev, 0u);
}

int icm20948_mag_present(const icm20948_t *dev)
{
    return dev != NULL && dev->mag_present;
}

float icm20948_odr_hz(const icm20948_t *dev)
{
    if (dev == NULL) {
        return 0.0f;
    }
    return (float)BASE_ODR_HZ / (float)(1u + dev->smplrt_div);
}

hal_status_t icm20948_data_ready(icm20948_t *dev, int *ready)
{
    if (dev == NULL || ready == NULL || dev->bus.read == NULL) {
        return HAL_E_PARAM;
    }
    uint8_t s = 0;
    hal_status_t st = reg_read(dev, 0u, ICM20948_B0_INT_STATUS_1, &s, 1u);
    if (st != HAL_OK) {
        return st;
    }
    *ready = (s & ICM20948_INT1_RAW_DATA_RDY) ? 1 : 0;
    return HAL_OK;
}

/* ---- conversion ------------------------------------------------------ */

static int16_t be16(const uint8_t *p)
{
    return (int16_t)(uint16_t)(((unsigned)p[0] << 8) | p[1]);
}

static int16_t le16(const uint8_t *p)
{
    return (int16_t)(uint16_t)(((unsigned)p[1] << 8) | p[0]);
}

static int saturated(int16_t v)
{
    return v == 32767 || v == -32768;
}

void icm20948_convert(const icm20948_t *dev, const uint8_t raw[ICM20948_BURST_LEN], icm20948_sample_t *out)
{
    uint32_t flags = 0;
    for (int i = 0; i < 3; i++) {
        out->acc_raw[i] = be16(&raw[2 * i]);
        out->gyr_raw[i] = be16(&raw[6 + 2 * i]);
        out->acc[i] = (float)out->acc_raw[i] * dev->acc_scale;
        out->gyr[i] = (float)out->gyr_raw[i] * dev->gyr_scale;
        if (saturated(out->acc_raw[i])) flags |= HAL_IMU_ACC_OVERRANGE;
        if (saturated(out->gyr_raw[i])) flags |= HAL_IMU_GYR_OVERRANGE;
    }
    out->temp_raw = be16(&raw[12]);
    out->temp_c = (float)out->temp_raw / TEMP_LSB_PER_DEGC + TEMP_OFFSET_DEGC;

    const uint8_t *m = &raw[14]; /* ST1, HXL, HXH, HYL, HYH, HZL, HZH, TMPS, ST2 */
    for (int i = 0; i < 3; i++) {
        out->mag_raw[i] = le16(&m[1 + 2 * i]);
    }
    /* AK09916 -> accel/gyro frame: X same, Y and Z reversed. */
    out->mag[0] = (float)out->mag_raw[0] * MAG_UT_PER_LSB;
    out->mag[1] = -(float)out->mag_raw[1] * MAG_UT_PER_LSB;
    out->mag[2] = -(float)out->mag_raw[2] * MAG_UT_PER_LSB;
    if (dev->mag_present) {
        if (m[8] & AK09916_ST2_HOFL) {
            flags |= HAL_IMU_MAG_OVERRANGE;
        } else if (m[0] & AK09916_ST1_DRDY) {
            flags |= HAL_IMU_MAG_VALID;
        }
    }
    out->flags = flags;
}

hal_status_t icm20948_read(icm20948_t *dev, icm20948_sample_t *out)
{
    if (dev == NULL || out == NULL || dev->bus.read == NULL) {
        return HAL_E_PARAM;
    }
    uint8_t raw[ICM20948_BURST_LEN];
    hal_status_t st = reg_read(dev, 0u, ICM20948_B0_ACCEL_XOUT_H, raw, sizeof raw);
    if (st != HAL_OK) {
        return st;
    }
    icm20948_convert(dev, raw, out);
    icm20948_stats_t *s = &dev->stats;
    s->reads++;

    if (dev->have_last && memcmp(raw, dev->last_raw, sizeof dev->last_raw) == 0) {
        s->same_raw_run++;
        if (s->same_raw_run > s->same_raw_max) s->same_raw_max = s->same_raw_run;
    } else {
        s->same_raw_run = 0;
    }
    memcpy(dev->last_raw, raw, sizeof dev->last_raw);
    dev->have_last = 1u;

    if (out->flags & HAL_IMU_GYR_OVERRANGE) s->gyr_overrange++;
    if (out->flags & HAL_IMU_ACC_OVERRANGE) s->acc_overrange++;
    if (dev->mag_present) {
        const uint8_t *m = &raw[14];
        /* With the AK09916 answering, reading ST2 clears DRDY, so at an ODR
         * above the 100 Hz mag rate two reads in a row never both carry DRDY
         * for the same bytes. A magnetometer that stopped answering leaves
         * its last block (with DRDY) in EXT_SLV_SENS_DATA: that is stale. */
        int stale = dev->have_last_mag && (dev->last_mag[0] & AK09916_ST1_DRDY) &&
                    memcmp(m, dev->last_mag, sizeof dev->last_mag) == 0;
        memcpy(dev->last_mag, m, sizeof dev->last_mag);
        dev->have_last_mag = 1u;
        if (stale) {
            out->flags &= ~HAL_IMU_MAG_VALID;
            s->mag_stale++;
        } else if (m[0] & AK09916_ST1_DRDY) {
            if (out->flags & HAL_IMU_MAG_OVERRANGE) s->mag_overflows++;
            if (m[0] & AK09916_ST1_DOR) s->mag_overruns++;
            if (out->flags & HAL_IMU_MAG_VALID) s->mag_new++;
        }
    }
    dev->n_samples++;
    return HAL_OK;
}

const icm20948_stats_t *icm20948_stats(const icm20948_t *dev)
{
    return dev != NULL ? &dev->stats : NULL;
}

/* ---- hal_imu_t adapter -------------------------------------------------- */

hal_status_t icm20948_imu_read(void *ctx, hal_imu_sample_t *out)
{
    icm20948_t *dev = (icm20948_t *)ctx;
    if (dev == NULL || out == NULL) {
        return HAL_E_PARAM;
    }
    hal_status_t st;
    if (dev->cfg.poll_drdy) {
        int ready = 0;
        if ((st = icm20948_data_ready(dev, &ready)) != HAL_OK) return st;
        if (!ready) {
            dev->stats.drdy_not_ready++;
            return HAL_E_AGAIN;
        }
    }
    icm20948_sample_t s;
    if ((st = icm20948_read(dev, &s)) != HAL_OK) return st;
    if (dev->clock != NULL && dev->clock->now_us != NULL) {
        out->t_us = dev->clock->now_us(dev->clock->ctx);
    } else {
        /* No clock: nominal sample period, wrapping like the clock would. */
        uint32_t period_us = (1000000u * (1u + dev->smplrt_div) + BASE_ODR_HZ / 2u) / BASE_ODR_HZ;
        out->t_us = (dev->n_samples - 1u) * period_us;
    }
    for (int i = 0; i < 3; i++) {
        out->gyr[i] = s.gyr[i];
        out->acc[i] = s.acc[i];
        out->mag[i] = (s.flags & HAL_IMU_MAG_VALID) ? s.mag[i] : 0.0f;
    }
    out->flags = s.flags;
    return HAL_OK;
}

void icm20948_bind_imu(icm20948_t *dev, hal_imu_t *imu)
{
    if (imu == NULL) {
        return;
    }
    imu->read = icm20948_imu_read;
    imu->ctx = dev;
}
