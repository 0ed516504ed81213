/* SPDX-License-Identifier: Apache-2.0 */
/*
 * icm20948.h — TDK InvenSense ICM-20948 9-axis IMU driver (gyroscope,
 * accelerometer, and the AK09916 magnetometer behind the ICM's auxiliary
 * I2C master), written against hal_bus_t (I2C or SPI register access).
 *
 * What it does
 *   icm20948_init(): identity check (WHO_AM_I = 0xEA), device reset with a
 *   bounded poll, clock select (auto PLL), wake, ranges / low-pass / output
 *   data rate from icm20948_config_t, data-ready interrupt (INT1 pin and
 *   INT_STATUS_1), then the magnetometer: I2C master on, AK09916 identity
 *   (WIA2 = 0x09) through slave 4, soft reset, continuous mode 100 Hz, and
 *   slave 0 set to copy ST1..ST2 (9 bytes) into EXT_SLV_SENS_DATA_00.. at
 *   every sample. A missing magnetometer is not fatal: the driver then gives
 *   gyro/accel only and never sets HAL_IMU_MAG_VALID.
 *   icm20948_read(): ONE burst bus read of bank 0 0x2D..0x43 (accel, gyro,
 *   temperature, the 9 copied magnetometer bytes), scaled to SI units.
 *   icm20948_bind_imu(): the driver as a hal_imu_t sample source.
 *
 * Units and frames
 *   gyro rad/s, accelerometer m/s^2 (specific force, 1 g = 9.80665 m/s^2),
 *   magnetometer uT, temperature degC. All three in the accel/gyro frame of
 *   the chip: the AK09916 axes are X_mag = X, Y_mag = -Y, Z_mag = -Z relative
 *   to the accel/gyro axes (datasheet DS-000189 fig. "orientation of axes of
 *   sensitivity"; the same diag(1,-1,-1) compass mount matrix is used by the
 *   SparkFun ICM-20948 DMP set-up), so the driver negates mag Y and Z.
 *   Sensitivities (datasheet nominal): gyro 131 / 65.5 / 32.8 / 16.4 LSB/dps
 *   for +-250 / 500 / 1000 / 2000 dps; accel 16384 / 8192 / 4096 / 2048 LSB/g
 *   for +-2 / 4 / 8 / 16 g; mag 0.15 uT/LSB (+-4912 uT); temperature
 *   T = raw / 333.87 + 21 degC.
 *
 * Ranges and validation (icm20948_init returns HAL_E_PARAM otherwise)
 *   gyro_fs_dps 250|500|1000|2000, accel_fs_g 2|4|8|16, gyro_dlpf and
 *   accel_dlpf 0..7 (DLPFCFG; 3 dB bandwidths below), odr_hz 5..1125 (the
 *   divider is round(1125 / odr_hz) - 1, icm20948_odr_hz() gives the actual
 *   rate; DS-000189 gives 1.125 kHz / (1 + ACCEL_SMPLRT_DIV) for the accel and
 *   1.1 kHz / (1 + GYRO_SMPLRT_DIV) for the gyro, the same divider is
 *   written to both), timeout_us 1..100000 per bus transfer.
 *     gyro  DLPFCFG 0..7: 196.6 151.8 119.5 51.2 23.9 11.6 5.7 361.4 Hz
 *     accel DLPFCFG 0..7: 246.0 246.0 111.4 50.4 23.9 11.5 5.7 473.0 Hz
 *   The DLPF is always on (FCHOICE = 1): the sample-rate dividers only act
 *   with it.
 *
 * Flags and health
 *   HAL_IMU_GYR_OVERRANGE / HAL_IMU_ACC_OVERRANGE when a raw axis sits at
 *   +32767 or -32768 (saturated), HAL_IMU_MAG_OVERRANGE on AK09916 ST2.HOFL
 *   (that mag sample is then not valid), HAL_IMU_MAG_VALID only for a new
 *   (ST1.DRDY), non-overflowed magnetometer measurement. A magnetometer that
 *   stops answering leaves its last block, DRDY included, in
 *   EXT_SLV_SENS_DATA: a block with DRDY identical to the previous read's is
 *   stale and never reported as new. (With the AK answering, the read of ST2
 *   clears DRDY, so this needs odr_hz above the 100 Hz magnetometer rate:
 *   below it, a constant noise-free field would be taken for stale.)
 *   The aux master copies the AK block at every accel/gyro sample, so a
 *   caller reading slower than the ODR loses the magnetometer samples whose
 *   copy was overwritten before it was read: at the default 562.5 Hz ODR read
 *   by a 500 Hz loop, about 1 in 9 (~89 of the 100 per second reach the
 *   caller; bench_icm20948 / test free_run measure it).
 *   Stuck data is the fusion's job; the driver only counts how many times
 *   in a row the accel+gyro+temp bytes came back bit-identical
 *   (icm20948_stats_t.same_raw_run).
 *
 * Errors and time bounds
 *   Every bus error is returned as is (HAL_E_NACK, HAL_E_TIMEOUT, HAL_E_BUS);
 *   the driver never retries: one failed transfer ends the call, so a call
 *   costs at most a fixed number of bus transfers (init: <= ICM20948_INIT_MAX_BUS_CALLS,
 *   read: 1 or 2). Wrong identity: HAL_E_NODEV. Reset bit that does not
 *   clear or an I2C-master transaction that never completes: HAL_E_TIMEOUT
 *   after a bounded poll. A register that reads back different from what
 *   was written: HAL_E_IO.
 *
 * Start-up time: icm20948_init waits through bus->delay_us (about 51 ms in
 * total: reset 10 ms, gyro start-up 35 ms, aux bus ~6 ms); on real hardware
 * delay_us must be provided (NULL skips the waits: fine for a model only).
 *
 * Properties: C11, single precision, no heap, no libm, all state in
 * icm20948_t (statically allocated by the caller).
 *
 * Register addresses: DS-000189 rev 1.3 sections 7-8 and the AK09916
 * datasheet section 12 map, cross-checked with SparkFun's
 * ICM_20948_REGISTERS.h (user banks 0-3, AK09916 block) and PX4's
 * ICM20948_AK09916.cpp (SLV0 copy of the AK block, HOFL check).
 */
