/* SPDX-License-Identifier: Apache-2.0 */
/* i2c_dev.c — hal_bus_t on i2c-dev (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

#define I2C_MAX_XFER    256u /* bytes per call */
#define I2C_SMBUS_CHUNK 32u  /* I2C_SMBUS_BLOCK_MAX */

static hal_status_t i2c_errno(hal_linux_i2c_t *b, int e)
{
    b->errors++;
    switch (e) {
    case ENXIO:
    case EREMOTEIO:
        return HAL_E_NACK;
    case ETIMEDOUT:
        return HAL_E_TIMEOUT;
    case EAGAIN: /* arbitration lost */
    case EIO:
    case EPROTO:
        return HAL_E_BUS;
    case ENODEV:
        return HAL_E_NODEV;
    default:
        return HAL_E_IO;
    }
}

/* I2C_TIMEOUT is in units of 10 ms (jiffies on old kernels: still bounded). */
static void i2c_set_timeout(hal_linux_i2c_t *b, uint32_t timeout_us)
{
    if (timeout_us == 0) {
        timeout_us = 1000;
    }
    if (timeout_us == b->timeout_us) {
        return;
    }
    unsigned long t10ms = (timeout_us + 9999u) / 10000u;
    if (ioctl(b->fd, I2C_TIMEOUT, t10ms) == 0) {
        b->timeout_us = timeout_us;
    }
}

hal_status_t hal_linux_i2c_open(hal_linux_i2c_t *b, const char *dev, uint16_t addr)
{
    if (b == NULL || dev == NULL || addr < 0x03 || addr > 0x77) {
        fprintf(stderr, "hal_linux_i2c_open: bad argument (device '%s', address 0x%02x; 0x03..0x77)\n",
                dev ? dev : "(null)", addr);
        return HAL_E_PARAM;
    }
    memset(b, 0, sizeof *b);
    b->fd = open(dev, O_RDWR | O_CLOEXEC);
    if (b->fd < 0) {
        fprintf(stderr, "hal_linux_i2c_open: %s: %s\n", dev, strerror(errno));
        return errno == ENOENT || errno == ENODEV ? HAL_E_NODEV : HAL_E_IO;
    }
    b->addr = addr;
    unsigned long funcs = 0;
    if (ioctl(b->fd, I2C_FUNCS, &funcs) != 0) {
        fprintf(stderr, "hal_linux_i2c_open: I2C_FUNCS on %s: %s\n", dev, strerror(errno));
        hal_linux_i2c_close(b);
        return HAL_E_IO;
    }
    if (!(funcs & I2C_FUNC_I2C)) {
        if ((funcs & I2C_FUNC_SMBUS_I2C_BLOCK) != I2C_FUNC_SMBUS_I2C_BLOCK) {
            fprintf(stderr, "hal_linux_i2c_open: %s supports neither I2C transfers nor SMBus I2C-block\n", dev);
            hal_linux_i2c_close(b);
            return HAL_E_NODEV;
        }
        b->smbus_only = 1;
        if (ioctl(b->fd, I2C_SLAVE, (unsigned long)addr) != 0) {
            fprintf(stderr, "hal_linux_i2c_open: I2C_SLAVE 0x%02x: %s\n", addr, strerror(errno));
            hal_linux_i2c_close(b);
            return errno == EBUSY ? HAL_E_NODEV : HAL_E_IO;
        }
    }
    (void)ioctl(b->fd, I2C_RETRIES, 0UL); /* no endless retries: the caller decides */
    i2c_set_timeout(b, 10000);
    return HAL_OK;
}

void hal_linux_i2c_close(hal_linux_i2c_t *b)
{
    if (b != NULL && b->fd >= 0) {
        close(b->fd);
        b->fd = -1;
    }
}

static hal_status_t smbus_block(hal_linux_i2c_t *b, uint8_t rw, uint8_t reg, uint8_t *data, size_t len)
{
    while (len > 0) {
        size_t n = len > I2C_SMBUS_CHUNK ? I2C_SMBUS_CHUNK : len;
        union i2c_smbus_data d;
        memset(&d, 0, sizeof d);
        d.block[0] = (uint8_t)n;
        if (rw == I2C_SMBUS_WRITE) {
            memcpy(&d.block[1], data, n);
        }
        struct i2c_smbus_ioctl_data args = {
            .read_write = rw, .command = reg, .size = I2C_SMBUS_I2C_BLOCK_DATA, .data = &d};
        if (ioctl(b->fd, I2C_SMBUS, &args) < 0) {
            return i2c_errno(b, errno);
        }
        if (rw == I2C_SMBUS_READ) {
            if (d.block[0] < n) {
                b->errors++;
                return HAL_E_BUS;
            }
            memcpy(data, &d.block[1], n);
        }
        data += n;
        len -= n;
        reg = (uint8_t)(reg + n);
    }
    return HAL_OK;
}

static hal_status_t i2c_read(void *ctx, uint8_t reg, uint8_t *data, size_t len, uint32_t timeout_us)
{
    hal_linux_i2c_t *b = ctx;
    if (b == NULL || b->fd < 0 || (data == NULL && len) || len == 0 || len > I2C_MAX_XFER) {
        return HAL_E_PARAM;
    }
    i2c_set_timeout(b, timeout_us);
    if (b->smbus_only) {
        return smbus_block(b, I2C_SMBUS_READ, reg, data, len);
    }
    struct i2c_msg msgs[2] = {
        {.addr = b->addr, .flags = 0, .len = 1, .buf = &reg},
        {.addr = b->addr, .flags = I2C_M_RD, .len = (uint16_t)len, .buf = data},
    };
    struct i2c_rdwr_ioctl_data x = {.msgs = msgs, .nmsgs = 2};
    if (ioctl(b->fd, I2C_RDWR, &x) != 2) {
        return i2c_errno(b, errno);
    }
    return HAL_OK;
}

static hal_status_t i2c_write(void *ctx, uint8_t reg, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    hal_linux_i2c_t *b = ctx;
    if (b == NULL || b->fd < 0 || (data == NULL && len) || len > I2C_MAX_XFER) {
        return HAL_E_PARAM;
    }
    i2c_set_timeout(b, timeout_us);
    uint8_t buf[I2C_MAX_XFER + 1];
    if (b->smbus_only) {
        if (len == 0) {
            return HAL_E_PARAM;
        }
        memcpy(buf, data, len);
        return smbus_block(b, I2C_SMBUS_WRITE, reg, buf, len);
    }
    buf[0] = reg;
    if (len) {
        memcpy(&buf[1], data, len);
    }
    struct i2c_msg msg = {.addr = b->addr, .flags = 0, .len = (uint16_t)(len + 1), .buf = buf};
    struct i2c_rdwr_ioctl_data x = {.msgs = &msg, .nmsgs = 1};
    if (ioctl(b->fd, I2C_RDWR, &x) != 1) {
        return i2c_errno(b, errno);
    }
    return HAL_OK;
}

static void i2c_delay_us(void *ctx, uint32_t us)
{
    (void)ctx;
    struct timespec ts = {.tv_sec = (time_t)(us / 1000000u), .tv_nsec = (long)(us % 1000000u) * 1000L};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

void hal_linux_i2c_hal(hal_linux_i2c_t *b, hal_bus_t *out)
{
    out->read = i2c_read;
    out->write = i2c_write;
    out->delay_us = i2c_delay_us;
    out->ctx = b;
}
