/* SPDX-License-Identifier: Apache-2.0 */
/*
 * semihost.c — emulation only (UPRIGHT_EMU=1): ARM semihosting calls (raw
 * "bkpt 0xAB", ARM IHI 0042 / QEMU arm-compat-semi), the UPTI IMU source,
 * the motor sink and the UPTO result sink of hal_stm32f405.h.
 * Trace format: hal_trace.h.
 */
#include <string.h>
#include "hal_endian.h"
#include "hal_stm32f405.h"
#include "hal_trace.h"

#define SYS_OPEN                     0x01
#define SYS_CLOSE                    0x02
#define SYS_WRITE                    0x05
#define SYS_READ                     0x06
#define SYS_SEEK                     0x0A
#define SYS_FLEN                     0x0C
#define SYS_GET_CMDLINE              0x15
#define SYS_EXIT_EXTENDED            0x20
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static int32_t sh_call(int32_t op, void *arg)
{
    register int32_t r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

int32_t stm32_sh_open(const char *name, int32_t mode)
{
    uint32_t a[3] = {(uint32_t)(uintptr_t)name, (uint32_t)mode, (uint32_t)strlen(name)};
    return sh_call(SYS_OPEN, a);
}

int32_t stm32_sh_close(int32_t h)
{
    uint32_t a[1] = {(uint32_t)h};
    return sh_call(SYS_CLOSE, a);
}

int32_t stm32_sh_read(int32_t h, void *buf, uint32_t len)
{
    uint32_t a[3] = {(uint32_t)h, (uint32_t)(uintptr_t)buf, len};
    return sh_call(SYS_READ, a);
}

int32_t stm32_sh_write(int32_t h, const void *buf, uint32_t len)
{
    uint32_t a[3] = {(uint32_t)h, (uint32_t)(uintptr_t)buf, len};
    return sh_call(SYS_WRITE, a);
}

int32_t stm32_sh_seek(int32_t h, uint32_t pos)
{
    uint32_t a[2] = {(uint32_t)h, pos};
    return sh_call(SYS_SEEK, a);
}

int32_t stm32_sh_flen(int32_t h)
{
    uint32_t a[1] = {(uint32_t)h};
    return sh_call(SYS_FLEN, a);
}

int32_t stm32_sh_cmdline(char *buf, uint32_t len)
{
    uint32_t a[2] = {(uint32_t)(uintptr_t)buf, len};
    return sh_call(SYS_GET_CMDLINE, a);
}

void stm32_sh_puts(const char *s)
{
    static int32_t err = -1;
    if (err < 0) err = stm32_sh_open(":tt", STM32_SH_OPEN_A);
    if (err >= 0) (void)stm32_sh_write(err, s, (uint32_t)strlen(s));
}

void stm32_sh_exit(uint32_t status)
{
    uint32_t a[2] = {ADP_STOPPED_APPLICATION_EXIT, status};
    for (;;) (void)sh_call(SYS_EXIT_EXTENDED, a);
}

/* ---- IMU source ---- */
#define IN_CHUNK 32u
static struct {
    int32_t h;
    uint8_t open;
    uint32_t count, next, buf_n, buf_pos;
    uint8_t buf[IN_CHUNK * HAL_TRACE_IN_RECORD_BYTES];
} s_in;

static hal_status_t in_fail(const char *path, const char *what, hal_status_t st)
{
    stm32_sh_puts("upright-emu: ");
    stm32_sh_puts(path);
    stm32_sh_puts(": ");
    stm32_sh_puts(what);
    stm32_sh_puts("\n");
    if (s_in.open) (void)stm32_sh_close(s_in.h);
    s_in.open = 0u;
    return st;
}

static hal_status_t imu_read(void *ctx, hal_imu_sample_t *out)
{
    (void)ctx;
    if (!out) return HAL_E_PARAM;
    if (!s_in.open) return HAL_E_IO;
    if (s_in.next >= s_in.count) return HAL_E_EOF;
    if (s_in.buf_pos >= s_in.buf_n) {
        uint32_t n = s_in.count - s_in.next;
        if (n > IN_CHUNK) n = IN_CHUNK;
        if (stm32_sh_read(s_in.h, s_in.buf, n * HAL_TRACE_IN_RECORD_BYTES) != 0) return HAL_E_IO;
        s_in.buf_n = n;
        s_in.buf_pos = 0u;
    }
    const uint8_t *p = s_in.buf + s_in.buf_pos * HAL_TRACE_IN_RECORD_BYTES;
    out->t_us = hal_get_le32(p);
    for (int k = 0; k < 3; k++) {
        out->gyr[k] = hal_get_le_f32(p + 4 + 4 * k);
        out->acc[k] = hal_get_le_f32(p + 16 + 4 * k);
        out->mag[k] = hal_get_le_f32(p + 28 + 4 * k);
    }
    out->flags = hal_get_le32(p + 40);
    s_in.buf_pos++;
    s_in.next++;
    return HAL_OK;
}

static const hal_imu_t s_imu = {imu_read, 0};

hal_status_t stm32_emu_imu_open(const char *path, const hal_imu_t **imu, uint32_t *count)
{
    if (!path || !imu) return HAL_E_PARAM;
    s_in.h = stm32_sh_open(path, STM32_SH_OPEN_R);
    if (s_in.h < 0) return in_fail(path, "cannot open input", HAL_E_IO);
    s_in.open = 1u;
    const int32_t len = stm32_sh_flen(s_in.h);
    uint8_t hdr[HAL_TRACE_HEADER_BYTES] = {0}; /* the debugger fills it (the analyser cannot see that) */
    if (len < (int32_t)HAL_TRACE_HEADER_BYTES || stm32_sh_read(s_in.h, hdr, sizeof hdr) != 0)
        return in_fail(path, "truncated header (not a UPTI trace)", HAL_E_RANGE);
    if (memcmp(hdr, HAL_TRACE_MAGIC_IN, 4) != 0) return in_fail(path, "bad magic (expected UPTI)", HAL_E_RANGE);
    if (hal_get_le32(hdr + 4) != HAL_TRACE_VERSION) return in_fail(path, "unsupported trace version", HAL_E_RANGE);
    const uint32_t cnt = hal_get_le32(hdr + 8);
    if (cnt > 0x00FFFFFFu || (uint32_t)len != HAL_TRACE_HEADER_BYTES + cnt * HAL_TRACE_IN_RECORD_BYTES)
        return in_fail(path, "record count does not match the file length", HAL_E_RANGE);
    /* whole-file CRC before any record is used */
    uint32_t crc = 0u;
    for (uint32_t done = 0u; done < cnt;) {
        uint32_t n = cnt - done;
        if (n > IN_CHUNK) n = IN_CHUNK;
        if (stm32_sh_read(s_in.h, s_in.buf, n * HAL_TRACE_IN_RECORD_BYTES) != 0)
            return in_fail(path, "read error", HAL_E_IO);
        crc = hal_trace_crc32(crc, s_in.buf, n * HAL_TRACE_IN_RECORD_BYTES);
        done += n;
    }
    if (crc != hal_get_le32(hdr + 12)) return in_fail(path, "CRC mismatch (corrupted trace)", HAL_E_RANGE);
    if (stm32_sh_seek(s_in.h, HAL_TRACE_HEADER_BYTES) != 0) return in_fail(path, "seek failed", HAL_E_IO);
    s_in.count = cnt;
    s_in.next = s_in.buf_n = s_in.buf_pos = 0u;
    *imu = &s_imu;
    if (count) *count = cnt;
    return HAL_OK;
}

/* ---- motor sink ---- */
static struct {
    float duty[2];
    int enabled;
    uint32_t n_set;
} s_mot;

static hal_status_t mot_set(void *ctx, const float duty[2])
{
    (void)ctx;
    if (!duty) return HAL_E_PARAM;
    s_mot.n_set++;
    for (int k = 0; k < 2; k++) {
        float d = duty[k];
        if (d != d) { /* NaN: off, as the real driver does */
            s_mot.duty[0] = s_mot.duty[1] = 0.0f;
            s_mot.enabled = 0;
            return HAL_E_PARAM;
        }
        if (d > 1.0f) d = 1.0f;
        if (d < -1.0f) d = -1.0f;
        s_mot.duty[k] = s_mot.enabled ? d : 0.0f;
    }
    return HAL_OK;
}

static hal_status_t mot_enable(void *ctx, int on)
{
    (void)ctx;
    s_mot.enabled = on ? 1 : 0;
    if (!on) s_mot.duty[0] = s_mot.duty[1] = 0.0f;
    return HAL_OK;
}

static const hal_motor_t s_motor = {mot_set, mot_enable, 0};

void stm32_emu_motor_off(void)
{
    s_mot.enabled = 0;
    s_mot.duty[0] = s_mot.duty[1] = 0.0f;
}

const hal_motor_t *stm32_emu_motor(void)
{
    return &s_motor;
}

void stm32_emu_motor_state(float duty[2], int *enabled, uint32_t *n_set)
{
    if (duty) {
        duty[0] = s_mot.duty[0];
        duty[1] = s_mot.duty[1];
    }
    if (enabled) *enabled = s_mot.enabled;
    if (n_set) *n_set = s_mot.n_set;
}

/* ---- result sink ---- */
#define OUT_CHUNK 32u
static struct {
    int32_t h;
    uint8_t open;
    uint32_t count, crc, buf_n;
    uint8_t buf[OUT_CHUNK * HAL_TRACE_OUT_RECORD_BYTES];
} s_out;

static hal_status_t out_flush(void)
{
    const uint32_t n = s_out.buf_n * HAL_TRACE_OUT_RECORD_BYTES;
    s_out.buf_n = 0u;
    if (n == 0u) return HAL_OK;
    s_out.crc = hal_trace_crc32(s_out.crc, s_out.buf, n);
    return stm32_sh_write(s_out.h, s_out.buf, n) == 0 ? HAL_OK : HAL_E_IO;
}

static hal_status_t out_header(void)
{
    uint8_t hdr[HAL_TRACE_HEADER_BYTES];
    memcpy(hdr, HAL_TRACE_MAGIC_OUT, 4);
    hal_put_le32(hdr + 4, HAL_TRACE_VERSION);
    hal_put_le32(hdr + 8, s_out.count);
    hal_put_le32(hdr + 12, s_out.crc);
    return stm32_sh_write(s_out.h, hdr, sizeof hdr) == 0 ? HAL_OK : HAL_E_IO;
}

hal_status_t stm32_emu_out_open(const char *path)
{
    if (!path) return HAL_E_PARAM;
    s_out.h = stm32_sh_open(path, STM32_SH_OPEN_W);
    s_out.open = s_out.h >= 0;
    if (!s_out.open) {
        stm32_sh_puts("upright-emu: cannot create output file\n");
        return HAL_E_IO;
    }
    s_out.count = s_out.crc = s_out.buf_n = 0u;
    return out_header(); /* placeholder, rewritten by close */
}

hal_status_t stm32_emu_out_write(uint32_t t_us, const float q[4], float roll, float pitch, float yaw,
                                 const float bias[3], uint32_t flags)
{
    if (!s_out.open) return HAL_E_IO;
    uint8_t *p = s_out.buf + s_out.buf_n * HAL_TRACE_OUT_RECORD_BYTES;
    hal_put_le32(p, t_us);
    for (int k = 0; k < 4; k++) hal_put_le_f32(p + 4 + 4 * k, q[k]);
    hal_put_le_f32(p + 20, roll);
    hal_put_le_f32(p + 24, pitch);
    hal_put_le_f32(p + 28, yaw);
    for (int k = 0; k < 3; k++) hal_put_le_f32(p + 32 + 4 * k, bias[k]);
    hal_put_le32(p + 44, flags);
    /* hal_trace.h gives 52 bytes for 48 bytes of fields: bytes 48..51 are
     * written as zero (reserved). */
    hal_put_le32(p + 48, 0u);
    s_out.count++;
    if (++s_out.buf_n == OUT_CHUNK) return out_flush();
    return HAL_OK;
}

hal_status_t stm32_emu_out_close(void)
{
    if (!s_out.open) return HAL_E_IO;
    hal_status_t st = out_flush();
    if (st == HAL_OK && stm32_sh_seek(s_out.h, 0u) != 0) st = HAL_E_IO;
    if (st == HAL_OK) st = out_header();
    if (stm32_sh_close(s_out.h) != 0 && st == HAL_OK) st = HAL_E_IO;
    s_out.open = 0u;
    if (st != HAL_OK) stm32_sh_puts("upright-emu: writing the output file failed\n");
    return st;
}
