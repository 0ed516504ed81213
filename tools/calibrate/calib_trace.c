/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_trace.c — CSV or UPTI binary traces for upright-calibrate
 * (calib_trace.h).
 */
#include "calib_trace.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hal_trace.h"

int calib_trace_open(calib_trace_t *r, const char *path)
{
    memset(r, 0, sizeof *r);
    snprintf(r->path, sizeof r->path, "%s", path);
    char magic[4] = {0};
    if (strcmp(path, "-") != 0) {
        FILE *fp = fopen(path, "rb");
        if (fp == NULL) {
            snprintf(r->err, sizeof r->err, "%s: cannot open", path);
            return -1;
        }
        size_t got = fread(magic, 1, sizeof magic, fp);
        fclose(fp);
        r->is_bin = got == 4 && memcmp(magic, HAL_TRACE_MAGIC_IN, 4) == 0;
    }
    if (r->is_bin) {
        if (trace_bin_open(&r->bin, path) != 0) {
            snprintf(r->err, sizeof r->err, "%s", trace_bin_error(&r->bin));
            return -1;
        }
        if (r->bin.kind != TRACE_BIN_KIND_IN) {
            snprintf(r->err, sizeof r->err, "%s: a result file (UPTO), not an IMU trace", path);
            trace_bin_close(&r->bin);
            return -1;
        }
        r->has_mag = 1;
        return 0;
    }
    if (trace_csv_open(&r->csv, path) != 0) {
        snprintf(r->err, sizeof r->err, "%s", trace_csv_error(&r->csv));
        trace_csv_close(&r->csv);
        return -1;
    }
    r->has_mag = trace_csv_has_mag(&r->csv);
    return 0;
}

void calib_trace_where(const calib_trace_t *r, char *buf, size_t n)
{
    if (r->is_bin) {
        snprintf(buf, n, "%s: record %lu", r->path, r->index);
    } else {
        snprintf(buf, n, "%s", r->csv.path);
        size_t k = strlen(buf);
        snprintf(buf + k, n > k ? n - k : 0, ":%lu", trace_csv_line(&r->csv));
    }
}

int calib_trace_next(calib_trace_t *r)
{
    int rc;
    if (r->is_bin) {
        rc = trace_bin_read_in(&r->bin, &r->s);
        if (rc < 0) {
            snprintf(r->err, sizeof r->err, "%s", trace_bin_error(&r->bin));
            return -1;
        }
        if (rc == 0) {
            return 0;
        }
        if (r->index > 0) {
            r->t_us_acc += (uint32_t)(r->s.t_us - r->t_us_last);
        } else {
            r->t_us_acc = r->s.t_us;
        }
        r->t_us_last = r->s.t_us;
        r->t = 1e-6 * (double)r->t_us_acc;
    } else {
        rc = trace_csv_next(&r->csv);
        if (rc == TRACE_CSV_ERR) {
            snprintf(r->err, sizeof r->err, "%s", trace_csv_error(&r->csv));
            return -1;
        }
        if (rc == TRACE_CSV_EOF) {
            return 0;
        }
        r->s = *trace_csv_sample(&r->csv);
        r->t = r->csv.t_s;
    }
    r->index++;
    char where[400];
    static const char *const gn[3] = {"gyr_x", "gyr_y", "gyr_z"}, *const an[3] = {"acc_x", "acc_y", "acc_z"};
    for (int i = 0; i < 3; i++) {
        const char *bad = !isfinite(r->s.gyr[i]) ? gn[i] : !isfinite(r->s.acc[i]) ? an[i] : NULL;
        if (bad != NULL) {
            calib_trace_where(r, where, sizeof where);
            snprintf(r->err, sizeof r->err,
                     "%s: %s is %s: calibration needs every sample finite "
                     "(cut the trace before or after it)",
                     where, bad, isnan(bad[0] == 'g' ? r->s.gyr[i] : r->s.acc[i]) ? "nan" : "inf");
            return -1;
        }
    }
    if (r->index > 1 && !(r->t > r->t_prev)) {
        calib_trace_where(r, where, sizeof where);
        snprintf(r->err, sizeof r->err, "%s: time %.6f s does not follow %.6f s", where, r->t, r->t_prev);
        return -1;
    }
    r->t_prev = r->t;
    if ((r->s.flags & HAL_IMU_MAG_VALID) &&
        !(isfinite(r->s.mag[0]) && isfinite(r->s.mag[1]) && isfinite(r->s.mag[2]))) {
        r->s.flags &= ~(uint32_t)HAL_IMU_MAG_VALID;
    }
    return 1;
}

int calib_trace_close(calib_trace_t *r)
{
    if (r->is_bin) {
        trace_bin_close(&r->bin);
        return 0;
    }
    if (trace_csv_close(&r->csv) != 0) {
        snprintf(r->err, sizeof r->err, "%s", trace_csv_error(&r->csv));
        return -1;
    }
    return 0;
}
