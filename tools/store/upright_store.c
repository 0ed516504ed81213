/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-store — the parameter store's block (firmware/app/fw_store.h) on
 * the host: make one for flashing, the Linux board or the QEMU test, and
 * show what a store holds, judged as the firmware judges it at boot.
 *
 *   upright-store image [--params FILE] [--set NAME=VALUE]... [--seq N] [--layout L] -o OUT
 *   upright-store show [--layout file|slot] STORE
 *
 * image   the firmware defaults (fw_config_default), then the parameter
 *         file (fw_paramfile.h; only names of the parameter table: the
 *         block carries table ids, so cal.* or fusion.* names the table does
 *         not hold are refused at their line), then each --set
 *         (a table parameter by name, e.g. ctl.kp=180: its range and the
 *         joint checks of fw_config_check apply), as one block with
 *         sequence number N (default 1) in copy A; copy B erased.
 *         Layouts (slot = STORE_SLOT bytes, the firmware's 4096):
 *           file  slot A then slot B: upright-linux --store's file (default)
 *           mcu   128 KB sector 10 (slot A, then 0xFF) + slot B erased:
 *                 flash at 0x080C0000, e.g. st-flash write OUT 0x080C0000
 *                 (B is erased so the new copy is the newest)
 *           slot  one slot: the block padded with 0xFF
 *         OUT is written atomically (temporary file, fsync, rename); an
 *         existing OUT that is not a regular file is refused.
 * show    loads STORE (file layout: both copies; slot: one copy as A, B
 *         erased) with fw_store_load and prints the verdict, each copy's
 *         state, then the parameters in use as "name = value unit" lines.
 * Exit 0 ok; 2 bad arguments or bad input (named); 1 I/O error; show
 * exits 3 when the store holds no valid copy (FW_STORE_INVALID/EMPTY).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flash_file.h"
#include "fw_app.h"
#include "fw_paramfile.h"
#include "fw_params.h"
#include "fw_store.h"
#include "store_params.h"

#define STORE_SLOT 4096u
#define MCU_SECTOR 0x20000u

static const char *k_usage =
    "usage: upright-store image [--params FILE] [--set NAME=VALUE]... [--seq N] [--layout file|mcu|slot] -o OUT\n"
    "       upright-store show [--layout file|slot] STORE\n";

static int fail(int rc, const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, "upright-store: ");
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    return rc;
}

static const fw_param_info_t *by_name(const char *name, size_t len)
{
    char n[96];
    if (len >= sizeof n) {
        return NULL;
    }
    memcpy(n, name, len);
    n[len] = '\0';
    return fw_param_find_name(n);
}

/* NAME=VALUE into c (range-checked as fw_param_set does). 0 or 2. */
static int apply_set(fw_config_t *c, const char *arg)
{
    const char *eq = strchr(arg, '=');
    if (!eq) {
        return fail(2, "--set %s: want NAME=VALUE%s", arg, "");
    }
    const fw_param_info_t *p = by_name(arg, (size_t)(eq - arg));
    if (!p) {
        return fail(2, "--set %s: unknown parameter%s", arg, "");
    }
    char *end;
    errno = 0;
    float v = strtof(eq + 1, &end);
    if (end == eq + 1 || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        return fail(2, "--set %s: not a finite number%s", arg, "");
    }
    if (!(v >= p->min && v <= p->max)) {
        char r[96];
        snprintf(r, sizeof r, " (range %g..%g %s)", (double)p->min, (double)p->max, p->unit);
        return fail(2, "--set %s: out of range%s", arg, r);
    }
    if (p->type != FW_PARAM_F32 && v != floorf(v)) {
        return fail(2, "--set %s: wants a whole number%s", arg, "");
    }
    if (fw_config_param_set(c, p, v) != FW_PARAM_OK) {
        return fail(2, "--set %s: refused%s", arg, "");
    }
    return 0;
}

static uint8_t g_img[MCU_SECTOR + STORE_SLOT];
static uint8_t g_blk[FW_STORE_MAX_BYTES];

static store_params_t g_sp;

