/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-calibrate — fits the gyro drift model (paper eq. 17) and the IMU
 * calibration from recorded traces, and writes them as a parameter file.
 *
 *   upright-calibrate drift TRACE [options]   a still recording, minutes to an hour
 *   upright-calibrate imu TRACE [options]     a static recording in >= 6 orientations
 *
 * TRACE: the replay CSV format (plain, .gz or '-'; hal/host/trace_csv.h) or
 * an "UPTI" binary trace (upright-trace2bin), recognised by its magic.
 *
 * drift: stdout, one line per axis: "x|y|z C1 C2 T sC1 sC2 sT" (rad/s,
 *   rad/s, s; 1-sigma), the model to use (calib_drift.h: the fit, or the
 *   constant model when the settling is not identified). stderr: the
 *   report (fit per axis, residuals, the Allan deviation with angle random
 *   walk and bias instability). -o FILE: fusion.drift_c1/c2/tau_s_x/y/z.
 * imu: stdout, the cal.* parameter lines; stderr: the quality report
 *   (calib_imu.h); -o FILE: the parameter file.
 * Exit status: 0 done; 2 bad input or options ("FILE:LINE: what"); 3 the
 * recording is refused for calibration (the reason on stderr: too short,
 * moving, too few orientations, too little magnetometer coverage); 1 a
 * write error. Output files are written as FILE.tmp and renamed.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "calib_allan.h"
#include "calib_drift.h"
#include "calib_imu.h"
#include "calib_mat3.h"
#include "calib_trace.h"
#include "fusion_cal.h"
#include "fw_paramfile.h"
#include "fw_params.h"
#include "paramload.h"

#define EXIT_WRITE   1
#define EXIT_INPUT   2
#define EXIT_REFUSED 3
#define PI           3.14159265358979323846
#define EARTH_RATE   7.2921150e-5

typedef struct opts {
    int mode; /* 0 drift, 1 imu */
    const char *trace, *out, *plot, *params;
    double block_s;
    int still_only;
    int have_lat;
    double latitude;
    int quiet;
    double gravity;
    double static_s;
    int min_orient;
    int no_mag;
} opts_t;

static char g_cmdline[512];

static void usage(FILE *fp)
{
    fputs("usage: upright-calibrate drift TRACE [-o PARAMS] [--block S] [--still-only] [--latitude DEG]\n"
          "                                [--params FILE] [--plot DIR] [--quiet]\n"
          "       upright-calibrate imu TRACE [-o PARAMS] [--gravity G] [--static-time S]\n"
          "                                [--min-orientations N] [--no-mag] [--plot DIR] [--quiet]\n"
          "TRACE: replay CSV (plain, .gz, '-') or UPTI binary (upright-trace2bin).\n"
          "drift: fits eq. 17, eps(t) = C1 (1 - exp(-t/T)) + C2, per gyro axis to the --block S\n"
          "  means (default 1 s) of a still recording by Levenberg-Marquardt; prints per axis\n"
          "  'x|y|z C1 C2 T sC1 sC2 sT' [rad/s, rad/s, s; 1-sigma] and, on stderr, the fit report\n"
          "  and the Allan deviation (angle random walk, bias instability).\n"
          "  --still-only  use the still blocks of a recording that also moves (else: refused)\n"
          "  --latitude    subtract the earth rate (needs magnetometer columns for North);\n"
          "                without it C2 includes its projection (|.| <= 7.3e-5 rad/s)\n"
          "  --params FILE apply its cal.* calibration to every sample first (fusion_cal.h)\n"
          "imu: gyro bias, accelerometer offset and matrix (scale; misalignment with >= 9\n"
          "  orientations), magnetometer hard and soft iron, from >= 6 static orientations\n"
          "  found automatically (--static-time S still at least, default 2 s).\n"
          "  --gravity G  local gravity [m/s^2] (default 9.80665) --no-mag: skip the magnetometer\n"
          "-o PARAMS writes the parameter file (fw_paramfile.h); --plot DIR writes CSVs and PNGs.\n"
          "exit: 0 ok, 2 bad input/options, 3 recording refused (reason on stderr), 1 write error\n",
          fp);
}

static int num_arg(const char *name, const char *v, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || *end != '\0' || !isfinite(x) || x < lo || x > hi) {
        fprintf(stderr, "upright-calibrate: %s: bad value '%s' (%g .. %g)\n", name, v, lo, hi);
        return -1;
    }
    *out = x;
    return 0;
}