#ifndef UPRIGHT_ICM20948_H
#define UPRIGHT_ICM20948_H

#include <stdint.h>
#include "hal_bus.h"
#include "hal_clock.h"
#include "hal_imu.h"
#include "hal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- register map (bank in the comment) ---------------------------------- */
#define ICM20948_REG_BANK_SEL            0x7Fu /* all banks, USER_BANK in bits 5:4 */
/* bank 0 */
#define ICM20948_B0_WHO_AM_I             0x00u
#define ICM20948_B0_USER_CTRL            0x03u
#define ICM20948_B0_LP_CONFIG            0x05u
#define ICM20948_B0_PWR_MGMT_1           0x06u
#define ICM20948_B0_PWR_MGMT_2           0x07u
#define ICM20948_B0_INT_PIN_CFG          0x0Fu
#define ICM20948_B0_INT_ENABLE           0x10u
#define ICM20948_B0_INT_ENABLE_1         0x11u
#define ICM20948_B0_I2C_MST_STATUS       0x17u
#define ICM20948_B0_INT_STATUS           0x19u
#define ICM20948_B0_INT_STATUS_1         0x1Au
#define ICM20948_B0_ACCEL_XOUT_H         0x2Du
#define ICM20948_B0_GYRO_XOUT_H          0x33u
#define ICM20948_B0_TEMP_OUT_H           0x39u
#define ICM20948_B0_EXT_SLV_SENS_DATA_00 0x3Bu
/* bank 2 */
#define ICM20948_B2_GYRO_SMPLRT_DIV      0x00u
#define ICM20948_B2_GYRO_CONFIG_1        0x01u
#define ICM20948_B2_ODR_ALIGN_EN         0x09u
#define ICM20948_B2_ACCEL_SMPLRT_DIV_1   0x10u
#define ICM20948_B2_ACCEL_SMPLRT_DIV_2   0x11u
#define ICM20948_B2_ACCEL_CONFIG         0x14u
/* bank 3 */
#define ICM20948_B3_I2C_MST_ODR_CONFIG   0x00u
#define ICM20948_B3_I2C_MST_CTRL         0x01u
#define ICM20948_B3_I2C_MST_DELAY_CTRL   0x02u
#define ICM20948_B3_I2C_SLV0_ADDR        0x03u
#define ICM20948_B3_I2C_SLV0_REG         0x04u
#define ICM20948_B3_I2C_SLV0_CTRL        0x05u
#define ICM20948_B3_I2C_SLV0_DO          0x06u
#define ICM20948_B3_I2C_SLV4_ADDR        0x13u
#define ICM20948_B3_I2C_SLV4_REG         0x14u
#define ICM20948_B3_I2C_SLV4_CTRL        0x15u
#define ICM20948_B3_I2C_SLV4_DO          0x16u
#define ICM20948_B3_I2C_SLV4_DI          0x17u

