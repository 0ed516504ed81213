/* SPDX-License-Identifier: Apache-2.0 */
/*
 * flash_file.h — the parameter store as a file (the Linux board and the
 * host tools): hal_flash_t over host_flash_t (flash_ram.h: the same NOR
 * rules), kept in a file of exactly 2 x slot_size bytes, slot A then slot
 * B, the layout of the MCU's two sectors' first slot_size bytes.
 *
 * open()  a missing file is an erased store (created at the first sync);
 *         an existing one must be a regular file (not a symlink, device or
 *         FIFO) of exactly 2 x slot_size bytes, else it is refused
 *         (HAL_E_PARAM, the reason in err): a wrong path never gets
 *         overwritten by a store write.
 * sync()  writes the whole image atomically: a temporary file in the same
 *         directory (mkstemp, mode 0600), fsync, rename over the file,
 *         fsync of the directory. A failure at any point leaves the old
 *         file as it was (HAL_E_IO, the reason in err; the temporary file
 *         is removed).
 * erase / program change the image in memory only: fw_store_write calls
 * sync after programming. No heap.
 */
#ifndef UPRIGHT_HAL_HOST_FLASH_FILE_H
#define UPRIGHT_HAL_HOST_FLASH_FILE_H

#include <stddef.h>

#include "flash_ram.h"

#define HOST_FLASH_FILE_PATH_MAX 1024

typedef struct host_flash_file {
    host_flash_t mem;
    char path[HOST_FLASH_FILE_PATH_MAX];
    char err[HOST_FLASH_FILE_PATH_MAX + 128];
    int existed;     /* the file was there at open */
    hal_flash_t hal; /* ops with ctx = this struct */
} host_flash_file_t;

hal_status_t host_flash_file_open(host_flash_file_t *f, const char *path, uint32_t slot_size);

/* Writes data[0..len) to path atomically as sync() does (also used by the
 * tools for their outputs). 0, or -1 with the reason in err. */
int host_flash_file_write_atomic(const char *path, const void *data, size_t len, char *err, size_t err_len);

#endif
