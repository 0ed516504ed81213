/* SPDX-License-Identifier: Apache-2.0 */
/*
 * vm_compare.c — checks that what upright-canmon decoded from the bus is
 * what the firmware logged (upright-linux --log): for every UPR_Attitude
 * and UPR_Control row of the monitor's CSV there must be a firmware step,
 * in order, whose values agree within half a DBC scaling step (the
 * telemetry rounds to the nearest raw value; values beyond a signal's range
 * are clamped to it).
 *
 * usage: vm_compare CANMON_CSV FIRMWARE_LOG MIN_ROWS
 * Prints per message: rows, matched, max error, mean step gap. Exit 0 when
 * every row matched and each message has at least MIN_ROWS rows.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tlm.h"

#define MAXF    256
#define MAXROWS 200000

static int split(char *line, char **f)
{
    int n = 0;
    f[n++] = line;
    for (char *p = line; *p && n < MAXF; p++) {
        if (*p == ',') {
            *p = '\0';
            f[n++] = p + 1;
        } else if (*p == '\n' || *p == '\r')
            *p = '\0';
    }
    return n;
}

static int col(char **h, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(h[i], name) == 0) return i;
    fprintf(stderr, "vm_compare: no column '%s'\n", name);
    exit(2);
}

typedef struct {
    const char *msg, *sig, *fwcol;
} pair_t;
static const pair_t pairs[] = {
    {"UPR_Attitude", "Pitch", "pitch"},
    {"UPR_Attitude", "Roll", "roll"},
    {"UPR_Attitude", "Yaw", "yaw"},
    {"UPR_Attitude", "PitchRate", "pitch_rate"},
    {"UPR_Control", "CmdLeft", "cmd_l"},
    {"UPR_Control", "CmdRight", "cmd_r"},
    {"UPR_Control", "PitchSetpoint", "pitch_setpoint"},
    {"UPR_Control", "SpeedEst", "speed_est"},
};
#define NP (int)(sizeof pairs / sizeof pairs[0])

static float (*fw)[NP];
static long nfw;

static const tlm_sig_desc_t *find_sig(const char *msg, const char *sig)
{
    size_t n;
    const tlm_msg_desc_t *m = tlm_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        if (strcmp(m[i].name, msg) != 0) continue;
        for (size_t k = 0; k < m[i].n_sigs; k++) {
            const tlm_sig_desc_t *s = tlm_msg_sig(&m[i], k);
            if (strcmp(s->name, sig) == 0) return s;
        }
    }
    fprintf(stderr, "vm_compare: no signal %s.%s in the telemetry table\n", msg, sig);
    exit(2);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s CANMON_CSV FIRMWARE_LOG MIN_ROWS\n", argv[0]);
        return 2;
    }
    long min_rows = atol(argv[3]);
    static char line[65536];
    char *f[MAXF];
    FILE *lf = fopen(argv[2], "r");
    if (!lf || !fgets(line, sizeof line, lf)) {
        perror(argv[2]);
        return 2;
    }
    int nh = split(line, f);
    int fwc[NP];
    for (int p = 0; p < NP; p++) fwc[p] = col(f, nh, pairs[p].fwcol);
    fw = calloc(MAXROWS, sizeof *fw);
    while (nfw < MAXROWS && fgets(line, sizeof line, lf)) {
        int n = split(line, f);
        if (n < nh) continue;
        for (int p = 0; p < NP; p++) fw[nfw][p] = strtof(f[fwc[p]], NULL);
        nfw++;
    }
    fclose(lf);

    FILE *cf = fopen(argv[1], "r");
    if (!cf || !fgets(line, sizeof line, cf)) {
        perror(argv[1]);
        return 2;
    }
    nh = split(line, f);
    int cc[NP], msgcol = col(f, nh, "msg");
    const tlm_sig_desc_t *sd[NP];
    for (int p = 0; p < NP; p++) {
        char name[96];
        snprintf(name, sizeof name, "%s.%s", pairs[p].msg, pairs[p].sig);
        cc[p] = col(f, nh, name);
        sd[p] = find_sig(pairs[p].msg, pairs[p].sig);
    }
    const char *msgs[2] = {"UPR_Attitude", "UPR_Control"};
    long rows[2] = {0}, matched[2] = {0}, j[2] = {0}, gap_sum[2] = {0}, lastj[2] = {-1, -1};
    double maxerr[2] = {0};
    while (fgets(line, sizeof line, cf)) {
        int n = split(line, f);
        if (n < nh) continue;
        for (int m = 0; m < 2; m++) {
            if (strcmp(f[msgcol], msgs[m]) != 0) continue;
            rows[m]++;
            float v[NP];
            for (int p = 0; p < NP; p++) v[p] = strtof(f[cc[p]], NULL);
            long found = -1;
            double err_found = 0;
            for (long k = j[m]; k < nfw && k < j[m] + 2000 && found < 0; k++) {
                int ok = 1;
                double e = 0;
                for (int p = 0; p < NP && ok; p++) {
                    if (strcmp(pairs[p].msg, msgs[m]) != 0) continue;
                    float x = fw[k][p];
                    x = x < sd[p]->min ? sd[p]->min : (x > sd[p]->max ? sd[p]->max : x);
                    double d = fabs((double)x - (double)v[p]);
                    if (d > 0.5 * (double)sd[p]->factor * 1.001 + 1e-6) ok = 0;
                    if (d > e) e = d;
                }
                if (ok) {
                    found = k;
                    err_found = e;
                }
            }
            if (found >= 0) {
                matched[m]++;
                if (lastj[m] >= 0) gap_sum[m] += found - lastj[m];
                lastj[m] = found;
                j[m] = found + 1;
                if (err_found > maxerr[m]) maxerr[m] = err_found;
            }
        }
    }
    fclose(cf);
    int ok = 1;
    printf("firmware_log_rows=%ld\n", nfw);
    for (int m = 0; m < 2; m++) {
        printf("%s: rows=%ld matched=%ld max_abs_err=%.3g mean_step_gap=%.2f\n", msgs[m], rows[m], matched[m],
               maxerr[m], matched[m] > 1 ? (double)gap_sum[m] / (double)(matched[m] - 1) : 0.0);
        if (matched[m] != rows[m] || rows[m] < min_rows) ok = 0;
    }
    printf("compare=%s\n", ok ? "match" : "MISMATCH");
    return ok ? 0 : 1;
}