static int parse(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->block_s = 1.0;
    o->gravity = 9.80665;
    o->static_s = 2.0;
    o->min_orient = 6;
    if (argc < 2) {
        usage(stderr);
        return -1;
    }
    if (strcmp(argv[1], "drift") == 0) {
        o->mode = 0;
    } else if (strcmp(argv[1], "imu") == 0) {
        o->mode = 1;
    } else {
        fprintf(stderr, "upright-calibrate: unknown command '%s' (drift, imu; --help)\n", argv[1]);
        return -1;
    }
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        double x;
        if (strcmp(a, "--still-only") == 0 && o->mode == 0) {
            o->still_only = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--no-mag") == 0 && o->mode == 1) {
            o->no_mag = 1;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--plot") == 0 || strcmp(a, "--block") == 0 ||
                   strcmp(a, "--latitude") == 0 || strcmp(a, "--params") == 0 || strcmp(a, "--gravity") == 0 ||
                   strcmp(a, "--static-time") == 0 || strcmp(a, "--min-orientations") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "upright-calibrate: %s needs a value\n", a);
                return -1;
            }
            const char *v = argv[++i];
            int drift_only = !strcmp(a, "--block") || !strcmp(a, "--latitude") || !strcmp(a, "--params");
            int imu_only = !strcmp(a, "--gravity") || !strcmp(a, "--static-time") || !strcmp(a, "--min-orientations");
            if ((drift_only && o->mode != 0) || (imu_only && o->mode != 1)) {
                fprintf(stderr, "upright-calibrate: %s is not an option of '%s'\n", a, argv[1]);
                return -1;
            }
            if (!strcmp(a, "-o")) {
                o->out = v;
            } else if (!strcmp(a, "--plot")) {
                o->plot = v;
            } else if (!strcmp(a, "--params")) {
                o->params = v;
            } else if (!strcmp(a, "--block")) {
                if (num_arg(a, v, 0.05, 60.0, &o->block_s)) return -1;
            } else if (!strcmp(a, "--latitude")) {
                if (num_arg(a, v, -90.0, 90.0, &o->latitude)) return -1;
                o->have_lat = 1;
            } else if (!strcmp(a, "--gravity")) {
                if (num_arg(a, v, 9.7, 9.9, &o->gravity)) return -1;
            } else if (!strcmp(a, "--static-time")) {
                if (num_arg(a, v, 0.5, 60.0, &o->static_s)) return -1;
            } else {
                if (num_arg(a, v, 6.0, 100.0, &x)) return -1;
                o->min_orient = (int)x;
            }
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "upright-calibrate: unknown option '%s' for '%s' (--help)\n", a, argv[1]);
            return -1;
        } else if (o->trace == NULL) {
            o->trace = a;
        } else {
            fprintf(stderr, "upright-calibrate: more than one TRACE ('%s', '%s')\n", o->trace, a);
            return -1;
        }
    }
    if (o->trace == NULL) {
        fprintf(stderr, "upright-calibrate: no TRACE given\n");
        return -1;
    }
    struct stat st_in, st_out;
    if (o->out != NULL && stat(o->trace, &st_in) == 0 && stat(o->out, &st_out) == 0 && st_in.st_dev == st_out.st_dev &&
        st_in.st_ino == st_out.st_ino) {
        fprintf(stderr, "upright-calibrate: -o %s is the trace itself: refusing to overwrite it\n", o->out);
        return -1;
    }
    if (o->plot != NULL && mkdir(o->plot, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "upright-calibrate: --plot %s: cannot create the folder: %s\n", o->plot, strerror(errno));
        return -1;
    }
    size_t k = 0;
    for (int i = 1; i < argc && k + 2 < sizeof g_cmdline; i++) {
        k += (size_t)snprintf(g_cmdline + k, sizeof g_cmdline - k, "%s%s", i > 1 ? " " : "", argv[i]);
    }
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- parameter file output -------------------------------------------- */

typedef struct pfile {
    FILE *fp;
    char tmp[1100];
    const char *path;
    int bad;
} pfile_t;

/* Writes text as '#' comment lines the parser takes back: at most 100
 * characters each (wrapped at spaces), control bytes as '?'. */
static void put_comment(FILE *fp, const char *text)
{
    const char *s = text;
    while (*s != '\0') {
        size_t n = 0, brk = 0;
        while (s[n] != '\0' && s[n] != '\n' && n < 100) {
            if (s[n] == ' ') {
                brk = n;
            }
            n++;
        }
        if (s[n] != '\0' && s[n] != '\n' && brk > 20) {
            n = brk; /* wrap at the last space */
        }
        fputs("# ", fp);
        for (size_t i = 0; i < n; i++) {
            unsigned char c = (unsigned char)s[i];
            fputc(c < 0x20 || c == 0x7F ? '?' : c, fp);
        }
        fputc('\n', fp);
        s += n;
        while (*s == ' ' || *s == '\n') {
            s++;
        }
    }
}

static int pfile_open(pfile_t *p, const char *path, const char *comment)
{
    memset(p, 0, sizeof p[0]);
    p->path = path;
    snprintf(p->tmp, sizeof p->tmp, "%s.tmp", path);
    p->fp = fopen(p->tmp, "w");
    if (p->fp == NULL) {
        fprintf(stderr, "upright-calibrate: %s: cannot create: %s\n", p->tmp, strerror(errno));
        return -1;
    }
    char date[32] = "";
    time_t now = time(NULL);
    const char *sde = getenv("SOURCE_DATE_EPOCH"); /* reproducible files */
    if (sde != NULL) {
        now = (time_t)strtoll(sde, NULL, 10);
    }
    struct tm tmv;
    if (gmtime_r(&now, &tmv) != NULL) {
        strftime(date, sizeof date, "%Y-%m-%d", &tmv);
    }
    char first[700];
    snprintf(first, sizeof first, "written by upright-calibrate %s %s", g_cmdline, date);
    put_comment(p->fp, first);
    put_comment(p->fp, comment);
    char h[32];
    fw_paramfile_format_header(h, sizeof h);
    fputs(h, p->fp);
    return 0;
}