/* bits */
#define ICM20948_WHO_AM_I_VALUE        0xEAu
#define ICM20948_PWR1_DEVICE_RESET     0x80u
#define ICM20948_PWR1_SLEEP            0x40u
#define ICM20948_PWR1_CLKSEL_AUTO      0x01u
#define ICM20948_USER_CTRL_I2C_MST_EN  0x20u
#define ICM20948_USER_CTRL_I2C_MST_RST 0x02u
#define ICM20948_USER_CTRL_I2C_IF_DIS  0x10u
#define ICM20948_INT1_RAW_DATA_RDY     0x01u /* INT_ENABLE_1 / INT_STATUS_1 bit 0 */
#define ICM20948_I2C_SLV_RNW           0x80u /* SLVx_ADDR bit 7: read */
#define ICM20948_I2C_SLV_EN            0x80u /* SLVx_CTRL bit 7 */
#define ICM20948_MST_STATUS_SLV0_NACK  0x01u
#define ICM20948_MST_STATUS_SLV4_NACK  0x10u
#define ICM20948_MST_STATUS_SLV4_DONE  0x40u
#define ICM20948_I2C_MST_CLK_345KHZ    0x07u /* I2C_MST_CTRL clock code 7 (datasheet recommends) */

/* AK09916 (on the auxiliary I2C bus) */
#define AK09916_I2C_ADDR         0x0Cu
#define AK09916_WIA1             0x00u /* 0x48 */
#define AK09916_WIA2             0x01u /* 0x09 */
#define AK09916_ST1              0x10u /* bit0 DRDY, bit1 DOR */
#define AK09916_HXL              0x11u /* HXL..HZH little-endian, 0x11..0x16 */
#define AK09916_TMPS             0x17u /* dummy */
#define AK09916_ST2              0x18u /* bit3 HOFL; reading it ends the data read */
#define AK09916_CNTL2            0x31u /* mode */
#define AK09916_CNTL3            0x32u /* bit0 SRST */
#define AK09916_WIA2_VALUE       0x09u
#define AK09916_ST1_DRDY         0x01u
#define AK09916_ST1_DOR          0x02u
#define AK09916_ST2_HOFL         0x08u
#define AK09916_CNTL2_CONT_100HZ 0x08u /* continuous measurement mode 4 */
#define AK09916_CNTL3_SRST       0x01u
#define AK09916_READ_LEN         9u /* ST1, HXL..HZH, TMPS, ST2 */

/* The one burst read: ACCEL_XOUT_H .. EXT_SLV_SENS_DATA_08 */
#define ICM20948_BURST_LEN (14u + AK09916_READ_LEN)

/* Upper bound on the transfers icm20948_init makes. Worst path (counted):
 * identity 2 + reset 12 (10 polls) + SPI 1 + wake 4 + aux master set-up 6
 * + 4 slave-4 transactions x 18 (10 status polls each) + slave 0 5
 * + bank 2 config 9 + interrupt 4 + bank 0 1 = 116. So init takes at most
 * 116 x timeout_us of bus time plus ~100 ms of delays. */
#define ICM20948_INIT_MAX_BUS_CALLS 116u
#define ICM20948_DEFAULT_TIMEOUT_US 1000u

typedef struct icm20948_config {
    uint16_t gyro_fs_dps; /* 250, 500, 1000, 2000 */
    uint8_t accel_fs_g;   /* 2, 4, 8, 16 */
    uint8_t gyro_dlpf;    /* GYRO_DLPFCFG 0..7 */
    uint8_t accel_dlpf;   /* ACCEL_DLPFCFG 0..7 */
    uint16_t odr_hz;      /* wanted output data rate, 5..1125 Hz (gyro and accel) */
    uint8_t use_mag;      /* 1: set up the AK09916 (missing one is not an error) */
    uint8_t poll_drdy;    /* 1: hal_imu read checks INT_STATUS_1 first (HAL_E_AGAIN if no new data) */
    uint8_t spi;          /* 1: the bus is SPI (USER_CTRL.I2C_IF_DIS is set and kept); the
                              bus backend adds the SPI read bit (0x80) to the address itself */
    uint32_t timeout_us;  /* per bus transfer, 1..100000 */
} icm20948_config_t;

