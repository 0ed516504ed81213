/* SPDX-License-Identifier: Apache-2.0 */
/* pwm_sysfs.c — hal_motor_t on the sysfs PWM class + gate enable line (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

void hal_linux_pwm_config_default(hal_linux_pwm_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->root = HAL_LINUX_PWM_ROOT_DEFAULT;
    cfg->chip = 0;
    for (int i = 0; i < 4; i++) {
        cfg->channel[i] = i;
    }
    cfg->period_ns = 50000; /* 20 kHz: above hearing */
}

static int write_str(const char *path, const char *s)
{
    int fd = open(path, O_WRONLY | O_TRUNC | O_CLOEXEC);
    if (fd < 0) {
        return -1;
    }
    size_t n = strlen(s);
    ssize_t w = write(fd, s, n);
    int e = errno;
    close(fd);
    errno = e;
    return w == (ssize_t)n ? 0 : -1;
}

/* Writes a decimal value at offset 0 of an open sysfs attribute. */
static int put_u32(int fd, uint32_t v)
{
    char b[16];
    int n = snprintf(b, sizeof b, "%u", v);
    if (pwrite(fd, b, (size_t)n, 0) != n) {
        return -1;
    }
    (void)ftruncate(fd, n); /* plain files (test folders); sysfs ignores it */
    return 0;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {.tv_sec = 0, .tv_nsec = ms * 1000000L};
    nanosleep(&ts, NULL);
}

static hal_status_t pwm_fail(hal_linux_pwm_t *p, const char *path, hal_status_t st)
{
    fprintf(stderr, "hal_linux_pwm_open: %s: %s\n", path, strerror(errno));
    hal_linux_pwm_close(p);
    return st;
}

/* Channels 0..9999, each at most once. */
static hal_status_t check_channels(const hal_linux_pwm_config_t *cfg)
{
    for (int i = 0; i < 4; i++) {
        if (cfg->channel[i] < 0 || cfg->channel[i] > 9999) {
            fprintf(stderr, "hal_linux_pwm_open: channel %d out of range\n", cfg->channel[i]);
            return HAL_E_PARAM;
        }
        for (int j = 0; j < i; j++) {
            if (cfg->channel[i] == cfg->channel[j]) {
                fprintf(stderr, "hal_linux_pwm_open: channel %d used twice\n", cfg->channel[i]);
                return HAL_E_PARAM;
            }
        }
    }
    return HAL_OK;
}

/* Exports channel i of chipdir when it is not yet, and waits (bounded) for
 * its enable file to become writable: the kernel creates pwmM/ at once;
 * udev may still fix permissions. chdir_ is the channel's directory. */
static hal_status_t export_channel(hal_linux_pwm_t *p, const char *chipdir, const char *chdir_, int channel)
{
    struct stat sb;
    char path[600];
    if (stat(chdir_, &sb) == 0) {
        return HAL_OK;
    }
    char num[16];
    snprintf(num, sizeof num, "%d", channel);
    snprintf(path, sizeof path, "%s/export", chipdir);
    if (write_str(path, num) != 0) {
        return pwm_fail(p, path, HAL_E_IO);
    }
    int ok = 0;
    for (int t = 0; t < 100 && !ok; t++) {
        snprintf(path, sizeof path, "%s/enable", chdir_);
        ok = access(path, W_OK) == 0;
        if (!ok) {
            sleep_ms(10);
        }
    }
    if (!ok) {
        errno = ETIMEDOUT;
        return pwm_fail(p, chdir_, HAL_E_TIMEOUT);
    }
    return HAL_OK;
}

/* Channel i: exported, disabled, duty 0, the period, the polarity. */
static hal_status_t open_channel(hal_linux_pwm_t *p, const hal_linux_pwm_config_t *cfg, const char *chipdir, int i)
{
    char chdir_[560], path[600];
    snprintf(chdir_, sizeof chdir_, "%s/pwm%d", chipdir, cfg->channel[i]);
    hal_status_t st = export_channel(p, chipdir, chdir_, cfg->channel[i]);
    if (st != HAL_OK) {
        return st;
    }
    snprintf(path, sizeof path, "%s/enable", chdir_);
    if ((p->enable_fd[i] = open(path, O_WRONLY | O_CLOEXEC)) < 0 || put_u32(p->enable_fd[i], 0) != 0) {
        return pwm_fail(p, path, HAL_E_IO);
    }
    /* duty must not exceed the period: zero it before changing the period. */
    snprintf(path, sizeof path, "%s/duty_cycle", chdir_);
    if ((p->duty_fd[i] = open(path, O_WRONLY | O_CLOEXEC)) < 0 || put_u32(p->duty_fd[i], 0) != 0) {
        return pwm_fail(p, path, HAL_E_IO);
    }
    snprintf(path, sizeof path, "%s/period", chdir_);
    char num[16];
    snprintf(num, sizeof num, "%u", cfg->period_ns);
    if (write_str(path, num) != 0) {
        return pwm_fail(p, path, HAL_E_IO);
    }
    snprintf(path, sizeof path, "%s/polarity", chdir_);
    if (write_str(path, cfg->inverted ? "inversed" : "normal") != 0 && cfg->inverted) {
        return pwm_fail(p, path, HAL_E_IO); /* normal polarity may be fixed: fine */
    }
    return HAL_OK;
}