static int cmd_image(int argc, char **argv)
{
    fw_config_t c;
    fw_config_default(&c);
    const char *out = NULL, *layout = "file", *params = NULL;
    for (int k = 2; k + 1 < argc; k++) { /* the file first, whatever the order: --set overrides it */
        if (!strcmp(argv[k], "--params")) {
            if (params) {
                return fail(2, "--params given twice%s%s", "", "");
            }
            params = argv[k + 1];
            char err[FW_PARAMFILE_ERR_MAX + 1200];
            if (store_params_file(&g_sp, params, &c, err, sizeof err) != 0) {
                return fail(2, "%s%s", err, "");
            }
        }
    }
    unsigned long seq = 1;
    for (int k = 2; k < argc; k++) {
        const char *a = argv[k];
        if (k + 1 >= argc && (!strcmp(a, "--set") || !strcmp(a, "--seq") || !strcmp(a, "--layout") ||
                              !strcmp(a, "-o") || !strcmp(a, "--params"))) {
            return fail(2, "%s needs a value%s", a, "");
        }
        if (!strcmp(a, "--set")) {
            int rc = apply_set(&c, argv[++k]);
            if (rc) {
                return rc;
            }
        } else if (!strcmp(a, "--seq")) {
            char *end;
            errno = 0;
            seq = strtoul(argv[++k], &end, 0);
            if (end == argv[k] || *end || errno || seq > 0xFFFFFFFFul || argv[k][0] == '-') {
                return fail(2, "--seq %s: want 0..4294967295%s", argv[k], "");
            }
        } else if (!strcmp(a, "--layout")) {
            layout = argv[++k];
            if (strcmp(layout, "file") && strcmp(layout, "mcu") && strcmp(layout, "slot")) {
                return fail(2, "--layout %s: not one of file, mcu, slot%s", layout, "");
            }
        } else if (!strcmp(a, "--params")) {
            k++; /* read above */
        } else if (!strcmp(a, "-o")) {
            out = argv[++k];
        } else {
            return fail(2, "image: unknown argument %s%s", a, "");
        }
    }
    if (!out) {
        return fail(2, "image: -o OUT is required%s%s", "", "");
    }
    c.fusion.rate_hz = c.rate_hz;
    int chk = fw_config_check(&c);
    if (chk != FW_PARAM_OK) {
        const char *why = fw_param_status_name((unsigned)chk);
        return fail(2, "image: the parameters are refused together (%s)%s", why ? why : "?", "");
    }
    size_t n = fw_store_encode(&c, (uint32_t)seq, g_blk, sizeof g_blk);
    if (n == 0 || n > STORE_SLOT) {
        return fail(2, "image: the block does not fit a slot%s%s", "", "");
    }
    size_t len = !strcmp(layout, "file")  ? 2u * STORE_SLOT
                 : !strcmp(layout, "mcu") ? MCU_SECTOR + STORE_SLOT
                                          : STORE_SLOT;
    memset(g_img, 0xFF, len);
    memcpy(g_img, g_blk, n);
    char err[1200];
    if (host_flash_file_write_atomic(out, g_img, len, err, sizeof err) != 0) {
        return fail(1, "%s%s", err, "");
    }
    printf("upright-store: %s: %zu-byte block, %u parameters, seq %lu, layout %s (%zu bytes)\n", out, n,
           (unsigned)fw_param_count(), seq, layout, len);
    return 0;
}

static host_flash_file_t g_ff;

static int cmd_show(int argc, char **argv)
{
    const char *layout = "file", *path = NULL;
    for (int k = 2; k < argc; k++) {
        if (!strcmp(argv[k], "--layout") && k + 1 < argc) {
            layout = argv[++k];
            if (strcmp(layout, "file") && strcmp(layout, "slot")) {
                return fail(2, "--layout %s: not one of file, slot%s", layout, "");
            }
        } else if (!path && argv[k][0] != '-') {
            path = argv[k];
        } else {
            return fail(2, "show: unexpected argument %s%s", argv[k], "");
        }
    }
    if (!path) {
        return fail(2, "show: STORE is required%s%s", "", "");
    }
    host_flash_t ram;
    const hal_flash_t *fl;
    if (!strcmp(layout, "slot")) {
        FILE *f = fopen(path, "rb");
        if (!f) {
            return fail(1, "%s: %s", path, strerror(errno));
        }
        host_flash_init(&ram, STORE_SLOT);
        size_t got = fread(ram.mem[0], 1, STORE_SLOT, f);
        int extra = fgetc(f) != EOF;
        fclose(f);
        if (got != STORE_SLOT || extra) {
            return fail(2, "%s: not a %s-byte slot", path, "4096");
        }
        fl = &ram.hal;
    } else {
        if (host_flash_file_open(&g_ff, path, STORE_SLOT) != HAL_OK) {
            return fail(2, "%s%s", g_ff.err, "");
        }
        if (!g_ff.existed) {
            return fail(1, "%s: no such file%s", path, "");
        }
        fl = &g_ff.hal;
    }
    fw_config_t c;
    fw_config_default(&c);
    fw_store_status_t st;
    fw_store_result_t r = fw_store_load(fl, &c, &st);
    printf("# %s: %s, copy A %s, copy B %s", path, fw_store_result_name(r), fw_store_copy_name(st.copy[0]),
           fw_store_copy_name(st.copy[1]));
    if (st.source <= 1u) {
        printf(", in use %c seq %u (%u entries)\n", st.source ? 'B' : 'A', (unsigned)st.seq, (unsigned)st.entries);
    } else {
        printf(", in use: the defaults\n");
    }
    printf("upright-params 1\n");
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        float v = fw_config_param_get(&c, p);
        if (p->type != FW_PARAM_F32) {
            printf("%s = %u%s%s\n", p->name, (unsigned)v, *p->unit ? " " : "", p->unit);
        } else {
            char line[FW_PARAMFILE_LINE_MAX + 2];
            if (fw_paramfile_format_line(line, sizeof line, p->name, v, p->unit) > 0) {
                fputs(line, stdout); /* the shortest decimal of the same bits */
            } else {
                printf("%s = %.9g%s%s\n", p->name, (double)v, *p->unit ? " " : "", p->unit);
            }
        }
    }
    return (r == FW_STORE_OK || r == FW_STORE_FALLBACK) ? 0 : 3;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        fputs(k_usage, stdout);
        return 0;
    }
    if (argc >= 2 && !strcmp(argv[1], "image")) {
        return cmd_image(argc, argv);
    }
    if (argc >= 2 && !strcmp(argv[1], "show")) {
        return cmd_show(argc, argv);
    }
    fputs(k_usage, stderr);
    return 2;
}