typedef struct icm20948_sample {
    int16_t acc_raw[3], gyr_raw[3], temp_raw;
    int16_t mag_raw[3]; /* AK09916 axes, as read */
    float gyr[3];       /* rad/s, chip accel/gyro frame */
    float acc[3];       /* m/s^2 */
    float mag[3];       /* uT, mapped into the accel/gyro frame; valid with HAL_IMU_MAG_VALID */
    float temp_c;
    uint32_t flags; /* HAL_IMU_* */
} icm20948_sample_t;

typedef struct icm20948_stats {
    uint32_t reads;        /* successful burst reads */
    uint32_t bus_errors;   /* failed transfers seen */
    uint32_t same_raw_run; /* consecutive reads with bit-identical accel+gyro+temp bytes (0 = last one changed) */
    uint32_t same_raw_max; /* longest such run */
    uint32_t gyr_overrange, acc_overrange; /* samples flagged */
    uint32_t mag_new;                      /* magnetometer samples accepted */
    uint32_t mag_overflows;                /* ST2.HOFL seen */
    uint32_t mag_overruns;                 /* ST1.DOR seen (a mag sample was skipped) */
    uint32_t mag_stale;                    /* reads whose mag block was a stale repeat (magnetometer silent) */
    uint32_t drdy_not_ready;               /* hal_imu reads answered HAL_E_AGAIN */
} icm20948_stats_t;

typedef struct icm20948 {
    hal_bus_t bus;
    icm20948_config_t cfg;
    const hal_clock_t *clock; /* sample time source; may be NULL (then t_us counts nominal periods) */
    float gyr_scale;          /* rad/s per LSB */
    float acc_scale;          /* m/s^2 per LSB */
    uint16_t smplrt_div;
    uint8_t bank; /* cached REG_BANK_SEL bank, 0xFF = unknown */
    uint8_t mag_present;
    uint8_t have_last;
    uint8_t last_raw[14];
    uint8_t last_mag[AK09916_READ_LEN]; /* ST1..ST2 block of the previous read */
    uint8_t have_last_mag;
    uint32_t n_samples;
    icm20948_stats_t stats;
} icm20948_t;

/* Defaults: +-2000 dps, +-16 g (a vehicle sees shocks), DLPF 3 (51 / 50 Hz),
 * 562.5 Hz ODR (divider 1, next above 500 Hz), magnetometer on, data-ready
 * polling off (the fixed-rate tick paces the reads), I2C bus, 1 ms bus timeout. */
void icm20948_config_default(icm20948_config_t *c);

/* Probe, reset and configure. HAL_OK (check icm20948_mag_present()),
 * HAL_E_PARAM (bad config / NULL), HAL_E_NODEV (wrong WHO_AM_I), bus codes,
 * HAL_E_TIMEOUT (reset never completed), HAL_E_IO (config read-back differs). */
hal_status_t icm20948_init(icm20948_t *dev, const hal_bus_t *bus, const icm20948_config_t *cfg,
                           const hal_clock_t *clock);

/* 1 when the AK09916 answered at init. */
int icm20948_mag_present(const icm20948_t *dev);

/* Actual output data rate [Hz] after init: 1125 / (1 + divider). */
float icm20948_odr_hz(const icm20948_t *dev);

/* Data-ready: reads INT_STATUS_1 (clears it). *ready = 1 when a new sample
 * was produced since the last check. */
hal_status_t icm20948_data_ready(icm20948_t *dev, int *ready);

/* One burst read and scaling. */
hal_status_t icm20948_read(icm20948_t *dev, icm20948_sample_t *out);

/* Scale raw bytes as the burst read returns them (exposed for tests). */
void icm20948_convert(const icm20948_t *dev, const uint8_t raw[ICM20948_BURST_LEN], icm20948_sample_t *out);

const icm20948_stats_t *icm20948_stats(const icm20948_t *dev);

/* hal_imu_t over this driver: read() = optional data-ready check + burst
 * read; t_us from the clock given to init. */
void icm20948_bind_imu(icm20948_t *dev, hal_imu_t *imu);
hal_status_t icm20948_imu_read(void *ctx, hal_imu_sample_t *out);

#ifdef __cplusplus
}
#endif
#endif