hal_status_t hal_linux_pwm_open(hal_linux_pwm_t *p, const hal_linux_pwm_config_t *cfg)
{
    if (p == NULL || cfg == NULL || cfg->root == NULL || cfg->chip < 0 || cfg->chip > 9999 || cfg->period_ns < 1000u ||
        cfg->period_ns > 100000000u) {
        fprintf(stderr, "hal_linux_pwm_open: bad argument (root, chip >= 0, period 1000..100000000 ns)\n");
        return HAL_E_PARAM;
    }
    memset(p, 0, sizeof *p);
    for (int i = 0; i < 4; i++) {
        p->duty_fd[i] = p->enable_fd[i] = -1;
    }
    if (check_channels(cfg) != HAL_OK) {
        return HAL_E_PARAM;
    }
    p->period_ns = cfg->period_ns;
    p->gate = cfg->gate;
    char chipdir[512];
    snprintf(chipdir, sizeof chipdir, "%s/pwmchip%d", cfg->root, cfg->chip);
    struct stat sb;
    if (stat(chipdir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
        errno = ENOENT;
        return pwm_fail(p, chipdir, HAL_E_NODEV);
    }
    for (int i = 0; i < 4; i++) {
        hal_status_t st = open_channel(p, cfg, chipdir, i);
        if (st != HAL_OK) {
            return st;
        }
    }
    if (p->gate) {
        p->gate->write(p->gate->ctx, HAL_GPIO_MOTOR_ENABLE, 0);
    }
    return HAL_OK;
}

void hal_linux_pwm_hal(hal_linux_pwm_t *p, hal_motor_t *out)
{
    out->set = hal_linux_pwm_set;
    out->enable = hal_linux_pwm_enable;
    out->ctx = p;
}

void hal_linux_pwm_close(hal_linux_pwm_t *p)
{
    if (p == NULL) {
        return;
    }
    hal_linux_pwm_force_off(p);
    if (p->gate) {
        p->gate->write(p->gate->ctx, HAL_GPIO_MOTOR_ENABLE, 0);
    }
    for (int i = 0; i < 4; i++) {
        if (p->duty_fd[i] >= 0) close(p->duty_fd[i]);
        if (p->enable_fd[i] >= 0) close(p->enable_fd[i]);
        p->duty_fd[i] = p->enable_fd[i] = -1;
    }
}

hal_status_t hal_linux_pwm_set(void *ctx, const float duty[2])
{
    hal_linux_pwm_t *p = ctx;
    if (p == NULL || duty == NULL || p->duty_fd[0] < 0) {
        return HAL_E_PARAM;
    }
    hal_status_t st = HAL_OK;
    uint32_t want[4];
    for (int w = 0; w < 2; w++) {
        float d = duty[w];
        if (!isfinite(d)) {
            d = 0.0f; /* bad input: no drive on that wheel */
            st = HAL_E_PARAM;
        }
        d = d > 1.0f ? 1.0f : (d < -1.0f ? -1.0f : d);
        if (!p->enabled) {
            d = 0.0f;
        }
        uint32_t ns = (uint32_t)(fabsf(d) * (float)p->period_ns + 0.5f);
        if (ns > p->period_ns) {
            ns = p->period_ns;
        }
        want[(size_t)w * 2u] = d > 0.0f ? ns : 0u;      /* forward channel */
        want[(size_t)w * 2u + 1u] = d < 0.0f ? ns : 0u; /* reverse channel */
    }
    /* Lower the falling channel before raising the other: never both driven. */
    for (int pass = 0; pass < 2; pass++) {
        for (int i = 0; i < 4; i++) {
            int lowering = want[i] < p->duty_ns[i];
            if ((pass == 0) != lowering || want[i] == p->duty_ns[i]) {
                continue;
            }
            if (put_u32(p->duty_fd[i], want[i]) != 0) {
                p->write_errors++;
                st = HAL_E_IO;
            } else {
                p->duty_ns[i] = want[i];
            }
        }
    }
    return st;
}

hal_status_t hal_linux_pwm_enable(void *ctx, int on)
{
    hal_linux_pwm_t *p = ctx;
    if (p == NULL || p->duty_fd[0] < 0) {
        return HAL_E_PARAM;
    }
    hal_status_t st = HAL_OK;
    if (!on) {
        /* Gate first: drive is removed in hardware even if sysfs fails. */
        if (p->gate && p->gate->write(p->gate->ctx, HAL_GPIO_MOTOR_ENABLE, 0) != HAL_OK) {
            st = HAL_E_IO;
        }
        p->enabled = 0;
        for (int i = 0; i < 4; i++) {
            if (put_u32(p->duty_fd[i], 0) != 0 || put_u32(p->enable_fd[i], 0) != 0) {
                p->write_errors++;
                st = HAL_E_IO;
            }
            p->duty_ns[i] = 0;
        }
        return st;
    }
    for (int i = 0; i < 4; i++) {
        if (put_u32(p->duty_fd[i], 0) != 0 || put_u32(p->enable_fd[i], 1) != 0) {
            p->write_errors++;
            st = HAL_E_IO;
        }
        p->duty_ns[i] = 0;
    }
    if (st == HAL_OK && p->gate && p->gate->write(p->gate->ctx, HAL_GPIO_MOTOR_ENABLE, 1) != HAL_OK) {
        st = HAL_E_IO;
    }
    if (st != HAL_OK) {
        hal_linux_pwm_enable(p, 0); /* a failed enable ends motors-off */
        return st;
    }
    p->enabled = 1;
    return HAL_OK;
}

void hal_linux_pwm_force_off(const hal_linux_pwm_t *p)
{
    if (p == NULL) {
        return;
    }
    for (int i = 0; i < 4; i++) {
        if (p->duty_fd[i] >= 0 && pwrite(p->duty_fd[i], "0", 1, 0) == 1) (void)ftruncate(p->duty_fd[i], 1);
        if (p->enable_fd[i] >= 0 && pwrite(p->enable_fd[i], "0", 1, 0) == 1) (void)ftruncate(p->enable_fd[i], 1);
    }
}
