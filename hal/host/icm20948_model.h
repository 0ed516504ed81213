/* SPDX-License-Identifier: Apache-2.0 */
/*
 * icm20948_model.h — register-level model of the TDK ICM-20948 and its
 * AK09916 magnetometer, host only. It implements hal_bus_t, so the real
 * driver (hal/icm20948) runs against it unchanged, the way Zephyr tests
 * drivers against bus emulators.
 *
 * What is modelled
 *   - Four user banks of 128 registers, REG_BANK_SEL (0x7F) in every bank,
 *     burst reads/writes with address auto-increment inside a bank.
 *   - Power-on / DEVICE_RESET defaults: WHO_AM_I 0xEA, PWR_MGMT_1 0x41
 *     (asleep, auto clock), bank 0, all configuration cleared; the reset bit
 *     clears itself. Writes to read-only registers are ignored.
 *   - While asleep (PWR_MGMT_1.SLEEP) new samples do not reach the data
 *     registers.
 *   - icm20948_model_set_imu(): a physical sample (rad/s, m/s^2, degC in the
 *     chip's accel/gyro frame) is converted to raw with the full scale that
 *     GYRO_CONFIG_1 / ACCEL_CONFIG hold now (nominal sensitivities of the
 *     datasheet), rounded to nearest and saturated to -32768..32767, stored
 *     big-endian at 0x2D..0x3A; INT_STATUS_1.RAW_DATA_0_RDY is set (cleared
 *     when INT_STATUS_1 is read). If the I2C master is enabled
 *     (USER_CTRL.I2C_MST_EN) and slave 0 is enabled for reading, the modelled
 *     AK09916 registers SLV0_REG.. (LENG bytes) are copied to
 *     EXT_SLV_SENS_DATA_00.., as the chip's aux master does at every sample;
 *     a NACK sets I2C_MST_STATUS.I2C_SLV0_NACK and leaves the old bytes.
 *   - Slave 4 single-byte transactions (write SLV4_CTRL.EN) run at the
 *     chip's next internal sample: after one sample period of delay_us()
 *     time, or at the next set_imu(), whichever comes first (nothing runs
 *     while asleep). Then I2C_MST_STATUS.SLV4_DONE (+ SLV4_NACK when the AK
 *     is missing), EN clears, read data in SLV4_DI. I2C_MST_STATUS clears
 *     when read.
 *   - AK09916: WIA1 0x48 / WIA2 0x09, CNTL2 modes (power-down, single,
 *     continuous 10/20/50/100 Hz), CNTL3.SRST. icm20948_model_set_mag()
 *     gives a new field (uT, chip accel/gyro frame): it is turned into the
 *     AK09916 axes (X, -Y, -Z), 0.15 uT/LSB, little-endian HXL..HZH;
 *     |raw| > 32752 (4912 uT) sets ST2.HOFL. A measurement is only taken
 *     in a continuous or single mode. ST1.DRDY is set, and ST1.DOR when the
 *     previous one was not read; reading ST2 ends the read (clears DRDY/DOR).
 *
 * Fault injection (icm20948_model_t.fault, ICM20948_MODEL_F_* bits, plus
 * parameters in the struct)
 *   WRONG_ID     WHO_AM_I reads wrong_id (default 0x71, an MPU-9250).
 *   FAIL         after fail_after more successful transfers, every transfer
 *                returns fail_status (HAL_E_NACK, HAL_E_TIMEOUT, HAL_E_BUS);
 *                a timeout also adds the transfer's timeout_us to
 *                elapsed_us (virtual time the caller would have lost).
 *   STUCK        set_imu() no longer changes the data registers.
 *   SATURATE     set_imu() writes +32767 to every accel and gyro axis.
 *   MAG_MISSING  the AK09916 does not acknowledge (slave 0 and slave 4).
 *   RESET_STUCK  PWR_MGMT_1.DEVICE_RESET never clears. Without it, the bit
 *                reads back set for reset_busy_reads reads after a reset
 *                (default 0: done at once).
 *   AUX_HANG     the aux I2C master never completes a transaction (no
 *                SLV4_DONE, no slave-0 copies).
 *
 * Counters: bus_calls (every read/write), reads, writes, delay_us_total
 * (sum of delay_us requests), elapsed_us (timeouts), samples, mag_samples.
 * No heap; everything lives in icm20948_model_t.
 */
#ifndef UPRIGHT_ICM20948_MODEL_H
#define UPRIGHT_ICM20948_MODEL_H

