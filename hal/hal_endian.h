/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_endian.h — the one copy of the little-endian byte-order helpers, for
 * every file format and wire format of the project (hal_trace.h records on
 * the host and on the emulated MCU).
 *
 * Bytes are assembled with shifts, so the result is the same on any host
 * byte order and any alignment. Floats are IEEE-754 binary32 copied bit for
 * bit (NaN payloads and -0 included), through memcpy (no aliasing). Plain
 * C11, no heap; static inline, so each user gets the same code it had.
 */
#ifndef UPRIGHT_HAL_ENDIAN_H
#define UPRIGHT_HAL_ENDIAN_H

#include <stdint.h>
#include <string.h>

static inline uint32_t hal_get_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline void hal_put_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static inline float hal_get_le_f32(const uint8_t *p)
{
    const uint32_t u = hal_get_le32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static inline void hal_put_le_f32(uint8_t *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    hal_put_le32(p, u);
}

#endif