static void pfile_put(pfile_t *p, const char *name, double v)
{
    char line[200];
    const char *unit = paramload_unit(name);
    if (unit == NULL || fw_paramfile_format_line(line, sizeof line, name, (float)v, unit) < 0) {
        fprintf(stderr, "upright-calibrate: cannot write %s = %g\n", name, v);
        p->bad = 1;
        return;
    }
    fputs(line, p->fp);
}

static int pfile_close(pfile_t *p)
{
    int bad = p->bad || ferror(p->fp) != 0;
    bad |= fclose(p->fp) != 0;
    if (!bad && rename(p->tmp, p->path) != 0) {
        bad = 1;
    }
    if (bad) {
        fprintf(stderr, "upright-calibrate: %s: write failed\n", p->path);
        unlink(p->tmp);
        return -1;
    }
    return 0;
}

static int run_python_plot(const char *dir, const char *what)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s/plot_calibrate.py' %s '%s'", UPRIGHT_CALIBRATE_SRC_DIR, what, dir);
    if (system(cmd) != 0) {
        fprintf(stderr, "upright-calibrate: plotting failed: %s\n", cmd);
        return -1;
    }
    return 0;
}

/* ---- drift ------------------------------------------------------------- */

typedef struct block {
    double t_first, t_last;
    long n, first_idx;
    double g0[3], gs[3], gq[3]; /* gyro: first value, sum and sum of squares of (x - first) */
    double as[3], ah[2][3];
    long ahn[2];
    double ms[3], mh[2][3];
    long mn, mhn[2];
    int state; /* 0 still, or a BLK_* reason */
} block_t;

enum {
    BLK_STILL = 0,
    BLK_PARTIAL,
    BLK_GYRO,
    BLK_ACC,
    BLK_MAG,
    BLK_POSE,
    BLK_STEP,
    BLK_EDGE,
    BLK_N
};
static const char *const k_blk_why[BLK_N] = {"still",
                                             "partial or empty (a gap, the end)",
                                             "gyro noise above the still level",
                                             "accelerometer direction changes",
                                             "magnetometer direction changes",
                                             "attitude differs from the recording's",
                                             "mean rate off its neighbours' (a slow turn)",
                                             "next to motion"};