#include <stdint.h>
#include "hal_bus.h"
#include "hal_status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ICM20948_MODEL_F_WRONG_ID    (1u << 0)
#define ICM20948_MODEL_F_FAIL        (1u << 1)
#define ICM20948_MODEL_F_STUCK       (1u << 2)
#define ICM20948_MODEL_F_SATURATE    (1u << 3)
#define ICM20948_MODEL_F_MAG_MISSING (1u << 4)
#define ICM20948_MODEL_F_RESET_STUCK (1u << 5)
#define ICM20948_MODEL_F_AUX_HANG    (1u << 6)

#define ICM20948_MODEL_AK_REGS 0x33u /* AK09916 register space modelled: 0x00..0x32 */

typedef struct icm20948_model {
    uint8_t regs[4][128]; /* user banks 0..3 */
    uint8_t bank;         /* selected user bank */
    uint8_t ak[ICM20948_MODEL_AK_REGS];

    /* fault injection */
    uint32_t fault;            /* ICM20948_MODEL_F_* */
    uint8_t wrong_id;          /* WHO_AM_I under F_WRONG_ID */
    uint32_t fail_after;       /* transfers that still succeed under F_FAIL */
    hal_status_t fail_status;  /* what a failing transfer returns */
    uint32_t reset_busy_reads; /* PWR_MGMT_1 reads that still show DEVICE_RESET after a reset */
    uint32_t aux_latency_us;   /* extra delay_us() time before a slave-4 transaction completes */
    uint32_t reset_busy_left;

    /* counters */
    uint32_t bus_calls, reads, writes;
    uint64_t delay_us_total;
    uint64_t elapsed_us;
    uint32_t samples, mag_samples;
    uint32_t slv4_transactions;

    /* virtual time, advanced by delay_us(): an aux (slave 4) transaction
     * completes at the next internal sample, one sample period
     * (1125 Hz / (1 + GYRO_SMPLRT_DIV)) after it was started, or at the
     * next set_imu() */
    uint64_t time_us;
    uint8_t slv4_pending;
    uint64_t slv4_due_us;
    uint64_t next_sample_us, next_mag_us; /* icm20948_model_run() schedule: next sample / mag times */
} icm20948_model_t;

/* Power-on state, no faults, counters zero. */
void icm20948_model_init(icm20948_model_t *m);

/* Fill a hal_bus_t whose ctx is m. */
void icm20948_model_bus(icm20948_model_t *m, hal_bus_t *bus);

/* New accel/gyro sample (rad/s, m/s^2, degC), then the aux master copies
 * the AK09916 block (see above). */
void icm20948_model_set_imu(icm20948_model_t *m, const float gyr[3], const float acc[3], float temp_c);

/* New magnetic field measurement (uT, chip accel/gyro frame). */
void icm20948_model_set_mag(icm20948_model_t *m, const float mag[3]);

/* Free-running use (the simulation): hold the physical input for dt_us of
 * chip time; the model produces its own samples on the way, accel/gyro at
 * 1125 Hz / (1 + GYRO_SMPLRT_DIV) and, in continuous mode, the magnetometer
 * at its CNTL2 rate (10/20/50/100 Hz), each through set_mag()/set_imu().
 * Returns the number of accel/gyro samples produced. */
typedef struct icm20948_model_input {
    float gyr[3]; /* rad/s */
    float acc[3]; /* m/s^2 */
    float mag[3]; /* uT */
    float temp_c;
} icm20948_model_input_t;
uint32_t icm20948_model_run(icm20948_model_t *m, uint32_t dt_us, const icm20948_model_input_t *in);

/* Raw value the model stores for a physical value and a sensitivity
 * (LSB per unit): round to nearest, saturate to int16. */
int16_t icm20948_model_to_raw(float value, float lsb_per_unit);

/* Direct register access for tests (no side effects, no counters). */
uint8_t icm20948_model_peek(const icm20948_model_t *m, uint8_t bank, uint8_t reg);

/* The bus callbacks themselves. */
hal_status_t icm20948_model_read(void *ctx, uint8_t reg, uint8_t *data, size_t len, uint32_t timeout_us);
hal_status_t icm20948_model_write(void *ctx, uint8_t reg, const uint8_t *data, size_t len, uint32_t timeout_us);
void icm20948_model_delay_us(void *ctx, uint32_t us);

#ifdef __cplusplus
}
#endif
#endif
