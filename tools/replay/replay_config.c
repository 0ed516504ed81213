/* SPDX-License-Identifier: Apache-2.0 */
/*
 * replay_config.c — fusion settings file reader (see replay_config.h).
 */
#include "replay_config.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    T_F32,
    T_BOOL,
    T_U8
};

typedef struct field {
    const char *name;
    size_t off;
    int type;
    int count;
} field_t;

#define F(name, n) \
    { \
#name, offsetof(fusion_settings_t, name), T_F32, n \
    }

static const field_t k_fields[] = {
    F(rate_hz, 1),
    {"use_mag", offsetof(fusion_settings_t, use_mag), T_BOOL, 1},
    {"gyr_hold", offsetof(fusion_settings_t, gyr_hold), T_BOOL, 1},
    F(gyr_noise, 1),
    F(drift_c1, 3),
    F(drift_c2, 3),
    F(drift_tau_s, 3),
    F(drift_noise, 1),
    F(drift_init_sigma, 1),
    F(drift_max, 1),
    F(acc_sigma, 1),
    F(acc_dyn_gain, 1),
    F(acc_res_gain, 1),
    F(acc_reject, 1),
    F(acc_tau_s, 1),
    F(mag_sigma, 1),
    F(mag_norm_tol, 1),
    F(mag_dip_tol, 1),
    F(mag_declination, 1),
    F(rest_gyr_th, 1),
    F(rest_acc_th, 1),
    F(rest_time_s, 1),
    F(rest_bias_sigma, 1),
    {"kf_decimation", offsetof(fusion_settings_t, kf_decimation), T_U8, 1},
    F(init_time_s, 1),
    F(init_timeout_s, 1),
    F(gyr_range, 1),
    F(acc_range, 1),
    F(mag_range, 1),
    F(stuck_time_s, 1),
    F(max_gap_periods, 1),
    F(drift_rate_max, 1),
    F(imu_height, 1),
    F(odo_tol, 1),
};

#define NFIELDS (sizeof k_fields / sizeof k_fields[0])

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r' || s[n - 1] == '\n')) {
        s[--n] = '\0';
    }
    return s;
}

/* One line into BUF (newline dropped): 1, 0 at the end, -1 longer than
 * CAP - 1, -2 holding a NUL byte (fgets would hide what follows it). */
static int read_line(FILE *fp, char *buf, size_t cap)
{
    size_t n = 0;
    int c, nul = 0, any = 0;
    while ((c = getc(fp)) != EOF) {
        any = 1;
        if (c == '\n') break;
        if (c == '\0') nul = 1;
        if (n + 1 < cap) buf[n] = (char)c;
        n++;
    }
    if (!any) return 0;
    buf[n < cap ? n : cap - 1] = '\0';
    return n >= cap ? -1 : nul ? -2 : 1;
}

int replay_config_load(const char *path, fusion_settings_t *s, unsigned *set_mask, char *err, size_t err_len)
{
    FILE *fp = fopen(path, "r");
    *set_mask = 0;
    if (fp == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    char buf[1024];
    unsigned long line = 0;
    int rc = 0;
    int got;
    while ((got = read_line(fp, buf, sizeof buf)) != 0) {
        line++;
        if (got < 0) {
            snprintf(err, err_len, "%s:%lu: %s", path, line,
                     got == -1 ? "line too long" : "NUL byte in the line (not a text file?)");
            rc = -1;
            break;
        }
        char *hash = strchr(buf, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        char *l = trim(buf);
        if (*l == '\0') {
            continue;
        }
        char *eq = strchr(l, '=');
        if (eq == NULL) {
            snprintf(err, err_len, "%s:%lu: expected 'name = value', got '%.60s'", path, line, l);
            rc = -1;
            break;
        }
        *eq = '\0';
        char *name = trim(l);
        char *val = trim(eq + 1);
        const field_t *fd = NULL;
        for (size_t i = 0; i < NFIELDS; i++) {
            if (strcmp(k_fields[i].name, name) == 0) {
                fd = &k_fields[i];
            }
        }
        if (fd == NULL) {
            snprintf(err, err_len, "%s:%lu: unknown setting '%.60s'", path, line, name);
            rc = -1;
            break;
        }
        float v[3];
        int n = 0;
        char *p = val;
        int bad = 0;
        while (*p != '\0') {
            char *end = NULL;
            float x = strtof(p, &end);
            if (end == p || (*end != '\0' && *end != ' ' && *end != '\t') || !isfinite(x)) {
                bad = 1;
                break;
            }
            if (n == 3) {
                n = 4;
                break;
            }
            v[n++] = x;
            p = end;
            while (*p == ' ' || *p == '\t') {
                p++;
            }
        }
        if (bad) {
            snprintf(err, err_len, "%s:%lu: %s: bad value '%.60s' (expected a finite number)", path, line, name, val);
            rc = -1;
            break;
        }
        if (n == 0 || (fd->count == 1 && n != 1) || (fd->count == 3 && n != 1 && n != 3)) {
            snprintf(err, err_len, "%s:%lu: %s takes %s, got %d", path, line, name,
                     fd->count == 1 ? "one value" : "three values (or one for all axes)", n > 3 ? 4 : n);
            rc = -1;
            break;
        }
        unsigned char *base = (unsigned char *)s + fd->off;
        if (fd->type == T_BOOL) {
            if (v[0] != 0.0f && v[0] != 1.0f) {
                snprintf(err, err_len, "%s:%lu: %s must be 0 or 1", path, line, name);
                rc = -1;
                break;
            }
            *base = (unsigned char)(v[0] != 0.0f);
        } else if (fd->type == T_U8) {
            if (!(v[0] >= 0.0f && v[0] <= 255.0f) || v[0] != (float)(int)v[0]) {
                snprintf(err, err_len, "%s:%lu: %s must be an integer 0..255", path, line, name);
                rc = -1;
                break;
            }
            *base = (unsigned char)(int)v[0];
        } else {
            for (int k = 0; k < fd->count; k++) {
                float x = n == 1 ? v[0] : v[k];
                memcpy(base + sizeof(float) * (size_t)k, &x, sizeof x);
            }
        }
        if (strcmp(name, "rate_hz") == 0) {
            *set_mask |= REPLAY_CONFIG_SET_RATE;
        }
    }
    if (rc == 0 && ferror(fp)) {
        snprintf(err, err_len, "%s: read error", path);
        rc = -1;
    }
    fclose(fp);
    return rc;
}

void replay_config_print(const fusion_settings_t *s, void *fpv)
{
    FILE *fp = fpv;
    for (size_t i = 0; i < NFIELDS; i++) {
        const field_t *fd = &k_fields[i];
        const unsigned char *base = (const unsigned char *)s + fd->off;
        if (strcmp(fd->name, "rate_hz") == 0) {
            fputs("# rate_hz: when not set, upright-replay derives it from the timestamps\n# ", fp);
        }
        fprintf(fp, "%s =", fd->name);
        if (fd->type != T_F32) {
            fprintf(fp, " %u", (unsigned)*base);
        } else {
            for (int k = 0; k < fd->count; k++) {
                float x;
                memcpy(&x, base + sizeof(float) * (size_t)k, sizeof x);
                fprintf(fp, " %.9g", (double)x);
            }
        }
        fputc('\n', fp);
    }
}