static double angle_deg(const double a[3], const double b[3])
{
    double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    if (!(na > 0.0 && nb > 0.0)) {
        return 0.0;
    }
    double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
    return acos(fmax(-1.0, fmin(1.0, c))) * 180.0 / PI;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, size_t n)
{
    if (n == 0) {
        return 0.0;
    }
    qsort(v, n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static calib_trace_t g_rd;

static int load_cal(const opts_t *o, fusion_cal_t *cal, int *have)
{
    fusion_cal_default(cal);
    *have = 0;
    if (o->params == NULL) {
        return 0;
    }
    static fusion_settings_t ignored;
    static fw_config_t ignored_fw;
    fusion_settings_default(&ignored);
    fw_config_default(&ignored_fw);
    paramload_t pl = {&ignored, cal, &ignored_fw, NULL, 0, 0};
    char err[600];
    if (paramload_file(&pl, o->params, err, sizeof err) != 0) {
        fprintf(stderr, "upright-calibrate: %s\n", err);
        return -1;
    }
    if (fusion_cal_check(cal) != FUSION_OK) {
        fprintf(stderr, "upright-calibrate: %s: the calibration is out of range (fusion_cal.h)\n", o->params);
        return -1;
    }
    *have = (pl.set & PARAMLOAD_SET_CAL) != 0;
    return 0;
}

#define FINISH(code) \
    do { \
        status = (code); \
        goto out; \
    } while (0)

static int run_drift(const opts_t *o)
{
    double t_start = now_s();
    float *gyr = NULL;
    block_t *blk = NULL;
    double *dts = NULL, *tmp = NULL;
    calib_block_t *cb = NULL;
    int status = 0;
    fusion_cal_t cal;
    int have_cal;
    if (load_cal(o, &cal, &have_cal) != 0) {
        return EXIT_INPUT;
    }
    calib_trace_t *rd = &g_rd;
    if (calib_trace_open(rd, o->trace) != 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        return EXIT_INPUT;
    }
    size_t cap_s = 1u << 16, cap_b = 256, nb = 0;
    gyr = malloc(cap_s * 3 * sizeof *gyr);
    blk = calloc(cap_b, sizeof *blk);
    dts = malloc(1024 * sizeof *dts);
    if (gyr == NULL || blk == NULL || dts == NULL) {
        fprintf(stderr, "upright-calibrate: out of memory\n");
        calib_trace_close(rd);
        FINISH(EXIT_WRITE);
    }
    size_t ns = 0, ndt = 0;
    double t0 = 0.0, t_prev = 0.0;
    int rc;
    while ((rc = calib_trace_next(rd)) == 1) {
        fusion_sample_t x;
        x.t_us = rd->s.t_us;
        memcpy(x.gyr, rd->s.gyr, sizeof x.gyr);
        memcpy(x.acc, rd->s.acc, sizeof x.acc);
        memcpy(x.mag, rd->s.mag, sizeof x.mag);
        x.mag_valid = (rd->s.flags & HAL_IMU_MAG_VALID) != 0;
        if (have_cal) {
            fusion_cal_apply(&cal, &x);
        }
        double t = rd->t;
        if (ns == 0) {
            t0 = t;
        } else if (ndt < 1024) {
            dts[ndt++] = t - t_prev;
        }
        t_prev = t;
        if (ns == cap_s) {
            cap_s *= 2;
            float *g2 = realloc(gyr, cap_s * 3 * sizeof *gyr);
            if (g2 == NULL) {
                fprintf(stderr, "upright-calibrate: out of memory\n");
                calib_trace_close(rd);
                FINISH(EXIT_WRITE);
            }
            gyr = g2;
        }
        memcpy(gyr + 3 * ns, x.gyr, sizeof x.gyr);
        size_t j = (size_t)floor((t - t0) / o->block_s);
        if (j > 10000000u) {
            fprintf(stderr, "upright-calibrate: %s: more than 10^7 blocks\n", o->trace);
            calib_trace_close(rd);
            FINISH(EXIT_INPUT);
        }
        while (j >= cap_b) {
            block_t *b2 = realloc(blk, 2 * cap_b * sizeof *blk);
            if (b2 == NULL) {
                fprintf(stderr, "upright-calibrate: out of memory\n");
                calib_trace_close(rd);
                FINISH(EXIT_WRITE);
            }
            memset(b2 + cap_b, 0, cap_b * sizeof *blk);
            blk = b2;
            cap_b *= 2;
        }
        if (j + 1 > nb) {
            nb = j + 1;
        }
        block_t *b = &blk[j];
        if (b->n == 0) {
            b->t_first = t;
            b->first_idx = (long)ns;
            for (int k = 0; k < 3; k++) {
                b->g0[k] = (double)x.gyr[k];
            }
        }
        b->t_last = t;
        b->n++;
        int half = (t - t0) - (double)j * o->block_s >= 0.5 * o->block_s;
        for (int k = 0; k < 3; k++) {
            double d = (double)x.gyr[k] - b->g0[k];
            b->gs[k] += d;
            b->gq[k] += d * d;
            b->as[k] += (double)x.acc[k];
            b->ah[half][k] += (double)x.acc[k];
        }
        b->ahn[half]++;
        if (x.mag_valid) {
            for (int k = 0; k < 3; k++) {
                b->ms[k] += (double)x.mag[k];
                b->mh[half][k] += (double)x.mag[k];
            }
            b->mn++;
            b->mhn[half]++;
        }
        ns++;
    }
    double t_read = now_s();
    if (rc < 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        calib_trace_close(rd);
        FINISH(EXIT_INPUT);
    }
    int has_mag = rd->has_mag;
    if (calib_trace_close(rd) != 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        FINISH(EXIT_INPUT);
    }
    if (ns < 16 || ndt == 0) {
        fprintf(stderr, "upright-calibrate: refused: too short: %zu samples\n", ns);
        FINISH(EXIT_REFUSED);
    }
    double dt = median(dts, ndt);
    double duration = t_prev - t0 + dt;

    /* still or moving, per block */
    tmp = malloc(nb * sizeof *tmp);
    if (tmp == NULL) {
        fprintf(stderr, "upright-calibrate: out of memory\n");
        FINISH(EXIT_WRITE);
    }
    double med_sd[3] = {0, 0, 0};
    long expect = (long)llround(o->block_s / dt);
    for (int k = 0; k < 3; k++) {
        size_t m = 0;
        for (size_t j = 0; j < nb; j++) {
            if (blk[j].n >= expect / 2 && blk[j].n >= 2) {
                double mu = blk[j].gs[k] / (double)blk[j].n;
                tmp[m++] = sqrt(fmax(0.0, blk[j].gq[k] / (double)blk[j].n - mu * mu));
            }
        }
        med_sd[k] = median(tmp, m);
    }
    for (int k = 0; k < 3; k++) {
        if (med_sd[k] == 0.0) {
            fprintf(stderr,
                    "upright-calibrate: refused: stuck: gyro axis %c repeats one value within the blocks "
                    "(a dead or saturated sensor?)\n",
                    'x' + k);
            FINISH(EXIT_REFUSED);
        }
    }
    long count[BLK_N] = {0};
    for (size_t j = 0; j < nb; j++) {
        block_t *b = &blk[j];
        b->state = BLK_STILL;
        if (b->n < expect / 2 || b->n < 2) {
            b->state = BLK_PARTIAL;
        } else {
            for (int k = 0; k < 3; k++) {
                double mu = b->gs[k] / (double)b->n;
                double sd = sqrt(fmax(0.0, b->gq[k] / (double)b->n - mu * mu));
                if (sd > 3.0 * med_sd[k] + 1e-3) {
                    b->state = BLK_GYRO;
                }
            }
            if (b->state == BLK_STILL && b->ahn[0] >= 4 && b->ahn[1] >= 4) {
                double h0[3], h1[3];
                for (int k = 0; k < 3; k++) {
                    h0[k] = b->ah[0][k] / (double)b->ahn[0];
                    h1[k] = b->ah[1][k] / (double)b->ahn[1];
                }
                if (angle_deg(h0, h1) > 0.5) {
                    b->state = BLK_ACC;
                }
            }
            if (b->state == BLK_STILL && b->mhn[0] >= 4 && b->mhn[1] >= 4) {
                double h0[3], h1[3];
                for (int k = 0; k < 3; k++) {
                    h0[k] = b->mh[0][k] / (double)b->mhn[0];
                    h1[k] = b->mh[1][k] / (double)b->mhn[1];
                }
                if (angle_deg(h0, h1) > 1.0) {
                    b->state = BLK_MAG;
                }
            }
        }
    }
    /* a slow turn: the block's mean rate far from its still neighbours' (+-10 blocks) */
    {
        double sd_mean[3];
        for (int k = 0; k < 3; k++) {
            sd_mean[k] = med_sd[k] / sqrt((double)(expect > 0 ? expect : 1));
        }
        for (size_t j = 0; j < nb; j++) {
            if (blk[j].state != BLK_STILL) {
                continue;
            }
            for (int k = 0; k < 3; k++) {
                size_t m = 0;
                for (size_t i = j >= 10 ? j - 10 : 0; i < nb && i <= j + 10; i++) {
                    if (i != j && blk[i].state == BLK_STILL) {
                        tmp[m++] = blk[i].g0[k] + blk[i].gs[k] / (double)blk[i].n;
                    }
                }
                double mine = blk[j].g0[k] + blk[j].gs[k] / (double)blk[j].n;
                if (m >= 3 && fabs(mine - median(tmp, m)) > 6.0 * sd_mean[k] + 5e-4) {
                    blk[j].state = BLK_STEP;
                }
            }
        }
    }
    if (o->still_only) { /* motion starts or ends within the neighbour of a moving block */
        for (size_t j = 0; j < nb; j++) {
            int near = (j > 0 && blk[j - 1].state > BLK_PARTIAL && blk[j - 1].state != BLK_EDGE) ||
                       (j + 1 < nb && blk[j + 1].state > BLK_PARTIAL && blk[j + 1].state != BLK_EDGE);
            if (blk[j].state == BLK_STILL && near) {
                blk[j].state = BLK_EDGE;
            }
        }
    }
    if (!o->still_only) { /* one attitude for the whole recording */
        double ref[3];
        for (int k = 0; k < 3; k++) {
            size_t m = 0;
            for (size_t j = 0; j < nb; j++) {
                if (blk[j].state == BLK_STILL) {
                    tmp[m++] = blk[j].as[k] / (double)blk[j].n;
                }
            }
            ref[k] = median(tmp, m);
        }
        for (size_t j = 0; j < nb; j++) {
            double a[3] = {blk[j].as[0] / (double)blk[j].n, blk[j].as[1] / (double)blk[j].n,
                           blk[j].as[2] / (double)blk[j].n};
            if (blk[j].state == BLK_STILL && angle_deg(a, ref) > 2.0) {
                blk[j].state = BLK_POSE;
            }
        }
    }
    long first_moving = -1;
    size_t nstill = 0;
    for (size_t j = 0; j < nb; j++) {
        count[blk[j].state]++;
        nstill += blk[j].state == BLK_STILL;
        if (blk[j].state > BLK_PARTIAL && first_moving < 0) {
            first_moving = (long)j;
        }
    }
    free(tmp);
    tmp = NULL;
    if (!o->quiet) {
        fprintf(stderr, "upright-calibrate drift: %s: %zu samples, %.1f s at %.4g Hz; %zu blocks of %g s: %zu still",
                o->trace, ns, duration, 1.0 / dt, nb, o->block_s, nstill);
        for (int r = 1; r < BLK_N; r++) {
            if (count[r]) {
                fprintf(stderr, ", %ld %s", count[r], k_blk_why[r]);
            }
        }
        fputc('\n', stderr);
        if (have_cal) {
            fprintf(stderr, "calibration of %s applied to every sample first\n", o->params);
        }
    }
    if (!o->still_only && first_moving >= 0) {
        long nmov = (long)nb - (long)nstill - count[BLK_PARTIAL];
        fprintf(stderr,
                "upright-calibrate: refused: moving: %ld of %zu blocks are not still (first at t = %.1f s: %s); "
                "a drift fit needs a still recording (--still-only fits the still blocks)\n",
                nmov, nb, blk[first_moving].t_first, k_blk_why[blk[first_moving].state]);
        FINISH(EXIT_REFUSED);
    }
    if ((double)nstill * o->block_s < 20.0) {
        fprintf(stderr, "upright-calibrate: refused: %s: %.1f s of still data; the drift fit needs at least 20 s\n",
                nstill == 0 && count[BLK_PARTIAL] < (long)nb ? "moving" : "too short", (double)nstill * o->block_s);
        FINISH(EXIT_REFUSED);
    }

    /* the earth rate */
    double w_b[3] = {0, 0, 0};
    if (o->have_lat) {
        double a[3] = {0, 0, 0}, m[3] = {0, 0, 0};
        long nm = 0;
        for (size_t j = 0; j < nb; j++) {
            if (blk[j].state != BLK_STILL) {
                continue;
            }
            for (int k = 0; k < 3; k++) {
                a[k] += blk[j].as[k];
                m[k] += blk[j].ms[k];
            }
            nm += blk[j].mn;
        }
        if (!has_mag || nm == 0) {
            fprintf(stderr, "upright-calibrate: --latitude needs magnetometer readings (to find North)\n");
            FINISH(EXIT_INPUT);
        }
        double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        double u[3] = {a[0] / na, a[1] / na, a[2] / na}, mu = m[0] * u[0] + m[1] * u[1] + m[2] * u[2];
        double nh[3] = {m[0] - mu * u[0], m[1] - mu * u[1], m[2] - mu * u[2]};
        double nn = sqrt(nh[0] * nh[0] + nh[1] * nh[1] + nh[2] * nh[2]);
        double lat = o->latitude * PI / 180.0;
        for (int k = 0; k < 3; k++) {
            w_b[k] = EARTH_RATE * (cos(lat) * nh[k] / nn + sin(lat) * u[k]);
        }
        if (!o->quiet) {
            fprintf(stderr,
                    "earth rate: subtracted for latitude %.4g deg (magnetic North): "
                    "body axes %.3e %.3e %.3e rad/s\n",
                    o->latitude, w_b[0], w_b[1], w_b[2]);
        }
    } else if (!o->quiet) {
        fprintf(stderr, "earth rate: included in C2 (its projection on an axis is <= 7.29e-5 rad/s; "
                        "--latitude subtracts it)\n");
    }

    /* fit per axis */
    double t_fit0 = now_s();
    cb = malloc(nstill * sizeof *cb);
    if (cb == NULL) {
        fprintf(stderr, "upright-calibrate: out of memory\n");
        FINISH(EXIT_WRITE);
    }
    calib_drift_fit_t fit[3];
    calib_drift_opts_t dop;
    calib_drift_opts_default(&dop, duration);
    for (int k = 0; k < 3; k++) {
        size_t m = 0;
        for (size_t j = 0; j < nb; j++) {
            if (blk[j].state != BLK_STILL) {
                continue;
            }
            cb[m].a = blk[j].t_first - dt;
            cb[m].b = blk[j].t_last;
            cb[m].y = blk[j].g0[k] + blk[j].gs[k] / (double)blk[j].n - w_b[k];
            cb[m].n = (double)blk[j].n;
            m++;
        }
        char err[300];
        if (calib_drift_fit(cb, m, &dop, &fit[k], err, sizeof err) != 0) {
            fprintf(stderr, "upright-calibrate: axis %c: %s\n", 'x' + k, err);
            FINISH(EXIT_INPUT);
        }
    }
    double t_fit1 = now_s();

    /* Allan deviation over the longest run of consecutive still blocks */
    size_t best0 = 0, best1 = 0, run0 = 0;
    for (size_t j = 0; j <= nb; j++) {
        if (j == nb || blk[j].state != BLK_STILL) {
            if (j > run0 && j - run0 > best1 - best0) {
                best0 = run0;
                best1 = j;
            }
            run0 = j + 1;
        }
    }
    /* of the gyro as recorded, and of its residual after the drift model
     * written (the noise a datasheet describes: after the warm-up) */
    static calib_allan_t al[3], alr[3];
    int have_allan = 0;
    if (best1 > best0) {
        size_t i0 = (size_t)blk[best0].first_idx, i1 = (size_t)(blk[best1 - 1].first_idx + blk[best1 - 1].n);
        float *res = malloc((i1 - i0) * 3 * sizeof *res);
        have_allan = res != NULL;
        double ta = blk[best0].t_first;
        for (size_t i = i0; i < i1 && res != NULL; i++) {
            double t = ta + (double)(i - i0) * dt;
            for (int k = 0; k < 3; k++) {
                double eps = calib_drift_block_model(fit[k].use_c1, fit[k].use_c2, fit[k].use_tau, t - dt, t) + w_b[k];
                res[3 * (i - i0) + (size_t)k] = (float)((double)gyr[3 * i + (size_t)k] - eps);
            }
        }
        for (int k = 0; k < 3 && have_allan; k++) {
            have_allan &= calib_allan(gyr + 3 * i0 + k, i1 - i0, 3, dt, &al[k]) == 0;
            have_allan &= calib_allan(res + k, i1 - i0, 3, dt, &alr[k]) == 0;
        }
        free(res);
    }
    double t_allan = now_s();

    /* stdout: the model per axis */
    for (int k = 0; k < 3; k++) {
        const calib_drift_fit_t *f = &fit[k];
        printf("%c %.6e %.6e %.6e %.6e %.6e %.6e\n", 'x' + k, f->use_c1, f->use_c2, f->use_tau, f->use_s_c1,
               f->use_s_c2, f->use_s_tau);
    }
    fflush(stdout);
    if (!o->quiet) {
        fprintf(stderr, "eq. 17 fit of the %zu still %g s means (Levenberg-Marquardt on C1, C2, ln T):\n", nstill,
                o->block_s);
        fprintf(stderr, "axis %13s %10s %13s %10s %11s %10s %10s %6s %s\n", "C1 [rad/s]", "+-", "C2 [rad/s]", "+-",
                "T [s]", "+-", "rms", "r1", "");
        for (int k = 0; k < 3; k++) {
            const calib_drift_fit_t *f = &fit[k];
            fprintf(stderr, "%c    %13.6e %10.3e %13.6e %10.3e %11.5g %10.3g %10.3e %6.3f %s\n", 'x' + k, f->c1,
                    f->s_c1, f->c2, f->s_c2, f->tau, f->s_tau, f->rms, f->ar1,
                    f->identified ? "settling identified" : "constant model written: see below");
        }
        for (int k = 0; k < 3; k++) {
            if (!fit[k].identified) {
                fprintf(stderr,
                        "  %c: %s; written C1 = 0, C2 = mean %.6e +- %.2e rad/s, T = %g s (the fusion default)\n",
                        'x' + k, fit[k].why, fit[k].use_c2, fit[k].use_s_c2, fit[k].use_tau);
            }
        }
        if (have_allan) {
            fprintf(stderr, "Allan deviation (overlapping, octave tau) over %.1f s of still data [rad/s]:\n",
                    (double)(blk[best1 - 1].t_last - blk[best0].t_first));
            fprintf(stderr, "%12s %12s %12s %12s   after the drift model: %10s %12s %12s\n", "tau [s]", "x", "y", "z",
                    "x", "y", "z");
            for (int i = 0; i < al[0].n; i++) {
                fprintf(stderr, "%12.5g %12.4e %12.4e %12.4e   %33.4e %12.4e %12.4e\n", al[0].tau[i], al[0].adev[i],
                        al[1].adev[i], al[2].adev[i], alr[0].adev[i], alr[1].adev[i], alr[2].adev[i]);
            }
            for (int v = 0; v < 2; v++) {
                const calib_allan_t *A = v ? alr : al;
                fprintf(stderr,
                        "%s:\n  angle random walk [rad/s/sqrt(Hz)]: %.4e %.4e %.4e "
                        "(deg/sqrt(h): %.4g %.4g %.4g)%s\n",
                        v ? "after the drift model" : "as recorded", A[0].arw, A[1].arw, A[2].arw,
                        A[0].arw * 180.0 / PI * 60.0, A[1].arw * 180.0 / PI * 60.0, A[2].arw * 180.0 / PI * 60.0,
                        A[0].arw_fallback || A[1].arw_fallback || A[2].arw_fallback ? " (no -1/2 slope: read at 1 s)"
                                                                                    : "");
                fprintf(stderr,
                        "  bias instability [rad/s]: %.4e %.4e %.4e at tau %.4g %.4g %.4g s "
                        "(deg/h: %.4g %.4g %.4g)%s\n",
                        A[0].bias_inst, A[1].bias_inst, A[2].bias_inst, A[0].bi_tau, A[1].bi_tau, A[2].bi_tau,
                        A[0].bias_inst * 180.0 / PI * 3600.0, A[1].bias_inst * 180.0 / PI * 3600.0,
                        A[2].bias_inst * 180.0 / PI * 3600.0,
                        A[0].bi_at_end || A[1].bi_at_end || A[2].bi_at_end
                            ? " (upper bounds where the curve still falls at the longest usable tau)"
                            : "");
            }
        }
        fprintf(stderr, "time: read %.3f s, fit %.4f s (3 axes), Allan %.3f s\n", t_read - t_start, t_fit1 - t_fit0,
                t_allan - t_fit1);
    }

    if (o->out != NULL) {
        char comment[1600];
        size_t c = 0;
        c += (size_t)snprintf(comment + c, sizeof comment - c,
                              "drift model, paper eq. 17, per axis: C1, C2 [rad/s], T [s] +- 1 sigma%s\n",
                              o->have_lat ? " (earth rate subtracted)" : " (C2 includes the earth rate's projection)");
        for (int k = 0; k < 3; k++) {
            const calib_drift_fit_t *f = &fit[k];
            c += (size_t)snprintf(
                comment + c, sizeof comment - c, "%c: C1 %.4e +- %.2e, C2 %.4e +- %.2e, T %.5g +- %.2g, rms %.3e%s%s\n",
                'x' + k, f->c1, f->s_c1, f->c2, f->s_c2, f->tau, f->s_tau, f->rms,
                f->identified ? "" : "; not identified, written as a constant: ", f->identified ? "" : f->why);
        }
        pfile_t pf;
        if (pfile_open(&pf, o->out, comment) != 0) {
            FINISH(EXIT_WRITE);
        }
        static const char *const ax = "xyz";
        for (int k = 0; k < 3; k++) {
            char nm[64];
            snprintf(nm, sizeof nm, "fusion.drift_c1_%c", ax[k]);
            pfile_put(&pf, nm, fit[k].use_c1);
            snprintf(nm, sizeof nm, "fusion.drift_c2_%c", ax[k]);
            pfile_put(&pf, nm, fit[k].use_c2);
            snprintf(nm, sizeof nm, "fusion.drift_tau_s_%c", ax[k]);
            pfile_put(&pf, nm, fit[k].use_tau);
        }
        if (pfile_close(&pf) != 0) {
            status = EXIT_WRITE;
        }
    }
    if (o->plot != NULL) {
        char path[1200];
        snprintf(path, sizeof path, "%s/drift_blocks.csv", o->plot);
        FILE *fp = fopen(path, "w");
        if (fp == NULL) {
            fprintf(stderr, "upright-calibrate: %s: cannot create\n", path);
            FINISH(EXIT_WRITE);
        }
        fprintf(fp, "t_s,still,y_x,y_y,y_z,fit_x,fit_y,fit_z,use_x,use_y,use_z\n");
        for (size_t j = 0; j < nb; j++) {
            if (blk[j].n == 0) {
                continue;
            }
            double a = blk[j].t_first - dt, b = blk[j].t_last;
            fprintf(fp, "%.6f,%d", 0.5 * (a + b), blk[j].state == BLK_STILL);
            for (int k = 0; k < 3; k++) {
                fprintf(fp, ",%.9g", blk[j].g0[k] + blk[j].gs[k] / (double)blk[j].n - w_b[k]);
            }
            for (int k = 0; k < 3; k++) {
                fprintf(fp, ",%.9g", calib_drift_block_model(fit[k].c1, fit[k].c2, fit[k].tau, a, b));
            }
            for (int k = 0; k < 3; k++) {
                fprintf(fp, ",%.9g", calib_drift_block_model(fit[k].use_c1, fit[k].use_c2, fit[k].use_tau, a, b));
            }
            fputc('\n', fp);
        }
        fclose(fp);
        if (have_allan) {
            snprintf(path, sizeof path, "%s/allan.csv", o->plot);
            fp = fopen(path, "w");
            if (fp == NULL) {
                fprintf(stderr, "upright-calibrate: %s: cannot create\n", path);
                FINISH(EXIT_WRITE);
            }
            fprintf(fp, "tau_s,adev_x,adev_y,adev_z,res_x,res_y,res_z\n");
            for (int i = 0; i < al[0].n; i++) {
                fprintf(fp, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", al[0].tau[i], al[0].adev[i], al[1].adev[i],
                        al[2].adev[i], alr[0].adev[i], alr[1].adev[i], alr[2].adev[i]);
            }
            fprintf(fp, "# arw,%.9g,%.9g,%.9g\n# bi,%.9g,%.9g,%.9g\n# bi_tau,%.9g,%.9g,%.9g\n", alr[0].arw, alr[1].arw,
                    alr[2].arw, alr[0].bias_inst, alr[1].bias_inst, alr[2].bias_inst, alr[0].bi_tau, alr[1].bi_tau,
                    alr[2].bi_tau);
            fclose(fp);
        }
        if (run_python_plot(o->plot, "drift") != 0) {
            status = EXIT_WRITE;
        }
    }
out:
    free(cb);
    free(tmp);
    free(gyr);
    free(blk);
    free(dts);
    return status;
}

#undef FINISH

/* ---- imu ---------------------------------------------------------------- */

static int run_imu(const opts_t *o)
{
    calib_trace_t *rd = &g_rd;
    if (calib_trace_open(rd, o->trace) != 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        return EXIT_INPUT;
    }
    calib_imu_data_t d;
    memset(&d, 0, sizeof d);
    int rc;
    while ((rc = calib_trace_next(rd)) == 1) {
        if (calib_imu_add(&d, rd->t, &rd->s, !o->no_mag) != 0) {
            fprintf(stderr, "upright-calibrate: out of memory\n");
            return EXIT_WRITE;
        }
    }
    if (rc < 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        calib_trace_close(rd);
        calib_imu_free(&d);
        return EXIT_INPUT;
    }
    int has_mag = rd->has_mag && !o->no_mag;
    if (calib_trace_close(rd) != 0) {
        fprintf(stderr, "upright-calibrate: %s\n", rd->err);
        calib_imu_free(&d);
        return EXIT_INPUT;
    }
    calib_imu_opts_t io;
    calib_imu_opts_default(&io);
    io.gravity = o->gravity;
    io.static_s = o->static_s;
    io.min_orient = o->min_orient;
    io.use_mag = has_mag;
    calib_imu_result_t res;
    char why[600];
    int st = calib_imu_fit(&d, &io, &res, why, sizeof why);
    if (!o->quiet || st != 0) {
        calib_imu_report(&d, &io, &res, stderr);
    }
    if (st != 0) {
        fprintf(stderr, "upright-calibrate: refused: %s\n", why);
        calib_imu_free(&d);
        return EXIT_REFUSED;
    }
    /* stdout and the file: the same lines */
    char comment[1200];
    calib_imu_comment(&res, comment, sizeof comment);
    pfile_t pf;
    int status = 0;
    if (o->out != NULL && pfile_open(&pf, o->out, comment) != 0) {
        calib_imu_free(&d);
        return EXIT_WRITE;
    }
    /* the cal.* rows of the firmware's table (fw_params.h: ids 400..499,
     * element order of fusion_cal_t) */
    static fw_config_t cfg;
    fw_config_default(&cfg);
    cfg.cal = res.cal;
    for (uint16_t id = 400; id < 500; id++) {
        const fw_param_info_t *p = fw_param_find(id);
        if (p == NULL || (!res.have_mag && strncmp(p->name, "cal.mag_", 8) == 0)) {
            continue;
        }
        float v = fw_config_param_get(&cfg, p);
        char line[200];
        if (fw_paramfile_format_line(line, sizeof line, p->name, v, p->unit) > 0) {
            fputs(line, stdout);
        }
        if (o->out != NULL) {
            pfile_put(&pf, p->name, (double)v);
        }
    }
    fflush(stdout);
    if (o->out != NULL && pfile_close(&pf) != 0) {
        status = EXIT_WRITE;
    }
    if (o->plot != NULL) {
        if (calib_imu_write_plot_data(&d, &res, o->plot) != 0 || run_python_plot(o->plot, "imu") != 0) {
            status = EXIT_WRITE;
        }
    }
    calib_imu_free(&d);
    return status;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return 0;
    }
    opts_t o;
    if (parse(argc, argv, &o) != 0) {
        return EXIT_INPUT;
    }
    return o.mode == 0 ? run_drift(&o) : run_imu(&o);
}
