/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_trace.h — binary trace records exchanged between the host tools and
 * a target without a file system parser (the emulated MCU reads IMU samples
 * and writes results through semihosting in this format).
 *
 * File = header, then count records, all little-endian, IEEE-754 binary32:
 *   header (16 bytes): magic[4], uint32 version, uint32 count, uint32 crc32
 *     crc32 is the IEEE CRC-32 (poly 0xEDB88320, init/xorout 0xFFFFFFFF) of
 *     all record bytes that follow the header.
 *   IMU input record (44 bytes, magic "UPTI"): uint32 t_us, float gyr[3]
 *     rad/s, float acc[3] m/s^2, float mag[3] uT, uint32 flags (HAL_IMU_*)
 *   result record (52 bytes, magic "UPTO"): uint32 t_us, float q[4],
 *     float roll, pitch, yaw (rad), float bias[3] (rad/s), uint32 flags
 *     (FUSION_FLAG_*), uint32 reserved, always 0 (so the host's and the
 *     MCU's files are byte-identical)
 * A reader rejects a wrong magic, version, count or CRC before using any
 * record: a corrupted file is an error, never a shorter trace.
 * Byte order: hal_endian.h.
 */
#ifndef UPRIGHT_HAL_TRACE_H
#define UPRIGHT_HAL_TRACE_H

#include <stddef.h>
#include <stdint.h>

#define HAL_TRACE_VERSION          1u
#define HAL_TRACE_HEADER_BYTES     16u
#define HAL_TRACE_IN_RECORD_BYTES  44u
#define HAL_TRACE_OUT_RECORD_BYTES 52u
#define HAL_TRACE_MAGIC_IN         "UPTI"
#define HAL_TRACE_MAGIC_OUT        "UPTO"

/* Incremental IEEE CRC-32: crc = hal_trace_crc32(0, a, n); crc = hal_trace_crc32(crc, b, m); */
static inline uint32_t hal_trace_crc32(uint32_t crc, const uint8_t *p, size_t n)
{
    crc = ~crc;
    while (n--) {
        crc ^= *p++;
        for (int k = 0; k < 8; k++) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return ~crc;
}

#endif
