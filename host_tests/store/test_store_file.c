/* SPDX-License-Identifier: Apache-2.0 */
/* test_store_file — the parameter store as a file (hal/host/flash_file.h,
 * upright-linux --store): a missing file is an empty store and appears at
 * the first write with both copies (2 x 4096 bytes); writes alternate the
 * copies and survive reopening; nothing but the file is left in the folder
 * (no temporary files); a symlink, a FIFO, a folder and a file of the wrong
 * size are refused at open and never replaced; a write whose folder is gone
 * fails and leaves the copy in use. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../common/tcase.h"
#include "flash_file.h"
#include "fw_app.h"
#include "fw_store.h"

static host_flash_file_t g_ff;
static char g_dir[256];

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL) {
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    }
    if (d) closedir(d);
    return n;
}

static void test_file_round_trip(void)
{
    char path[300];
    snprintf(path, sizeof path, "%s/store.bin", g_dir);
    CHECK_EQ(host_flash_file_open(&g_ff, path, 4096u), HAL_OK);
    CHECK(!g_ff.existed);
    fw_config_t c, d;
    fw_store_status_t st;
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_ff.hal, &d, &st), FW_STORE_EMPTY);
    CHECK_EQ(count_entries(g_dir), 0);
    fw_config_default(&c);
    c.ctl.kp = 951.0f;
    CHECK_EQ(fw_store_write(&g_ff.hal, &c, &st), HAL_OK);
    struct stat sb;
    CHECK(stat(path, &sb) == 0 && sb.st_size == 8192);
    c.ctl.kp = 952.0f;
    CHECK_EQ(fw_store_write(&g_ff.hal, &c, &st), HAL_OK);
    CHECK_EQ(count_entries(g_dir), 1); /* no temporary file left */
    CHECK_EQ(host_flash_file_open(&g_ff, path, 4096u), HAL_OK);
    CHECK(g_ff.existed);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_ff.hal, &d, &st), FW_STORE_OK);
    CHECK(d.ctl.kp == 952.0f && st.source == 1 && st.seq == 2u);
    /* the folder disappears: the write fails, the file's copy stays in use */
    char moved[300];
    snprintf(moved, sizeof moved, "%s.moved", g_dir);
    CHECK(rename(g_dir, moved) == 0);
    c.ctl.kp = 953.0f;
    CHECK_EQ(fw_store_write(&g_ff.hal, &c, &st), HAL_E_IO);
    CHECK(strstr(g_ff.err, "temporary") != NULL);
    CHECK(rename(moved, g_dir) == 0);
    CHECK_EQ(host_flash_file_open(&g_ff, path, 4096u), HAL_OK);
    fw_config_default(&d);
    CHECK_EQ(fw_store_load(&g_ff.hal, &d, &st), FW_STORE_OK);
    CHECK(d.ctl.kp == 952.0f);
    unlink(path);
}

static void test_file_refused(void)
{
    char p[300], q[300];
    struct stat sb;
    /* wrong size: a text file named by mistake */
    snprintf(p, sizeof p, "%s/notes.txt", g_dir);
    FILE *f = fopen(p, "w");
    fputs("not a store\n", f);
    fclose(f);
    CHECK_EQ(host_flash_file_open(&g_ff, p, 4096u), HAL_E_PARAM);
    CHECK(strstr(g_ff.err, "not a parameter store") != NULL);
    char err[2000];
    CHECK(host_flash_file_write_atomic(p, "x", 1, err, sizeof err) == 0); /* a regular file may be replaced */
    /* symlink to a real store: refused, the link stays a link */
    snprintf(q, sizeof q, "%s/link.bin", g_dir);
    CHECK(symlink(p, q) == 0);
    CHECK_EQ(host_flash_file_open(&g_ff, q, 4096u), HAL_E_PARAM);
    CHECK(host_flash_file_write_atomic(q, "x", 1, err, sizeof err) != 0);
    CHECK(lstat(q, &sb) == 0 && S_ISLNK(sb.st_mode));
    /* FIFO and folder */
    snprintf(q, sizeof q, "%s/fifo", g_dir);
    CHECK(mkfifo(q, 0600) == 0);
    CHECK_EQ(host_flash_file_open(&g_ff, q, 4096u), HAL_E_PARAM);
    CHECK(host_flash_file_write_atomic(q, "x", 1, err, sizeof err) != 0);
    CHECK(lstat(q, &sb) == 0 && S_ISFIFO(sb.st_mode));
    CHECK_EQ(host_flash_file_open(&g_ff, g_dir, 4096u), HAL_E_PARAM);
    /* names */
    CHECK_EQ(host_flash_file_open(&g_ff, "", 4096u), HAL_E_PARAM);
    CHECK_EQ(host_flash_file_open(&g_ff, NULL, 4096u), HAL_E_PARAM);
    CHECK(host_flash_file_write_atomic("dir/", "x", 1, err, sizeof err) != 0);
    /* bad slot size */
    snprintf(q, sizeof q, "%s/new.bin", g_dir);
    CHECK_EQ(host_flash_file_open(&g_ff, q, 4094u), HAL_E_PARAM);
}

static const struct tcase k_cases[] = {
    {"file_round_trip", test_file_round_trip},
    {"file_refused", test_file_refused},
};

int main(int argc, char **argv)
{
    snprintf(g_dir, sizeof g_dir, "%s/upright-store-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(g_dir)) {
        perror("mkdtemp");
        return 1;
    }
    int rc = tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    if (system(cmd) != 0) {
        fprintf(stderr, "could not remove %s\n", g_dir);
    }
    return rc;
}
