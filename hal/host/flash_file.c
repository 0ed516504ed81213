/* SPDX-License-Identifier: Apache-2.0 */
/* flash_file.c — the parameter store as a file. See flash_file.h. */
#define _POSIX_C_SOURCE 200809L

#include "flash_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int host_flash_file_write_atomic(const char *path, const void *data, size_t len, char *err, size_t err_len)
{
    char tmp[HOST_FLASH_FILE_PATH_MAX + 16], dir[HOST_FLASH_FILE_PATH_MAX];
    size_t pl = strlen(path);
    if (pl == 0 || pl >= HOST_FLASH_FILE_PATH_MAX || path[pl - 1] == '/') {
        snprintf(err, err_len, "%s: not a file name", path);
        return -1;
    }
    struct stat sb;
    if (lstat(path, &sb) == 0 && !S_ISREG(sb.st_mode)) {
        snprintf(err, err_len, "%s: exists and is not a regular file (symlink, device, FIFO or folder): not replaced",
                 path);
        return -1;
    }
    snprintf(tmp, sizeof tmp, "%s.XXXXXX", path);
    const char *slash = strrchr(path, '/');
    if (slash) {
        size_t dl = (size_t)(slash - path);
        memcpy(dir, path, dl ? dl : 1u);
        dir[dl ? dl : 1u] = '\0';
    } else {
        strcpy(dir, ".");
    }
    int fd = mkstemp(tmp);
    if (fd < 0) {
        snprintf(err, err_len, "%s: cannot create a temporary file beside it: %s", path, strerror(errno));
        return -1;
    }
    int ok = write_all(fd, data, len) == 0 && fsync(fd) == 0;
    int e = errno;
    ok &= close(fd) == 0;
    if (!ok) {
        snprintf(err, err_len, "%s: write failed: %s", tmp, strerror(e));
        unlink(tmp);
        return -1;
    }
    if (rename(tmp, path) != 0) {
        snprintf(err, err_len, "%s: rename failed: %s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    int dfd = open(dir, O_RDONLY | O_DIRECTORY);
    if (dfd < 0 || fsync(dfd) != 0) {
        snprintf(err, err_len, "%s: fsync of the folder failed: %s", dir, strerror(errno));
        if (dfd >= 0) {
            close(dfd);
        }
        return -1; /* renamed, but not known to be durable */
    }
    close(dfd);
    return 0;
}

static hal_status_t ff_erase(void *ctx, uint32_t slot)
{
    host_flash_file_t *f = ctx;
    return f->mem.hal.erase(f->mem.hal.ctx, slot);
}

static hal_status_t ff_program(void *ctx, uint32_t slot, uint32_t off, const void *data, uint32_t len)
{
    host_flash_file_t *f = ctx;
    return f->mem.hal.program(f->mem.hal.ctx, slot, off, data, len);
}

static hal_status_t ff_read(void *ctx, uint32_t slot, uint32_t off, void *buf, uint32_t len)
{
    host_flash_file_t *f = ctx;
    return f->mem.hal.read(f->mem.hal.ctx, slot, off, buf, len);
}

static hal_status_t ff_sync(void *ctx, uint32_t slot)
{
    host_flash_file_t *f = ctx;
    if (slot >= HAL_FLASH_SLOTS) {
        return HAL_E_PARAM;
    }
    static uint8_t img[HAL_FLASH_SLOTS * HOST_FLASH_SLOT_MAX];
    uint32_t n = f->mem.slot_size;
    for (uint32_t s = 0; s < HAL_FLASH_SLOTS; s++) {
        memcpy(img + (size_t)s * n, f->mem.mem[s], n);
    }
    if (host_flash_file_write_atomic(f->path, img, (size_t)HAL_FLASH_SLOTS * n, f->err, sizeof f->err) != 0) {
        return HAL_E_IO;
    }
    f->existed = 1;
    return HAL_OK;
}

/* Reads exactly N bytes of FD into DST: 0, or -1 on an error or early end. */
static int read_all(int fd, uint8_t *dst, size_t n)
{
    size_t got = 0;
    while (got < n) {
        ssize_t r = read(fd, dst + got, n - got);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r <= 0) {
            return -1;
        }
        got += (size_t)r;
    }
    return 0;
}

/* An existing store file (SB its lstat): a regular file of both slots'
 * size, read into the memory copy. */
static hal_status_t load_file(host_flash_file_t *f, const struct stat *sb, uint32_t slot_size)
{
    const char *path = f->path;
    const off_t want = (off_t)HAL_FLASH_SLOTS * slot_size;
    if (!S_ISREG(sb->st_mode)) {
        snprintf(f->err, sizeof f->err, "%s: not a regular file (symlink, device, FIFO or folder)", path);
        return HAL_E_PARAM;
    }
    if (sb->st_size != want) {
        snprintf(f->err, sizeof f->err, "%s: not a parameter store (%lld bytes, a store has %lld)", path,
                 (long long)sb->st_size, (long long)want);
        return HAL_E_PARAM;
    }
    int fd = open(path, O_RDONLY | O_NOFOLLOW);
    if (fd < 0) {
        snprintf(f->err, sizeof f->err, "%s: %s", path, strerror(errno));
        return HAL_E_IO;
    }
    for (uint32_t s = 0; s < HAL_FLASH_SLOTS; s++) {
        if (read_all(fd, f->mem.mem[s], slot_size) != 0) {
            snprintf(f->err, sizeof f->err, "%s: read failed", path);
            close(fd);
            return HAL_E_IO;
        }
    }
    close(fd);
    f->existed = 1;
    return HAL_OK;
}

hal_status_t host_flash_file_open(host_flash_file_t *f, const char *path, uint32_t slot_size)
{
    if (!f) {
        return HAL_E_PARAM;
    }
    memset(f, 0, sizeof *f);
    if (!path || !*path || strlen(path) >= sizeof f->path) {
        snprintf(f->err, sizeof f->err, "store path empty or too long");
        return HAL_E_PARAM;
    }
    if (host_flash_init(&f->mem, slot_size) != HAL_OK) {
        snprintf(f->err, sizeof f->err, "%s: bad slot size %u", path, (unsigned)slot_size);
        return HAL_E_PARAM;
    }
    memcpy(f->path, path, strlen(path) + 1u); /* its length is checked above */
    struct stat sb;
    if (lstat(path, &sb) != 0) {
        if (errno != ENOENT) {
            snprintf(f->err, sizeof f->err, "%s: %s", path, strerror(errno));
            return HAL_E_IO;
        }
    } else {
        hal_status_t st = load_file(f, &sb, slot_size);
        if (st != HAL_OK) {
            return st;
        }
    }
    f->hal.erase = ff_erase;
    f->hal.program = ff_program;
    f->hal.read = ff_read;
    f->hal.sync = ff_sync;
    f->hal.slot_size = slot_size;
    f->hal.ctx = f;
    return HAL_OK;
}
