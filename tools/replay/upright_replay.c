/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-replay — runs the fusion core over a recorded IMU trace.
 *
 *   upright-replay [options] TRACE|- [-o OUT|-]
 *
 * Reads a CSV trace (trace_csv.h: plain or gzip, file or stdin), calls
 * fusion_step() once per row and writes one result row per input row
 * (an optional wheel_v column [m/s] is the vehicle's odometry: a row with a
 * finite value is a measurement, NaN none; --no-odometry ignores it;
 * --mount R00,..,R22 rotates every sample from the IMU into the vehicle
 * frame first, so the output is the vehicle's attitude):
 *   t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags
 * (format: trace_bin_format_result(), bit-reproducible).
 * Exit status: 0 done; 2 bad input (malformed trace, bad option or
 * configuration, an output path that must not be written), with
 * "FILE:LINE: what is wrong" on stderr; 1 output write failure. Outputs are
 * written as tools/common/out_file.h decides: a file through a temporary
 * file renamed on success (removed on error), a device or FIFO in place, an
 * input never; on stdout every row written is complete and flushed before
 * exiting on an error.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fusion.h"
#include "fusion_cal.h"
#include "paramload.h"
#include "num_parse.h"
#include "out_file.h"
#include "replay_config.h"
#include "trace_bin.h"
#include "trace_csv.h"

#define PRE_ROWS          64 /* rows read ahead to derive the rate */
#define PROGRESS_MIN_ROWS 20000ul

static trace_csv_t g_rd;
static hal_imu_sample_t g_pre[PRE_ROWS];
static double g_pre_wv[PRE_ROWS];
static char g_outbuf[1 << 16];

static void usage(FILE *fp)
{
    fputs("usage: upright-replay [options] TRACE|- [-o OUT|-]\n"
          "Runs the Upright fusion core over an IMU trace CSV (plain or .gz, '-' = stdin)\n"
          "with columns t_s, gyr_x..z [rad/s], acc_x..z [m/s^2], optional mag_x..z [uT]\n"
          "in any order, and writes one row per sample:\n"
          "  t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags\n"
          "options:\n"
          "  -o OUT         output file (default '-' = stdout). A file is written to a\n"
          "                 temporary OUT.tmp-XXXXXX in its folder and renamed over OUT\n"
          "                 on success (removed on error, OUT untouched); a device or\n"
          "                 FIFO (/dev/null, /dev/stdout, a named pipe) is written in\n"
          "                 place. Refused (exit 2): the input file itself (by inode),\n"
          "                 a symlink to a file, a directory\n"
          "  --6d           no magnetometer (use_mag = 0); automatic without mag columns\n"
          "  --rate HZ      sample rate (default: config rate_hz, else derived from the\n"
          "                 median of the first timestamp differences, else the default)\n"
          "  --config FILE  settings file: 'name = value' lines, '#' comments, names of\n"
          "                 fusion_settings_t, arrays as 'drift_tau_s = a b c'\n"
          "  --params FILE  parameter file (fw_paramfile.h; repeatable, read in order after\n"
          "                 --config): fusion.* settings, and the cal.* calibration applied\n"
          "                 to every sample; sys./ctl./sup. entries are checked, not used\n"
          "  --no-odometry  ignore a wheel_v column (forward speed of the axle over\n"
          "                 ground [m/s]; without this option it is used when present)\n"
          "  --mount R00,R01,R02,R10,R11,R12,R20,R21,R22\n"
          "                 IMU-to-vehicle rotation (row-major, vehicle x forward, y left,\n"
          "                 z up): samples are rotated into the vehicle frame, and the\n"
          "                 output is the vehicle's attitude\n"
          "  --imu-height M IMU height above the axle [m] (setting imu_height, 0..2)\n"
          "  --out-bin FILE also write the results as a hal_trace.h \"UPTO\" binary file\n"
          "                 (what the emulated MCU writes; upright-bin2csv prints it as\n"
          "                 this CSV, byte for byte); written like -o, must be seekable\n"
          "  --print-config print the default settings in that format and exit\n"
          "  --quiet        no progress bar, no notes\n"
          "  --help         this text\n"
          "flags column: FUSION_FLAG_* bits (1 initialising, 2 acc rejected, 4 mag\n"
          "rejected, 8 sample rejected, 16 fault, 32 at rest, 64 gap, 128 stuck,\n"
          "256 odometry rejected, 512 odometry used).\n"
          "exit status: 0 ok, 2 bad input/options/config (FILE:LINE: message), 1 write error\n",
          fp);
}

static out_file_t g_out;
static out_file_t g_bin_out;
static trace_bin_t g_bin;
static int g_bin_open = 0;

/* Stops on an input error: keeps the complete rows written so far on
 * stdout, removes temporary output files, leaves existing outputs as they
 * were. */
static void fail(int status, const char *msg)
{
    if (g_bin_open) {
        g_bin_open = 0;
        out_file_abort(&g_bin_out);
    }
    out_file_abort(&g_out);
    fprintf(stderr, "upright-replay: %s\n", msg);
    trace_csv_close(&g_rd);
    exit(status);
}

/* Ctrl-C / kill: no temporary file is left behind. */
static void on_signal(int sig)
{
    out_file_remove_temps();
    signal(sig, SIG_DFL);
    raise(sig);
}

/* --mount: nine comma-separated finite numbers forming a proper rotation
 * (orthonormal to 1e-3, determinant +1). 0, or -1 with a message. */
static int parse_mount(const char *v, float mf[9], char *msg, size_t n)
{
    const char *p = v;
    double m[9];
    for (int i = 0; i < 9; i++) {
        char *end = NULL;
        m[i] = strtod(p, &end);
        if (end == p || !isfinite(m[i]) || (i < 8 ? *end != ',' : *end != '\0')) {
            snprintf(msg, n, "--mount: bad value '%s' (9 numbers R00,R01,..,R22, comma-separated)", v);
            return -1;
        }
        p = end + 1;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double d = m[3 * i] * m[3 * j] + m[3 * i + 1] * m[3 * j + 1] + m[3 * i + 2] * m[3 * j + 2];
            if (fabs(d - (i == j ? 1.0 : 0.0)) > 1e-3) {
                snprintf(msg, n, "--mount: '%s' is not a rotation (rows not orthonormal to 1e-3)", v);
                return -1;
            }
        }
    }
    double det =
        m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
    if (!(det > 0.0)) {
        snprintf(msg, n, "--mount: '%s' is a reflection (determinant -1), not a rotation", v);
        return -1;
    }
    for (int i = 0; i < 9; i++) {
        mf[i] = (float)m[i];
    }
    return 0;
}

static void rotate(const float m[9], const float v[3], float o[3])
{
    for (int i = 0; i < 3; i++) {
        o[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
    }
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void draw_progress(unsigned long rows, double frac)
{
    if (frac >= 0.0) {
        char bar[41];
        int n = (int)(frac * 40.0);
        for (int i = 0; i < 40; i++) {
            bar[i] = i < n ? '#' : '.';
        }
        bar[40] = '\0';
        fprintf(stderr, "\r[%s] %3d%%  %lu rows", bar, (int)(frac * 100.0), rows);
    } else {
        fprintf(stderr, "\r%lu rows", rows);
    }
    fflush(stderr);
}

int main(int argc, char **argv)
{
    const char *in_path = NULL, *out_path = "-", *cfg_path = NULL, *bin_path = NULL;
    int six_d = 0, quiet = 0, print_cfg = 0, no_odo = 0, have_mount = 0;
    double rate = 0.0, imu_height = -1.0;
    float mount[9] = {1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
    char msg[2400];
    const char *params[8];
    int nparams = 0;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--6d") == 0) {
            six_d = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--print-config") == 0) {
            print_cfg = 1;
        } else if (strcmp(a, "--params") == 0) {
            if (i + 1 >= argc || nparams == 8) {
                fprintf(stderr, "upright-replay: --params %s\n",
                        i + 1 >= argc ? "needs a value" : "given more than 8 times");
                return 2;
            }
            params[nparams++] = argv[++i];
        } else if (strcmp(a, "--no-odometry") == 0) {
            no_odo = 1;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--rate") == 0 || strcmp(a, "--config") == 0 ||
                   strcmp(a, "--out-bin") == 0 || strcmp(a, "--mount") == 0 || strcmp(a, "--imu-height") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "upright-replay: %s needs a value\n", a);
                usage(stderr);
                return 2;
            }
            val = argv[++i];
        } else if (strncmp(a, "--rate=", 7) == 0 || strncmp(a, "--config=", 9) == 0 ||
                   strncmp(a, "--out-bin=", 10) == 0 || strncmp(a, "--mount=", 8) == 0 ||
                   strncmp(a, "--imu-height=", 13) == 0) {
            val = strchr(a, '=') + 1;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "upright-replay: unknown option '%s'\n", a);
            usage(stderr);
            return 2;
        } else if (in_path == NULL) {
            in_path = a;
        } else {
            fprintf(stderr, "upright-replay: more than one TRACE given ('%s', '%s')\n", in_path, a);
            return 2;
        }
        if (val != NULL) {
            if (a[1] == 'o') {
                out_path = val;
            } else if (strncmp(a, "--rate", 6) == 0) {
                int nrc = num_parse_double(val, 0.0, 1e6, &rate);
                if (nrc != NUM_OK || !(rate > 0.0)) {
                    fprintf(stderr, "upright-replay: --rate: bad value '%s' (%s; Hz, > 0, <= 1e6)\n", val,
                            nrc != NUM_OK ? num_parse_what(nrc) : "out of range");
                    return 2;
                }
            } else if (strncmp(a, "--out-bin", 9) == 0) {
                bin_path = val;
            } else if (strncmp(a, "--mount", 7) == 0) {
                if (parse_mount(val, mount, msg, sizeof msg) != 0) {
                    fprintf(stderr, "upright-replay: %s\n", msg);
                    return 2;
                }
                have_mount = 1;
            } else if (strncmp(a, "--imu-height", 12) == 0) {
                char *end = NULL;
                imu_height = strtod(val, &end);
                if (end == val || *end != '\0' || !(imu_height >= 0.0 && imu_height <= 2.0)) {
                    fprintf(stderr, "upright-replay: --imu-height: bad value '%s' (m, 0..2)\n", val);
                    return 2;
                }
            } else {
                cfg_path = val;
            }
        }
    }

    fusion_settings_t s;
    fusion_settings_default(&s);
    unsigned cfg_mask = 0;
    if (cfg_path != NULL && replay_config_load(cfg_path, &s, &cfg_mask, msg, sizeof msg) != 0) {
        fprintf(stderr, "upright-replay: %s\n", msg);
        return 2;
    }
    fusion_cal_t cal;
    fusion_cal_default(&cal);
    int have_cal = 0;
    for (int k = 0; k < nparams; k++) {
        static fw_config_t unused_fw; /* sys./ctl./sup.: checked, not used by the replay */
        fw_config_default(&unused_fw);
        paramload_t pl = {&s, &cal, &unused_fw, NULL, 0, 0};
        if (paramload_file(&pl, params[k], msg, sizeof msg) != 0) {
            fprintf(stderr, "upright-replay: %s\n", msg);
            return 2;
        }
        have_cal |= (pl.set & PARAMLOAD_SET_CAL) != 0;
    }
    if (imu_height >= 0.0) {
        s.imu_height = (float)imu_height;
    }
    if (print_cfg) {
        replay_config_print(&s, stdout);
        return 0;
    }
    if (in_path == NULL) {
        fprintf(stderr, "upright-replay: no TRACE given\n");
        usage(stderr);
        return 2;
    }

    trace_csv_t *rd = &g_rd;
    if (trace_csv_open(rd, in_path) != 0) {
        fail(2, trace_csv_error(rd));
    }
    int col_wv = no_odo ? -1 : trace_csv_want(rd, "wheel_v");
    int npre = 0;
    int rc = TRACE_CSV_ROW;
    while (npre < PRE_ROWS && (rc = trace_csv_next(rd)) == TRACE_CSV_ROW) {
        g_pre_wv[npre] = col_wv >= 0 ? trace_csv_extra(rd, col_wv) : (double)NAN;
        g_pre[npre++] = *trace_csv_sample(rd);
    }
    if (rc == TRACE_CSV_ERR && npre == 0) {
        fail(2, trace_csv_error(rd));
    }
    /* rows read ahead are processed before a later read error is reported */

    if (six_d || !trace_csv_has_mag(rd)) {
        s.use_mag = 0;
    }
    if (rate > 0.0) {
        s.rate_hz = (float)rate;
    } else if (!(cfg_mask & REPLAY_CONFIG_SET_RATE) && npre >= 2) {
        uint32_t d[PRE_ROWS];
        int nd = 0;
        for (int i = 1; i < npre; i++) {
            d[nd++] = g_pre[i].t_us - g_pre[i - 1].t_us;
        }
        qsort(d, (size_t)nd, sizeof d[0], cmp_u32);
        uint32_t med = d[nd / 2];
        double r = med > 0 ? 1e6 / (double)med : 0.0;
        if (r >= 20.0 && r <= 4000.0) {
            s.rate_hz = (float)r;
        } else if (!quiet) {
            fprintf(stderr,
                    "upright-replay: note: rate derived from timestamps (%.6g Hz) outside "
                    "20..4000 Hz, using %.6g Hz (give --rate)\n",
                    r, (double)s.rate_hz);
        }
    }
    static fusion_t f;
    if (fusion_init(&f, &s) != FUSION_OK) {
        snprintf(msg, sizeof msg,
                 "%s: settings rejected by fusion_init (rate %.6g Hz; check ranges "
                 "in fusion.h)",
                 cfg_path != NULL ? cfg_path : "settings", (double)s.rate_hz);
        fail(2, msg);
    }

    /* every file this run reads: none of them may become an output */
    const char *inputs[2 + 8];
    int ninputs = 0;
    inputs[ninputs++] = in_path;
    if (cfg_path != NULL) inputs[ninputs++] = cfg_path;
    for (int k = 0; k < nparams; k++) inputs[ninputs++] = params[k];
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGHUP, on_signal);
    int orc = out_file_open(&g_out, out_path, inputs, ninputs);
    if (orc != OUT_FILE_OK) {
        fail(orc == OUT_FILE_REFUSED ? 2 : 1, out_file_error(&g_out));
    }
    setvbuf(g_out.fp, g_outbuf, _IOFBF, sizeof g_outbuf);
    if (bin_path != NULL) {
        orc = out_file_open(&g_bin_out, bin_path, inputs, ninputs);
        if (orc != OUT_FILE_OK) {
            fail(orc == OUT_FILE_REFUSED ? 2 : 1, out_file_error(&g_bin_out));
        }
        g_bin_open = 1;
        if (trace_bin_begin(&g_bin, g_bin_out.fp, bin_path, TRACE_BIN_KIND_OUT) != 0) {
            snprintf(msg, sizeof msg, "%s", trace_bin_error(&g_bin));
            fail(2, msg);
        }
    }
    fputs(TRACE_BIN_RESULT_CSV_HEADER, g_out.fp);

    int progress = !quiet && isatty(2);
    int drawn = 0;
    double t_last = -1.0; /* first draw as soon as the trace is known to be long */
    unsigned long rows = 0;
    int pi = 0;
    int identity = !have_mount;
    for (;;) {
        const hal_imu_sample_t *h;
        double wv;
        if (pi < npre) {
            wv = g_pre_wv[pi];
            h = &g_pre[pi++];
        } else {
            if (rc != TRACE_CSV_ROW) {
                break;
            }
            rc = trace_csv_next(rd);
            if (rc != TRACE_CSV_ROW) {
                break;
            }
            h = trace_csv_sample(rd);
            wv = col_wv >= 0 ? trace_csv_extra(rd, col_wv) : (double)NAN;
        }
        fusion_sample_t x = {0};
        x.t_us = h->t_us;
        memcpy(x.gyr, h->gyr, sizeof x.gyr);
        memcpy(x.acc, h->acc, sizeof x.acc);
        memcpy(x.mag, h->mag, sizeof x.mag);
        x.mag_valid = (h->flags & HAL_IMU_MAG_VALID) ? 1 : 0;
        if (have_cal) { /* in the IMU's frame, then the mounting (as the firmware does) */
            fusion_cal_apply(&cal, &x);
        }
        if (!identity) {
            fusion_sample_t y = x;
            rotate(mount, y.gyr, x.gyr);
            rotate(mount, y.acc, x.acc);
            rotate(mount, y.mag, x.mag);
        }
        if (isfinite(wv)) {
            /* beyond float's range the conversion is undefined: the fusion takes
             * any |wheel_v| > 100 m/s as no reading anyway */
            x.wheel_v = fabs(wv) <= 1e6 ? (float)wv : (float)copysign(1e6, wv);
            x.wheel_v_valid = 1;
        }
        trace_bin_result_t res;
        res.flags = fusion_step(&f, &x);
        res.t_us = x.t_us;
        fusion_get_quat(&f, res.q);
        fusion_euler_t e;
        fusion_get_euler(&f, &e);
        res.roll = e.roll;
        res.pitch = e.pitch;
        res.yaw = e.yaw;
        fusion_get_bias(&f, res.bias);
        char line[512];
        int len = trace_bin_format_result(line, sizeof line, &res);
        if (fwrite(line, 1, (size_t)len, g_out.fp) != (size_t)len) {
            snprintf(msg, sizeof msg, "%s: write error: %s", out_path, strerror(errno));
            fail(1, msg);
        }
        if (g_bin_open && trace_bin_write_out(&g_bin, &res) != 0) {
            snprintf(msg, sizeof msg, "%s", trace_bin_error(&g_bin));
            fail(1, msg);
        }
        rows++;
        if (progress && rows > PROGRESS_MIN_ROWS && (rows & 255u) == 0) {
            double t = now_s();
            if (t - t_last >= 0.1) {
                t_last = t;
                draw_progress(rows, trace_csv_progress(rd));
                drawn = 1;
            }
        }
    }
    if (drawn) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
    }
    if (rc == TRACE_CSV_ERR) {
        fail(2, trace_csv_error(rd));
    }
    if (trace_csv_close(rd) != 0) {
        fail(2, trace_csv_error(rd));
    }
    if (g_bin_open) {
        if (trace_bin_end(&g_bin) != 0) {
            snprintf(msg, sizeof msg, "%s", trace_bin_error(&g_bin));
            fail(1, msg);
        }
        g_bin_open = 0;
        if (out_file_commit(&g_bin_out) != OUT_FILE_OK) {
            snprintf(msg, sizeof msg, "%s", out_file_error(&g_bin_out));
            fail(1, msg);
        }
    }
    if (out_file_commit(&g_out) != OUT_FILE_OK) {
        fprintf(stderr, "upright-replay: %s\n", out_file_error(&g_out));
        return 1;
    }
    return 0;
}
