/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-calsynth — synthetic IMU traces for the calibration tests and the
 * benchmark, in the replay CSV format (or "UPTI" binary with --bin), with
 * the truth beside them.
 *
 *   upright-calsynth still [options] -o OUT
 *     A still IMU at one attitude: gyro = earth rate (projected on the body
 *     axes; --latitude none: without) + eq. 17 drift C1 (1 - e^(-t/T)) + C2
 *     per axis + white noise [+ a first-order Gauss-Markov bias, --gm];
 *     accelerometer = gravity in the body frame + white noise;
 *     magnetometer = the earth field in the body frame + white noise.
 *   upright-calsynth imu [options] -o OUT
 *     A multi-position calibration: --positions static orientations held
 *     --hold s each, joined by --move s rotations about a fixed body axis,
 *     then --tumble s of random rotations (magnetometer coverage). The
 *     sensors are distorted: gyro + bias; acc_raw = K_a f + offset;
 *     mag_raw = K_m B + hard (K_a: scale and misalignment; K_m: soft iron).
 *
 * Noise (default: the ICM-20948 datasheet, the IMU of this project):
 * gyro 0.015 deg/s/sqrt(Hz) = 2.618e-4 rad/s/sqrt(Hz), accelerometer
 * 230 ug/sqrt(Hz) = 2.256e-3 m/s^2/sqrt(Hz), magnetometer 0.3 uT per sample
 * (AK09916, 0.15 uT/LSB). A density D gives the per-sample sigma
 * D sqrt(rate) (the Allan convention: sigma(tau0) = D / sqrt(tau0)).
 * Earth: g = 9.81 m/s^2; field ENU (0, 17, -44) uT (47 uT, dip 69 deg);
 * earth rate 7.2921e-5 rad/s at --latitude (default 52.5 deg).
 *
 * Output columns: t_s, gyr_x..z, acc_x..z, mag_x..z, gt_qw..gt_qz (the true
 * attitude, body-to-ENU). --truth FILE writes the truth as a parameter file
 * (fw_paramfile.h): still: fusion.drift_c1/c2/tau_s_* (C2 without the
 * earth rate); imu: the cal.* that upright-calibrate imu should find (the
 * symmetric factors of K_a^-1 and, normalised to det 1, of K_m^-1), and
 * in comments the true earth-rate projection and attitude.
 * Deterministic: the same options and --seed give the same bytes.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calib_mat3.h"
#include "fw_paramfile.h"
#include "hal_trace.h"
#include "out_file.h"
#include "trace_bin.h"

#define PI         3.14159265358979323846
#define DEG        (PI / 180.0)
#define EARTH_RATE 7.2921150e-5

/* ---- random numbers: xoshiro256**, normal by Box-Muller --------------- */

static uint64_t g_s[4];
static int g_have_spare;
static double g_spare;

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t next_u64(void)
{
    uint64_t r = rotl(g_s[1] * 5u, 7) * 9u, t = g_s[1] << 17;
    g_s[2] ^= g_s[0];
    g_s[3] ^= g_s[1];
    g_s[1] ^= g_s[2];
    g_s[0] ^= g_s[3];
    g_s[2] ^= t;
    g_s[3] = rotl(g_s[3], 45);
    return r;
}

static void seed_rng(uint64_t seed)
{
    for (int i = 0; i < 4; i++) { /* splitmix64 */
        uint64_t z = (seed += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        g_s[i] = z ^ (z >> 31);
    }
    g_have_spare = 0;
}

static double uniform(void)
{
    return ((double)(next_u64() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static double gauss(void)
{
    if (g_have_spare) {
        g_have_spare = 0;
        return g_spare;
    }
    double u = uniform(), v = uniform(), r = sqrt(-2.0 * log(u));
    g_spare = r * sin(2.0 * PI * v);
    g_have_spare = 1;
    return r * cos(2.0 * PI * v);
}

/* ---- options ----------------------------------------------------------- */

typedef struct opts {
    int mode; /* 0 still, 1 imu */
    double duration, rate;
    uint64_t seed;
    double gyr_d, acc_d, mag_s; /* densities, mag per-sample sigma */
    double c1[3], c2[3], tau[3];
    double latitude;
    int earth;
    double att[3]; /* roll pitch yaw [deg] */
    double gm_sigma, gm_tau;
    int positions;
    double hold, move, tumble;
    int bin;
    const char *out, *truth;
} opts_t;

static void usage(FILE *fp)
{
    fputs("usage: upright-calsynth still|imu [options] -o OUT|-\n"
          "common: --rate HZ (500) --seed N (1) --gyr-noise D [rad/s/sqrt(Hz)] (2.618e-4)\n"
          "        --acc-noise D [m/s^2/sqrt(Hz)] (2.256e-3) --mag-noise S [uT] (0.3)\n"
          "        --latitude DEG|none (52.5) --bin (UPTI binary instead of CSV) --truth FILE\n"
          "still:  --duration S (3600) --c1 X,Y,Z --c2 X,Y,Z [rad/s] --tau X,Y,Z [s]\n"
          "        (defaults 8e-3,-5e-3,1.2e-2 / 4e-3,6e-3,-3e-3 / 240,400,150)\n"
          "        --attitude R,P,Y [deg] (3,-2,40) --gm SIGMA,TAU (Gauss-Markov bias, off)\n"
          "imu:    --positions 1..18 (18) --hold S (4) --move S (2) --tumble S (30)\n",
          fp);
}

static int parse_list(const char *s, double *v, int n)
{
    for (int i = 0; i < n; i++) {
        char *end = NULL;
        v[i] = strtod(s, &end);
        if (end == s || !isfinite(v[i])) {
            return -1;
        }
        s = end;
        if (i + 1 < n) {
            if (*s != ',') {
                return -1;
            }
            s++;
        }
    }
    return *s == '\0' ? 0 : -1;
}

static int parse_opts(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->duration = 3600.0;
    o->rate = 500.0;
    o->seed = 1;
    o->gyr_d = 0.015 * DEG;
    o->acc_d = 230e-6 * 9.80665;
    o->mag_s = 0.3;
    const double c1[3] = {8e-3, -5e-3, 1.2e-2}, c2[3] = {4e-3, 6e-3, -3e-3}, tau[3] = {240, 400, 150};
    memcpy(o->c1, c1, sizeof c1);
    memcpy(o->c2, c2, sizeof c2);
    memcpy(o->tau, tau, sizeof tau);
    o->latitude = 52.5;
    o->earth = 1;
    o->att[0] = 3.0;
    o->att[1] = -2.0;
    o->att[2] = 40.0;
    o->positions = 18;
    o->hold = 4.0;
    o->move = 2.0;
    o->tumble = 30.0;
    if (argc < 2) {
        return -1;
    }
    if (strcmp(argv[1], "still") == 0) {
        o->mode = 0;
    } else if (strcmp(argv[1], "imu") == 0) {
        o->mode = 1;
    } else {
        fprintf(stderr, "upright-calsynth: unknown mode '%s' (still, imu)\n", argv[1]);
        return -1;
    }
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--bin") == 0) {
            o->bin = 1;
            continue;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "upright-calsynth: %s needs a value\n", a);
            return -1;
        }
        const char *v = argv[++i];
        double x[3];
        int bad = 0;
        if (strcmp(a, "-o") == 0) {
            o->out = v;
        } else if (strcmp(a, "--truth") == 0) {
            o->truth = v;
        } else if (strcmp(a, "--seed") == 0) {
            char *end = NULL;
            o->seed = strtoull(v, &end, 10);
            bad = end == v || *end != '\0';
        } else if (strcmp(a, "--latitude") == 0 && strcmp(v, "none") == 0) {
            o->earth = 0;
        } else if (strcmp(a, "--c1") == 0 || strcmp(a, "--c2") == 0 || strcmp(a, "--tau") == 0 ||
                   strcmp(a, "--attitude") == 0) {
            bad = parse_list(v, x, 3) != 0;
            double *dst = a[2] == 'c' ? (a[3] == '1' ? o->c1 : o->c2) : a[2] == 't' ? o->tau : o->att;
            if (!bad) {
                memcpy(dst, x, sizeof x);
            }
            bad = bad || (a[2] == 't' && !(x[0] > 0 && x[1] > 0 && x[2] > 0));
        } else if (strcmp(a, "--gm") == 0) {
            bad = parse_list(v, x, 2) != 0 || !(x[0] >= 0.0 && x[1] > 0.0);
            o->gm_sigma = x[0];
            o->gm_tau = x[1];
        } else {
            bad = parse_list(v, x, 1) != 0;
            if (strcmp(a, "--duration") == 0) {
                o->duration = x[0];
                bad = bad || !(x[0] > 0.0 && x[0] <= 4200.0);
            } else if (strcmp(a, "--rate") == 0) {
                o->rate = x[0];
                bad = bad || !(x[0] >= 20.0 && x[0] <= 4000.0);
            } else if (strcmp(a, "--gyr-noise") == 0) {
                o->gyr_d = x[0];
                bad = bad || x[0] < 0.0;
            } else if (strcmp(a, "--acc-noise") == 0) {
                o->acc_d = x[0];
                bad = bad || x[0] < 0.0;
            } else if (strcmp(a, "--mag-noise") == 0) {
                o->mag_s = x[0];
                bad = bad || x[0] < 0.0;
            } else if (strcmp(a, "--latitude") == 0) {
                o->latitude = x[0];
                bad = bad || fabs(x[0]) > 90.0;
            } else if (strcmp(a, "--positions") == 0) {
                o->positions = (int)x[0];
                bad = bad || !(x[0] >= 1 && x[0] <= 18 && x[0] == (double)(int)x[0]);
            } else if (strcmp(a, "--hold") == 0) {
                o->hold = x[0];
                bad = bad || !(x[0] > 0.0 && x[0] < 600.0);
            } else if (strcmp(a, "--move") == 0) {
                o->move = x[0];
                bad = bad || !(x[0] > 0.0 && x[0] < 60.0);
            } else if (strcmp(a, "--tumble") == 0) {
                o->tumble = x[0];
                bad = bad || !(x[0] >= 0.0 && x[0] < 3600.0);
            } else {
                fprintf(stderr, "upright-calsynth: unknown option '%s'\n", a);
                return -1;
            }
        }
        if (bad) {
            fprintf(stderr, "upright-calsynth: %s: bad value '%s'\n", a, v);
            return -1;
        }
    }
    if (o->out == NULL) {
        fprintf(stderr, "upright-calsynth: no -o OUT given\n");
        return -1;
    }
    return 0;
}

/* ---- output ------------------------------------------------------------ */

typedef struct sink {
    FILE *fp;
    trace_bin_t bin;
    int is_bin;
    out_file_t of; /* tools/common/out_file.h: how every host tool writes its output */
} sink_t;

static int sink_open(sink_t *k, const opts_t *o)
{
    memset(k, 0, sizeof *k);
    k->is_bin = o->bin;
    if (out_file_open(&k->of, o->out, NULL, 0) != OUT_FILE_OK) {
        fprintf(stderr, "upright-calsynth: %s\n", out_file_error(&k->of));
        return -1;
    }
    k->fp = k->of.fp;
    if (o->bin) {
        if (trace_bin_begin(&k->bin, k->fp, o->out, TRACE_BIN_KIND_IN) != 0) {
            fprintf(stderr, "upright-calsynth: %s\n", trace_bin_error(&k->bin));
            out_file_abort(&k->of);
            return -1;
        }
        return 0;
    }
    fputs("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,gt_qw,gt_qx,gt_qy,gt_qz\n", k->fp);
    return 0;
}

static void sink_put(sink_t *k, long idx, double rate, const float g[3], const float a[3], const float m[3],
                     const double q[4])
{
    if (k->is_bin) {
        hal_imu_sample_t x;
        x.t_us = (uint32_t)llround((double)idx / rate * 1e6);
        memcpy(x.gyr, g, sizeof x.gyr);
        memcpy(x.acc, a, sizeof x.acc);
        memcpy(x.mag, m, sizeof x.mag);
        x.flags = HAL_IMU_MAG_VALID;
        trace_bin_write_in(&k->bin, &x);
        return;
    }
    fprintf(k->fp, "%.8f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", (double)idx / rate,
            (double)g[0], (double)g[1], (double)g[2], (double)a[0], (double)a[1], (double)a[2], (double)m[0],
            (double)m[1], (double)m[2], q[0], q[1], q[2], q[3]);
}

static int sink_close(sink_t *k)
{
    if (k->is_bin && trace_bin_end(&k->bin) != 0) {
        fprintf(stderr, "upright-calsynth: %s\n", trace_bin_error(&k->bin));
        out_file_abort(&k->of);
        return -1;
    }
    if (out_file_commit(&k->of) != OUT_FILE_OK) {
        fprintf(stderr, "upright-calsynth: %s\n", out_file_error(&k->of));
        return -1;
    }
    return 0;
}

static void put_param(FILE *fp, const char *name, double v, const char *unit)
{
    char line[160];
    if (fw_paramfile_format_line(line, sizeof line, name, (float)v, unit) > 0) {
        fputs(line, fp);
    }
}

/* ---- the scene ----------------------------------------------------------- */

static const double k_g_enu[3] = {0.0, 0.0, 9.81};
static const double k_b_enu[3] = {0.0, 17.0, -44.0};

static void earth_rate_enu(const opts_t *o, double w[3])
{
    double lat = o->latitude * DEG;
    w[0] = 0.0;
    w[1] = o->earth ? EARTH_RATE * cos(lat) : 0.0;
    w[2] = o->earth ? EARTH_RATE * sin(lat) : 0.0;
}

static int run_still(const opts_t *o)
{
    sink_t k;
    if (sink_open(&k, o) != 0) {
        return 1;
    }
    double q[4], R[9], f_b[3], m_b[3], w_e[3], w_b[3];
    q_from_euler(o->att[0] * DEG, o->att[1] * DEG, o->att[2] * DEG, q);
    q_to_m3(q, R);
    m3_tmulv(R, k_g_enu, f_b);
    m3_tmulv(R, k_b_enu, m_b);
    earth_rate_enu(o, w_e);
    m3_tmulv(R, w_e, w_b);
    double sg = o->gyr_d * sqrt(o->rate), sa = o->acc_d * sqrt(o->rate), sm = o->mag_s;
    double dt = 1.0 / o->rate, gm[3] = {0, 0, 0};
    double gm_a = o->gm_sigma > 0.0 ? exp(-dt / o->gm_tau) : 0.0, gm_s = o->gm_sigma * sqrt(1.0 - gm_a * gm_a);
    long n = (long)llround(o->duration * o->rate);
    for (long i = 0; i < n; i++) {
        double t = (double)i * dt, tm = fmax(0.0, t - 0.5 * dt); /* mean rate over the period ending at t */
        float g[3], a[3], m[3];
        for (int ax = 0; ax < 3; ax++) {
            double eps = o->c1[ax] * (1.0 - exp(-tm / o->tau[ax])) + o->c2[ax];
            if (o->gm_sigma > 0.0) {
                gm[ax] = gm_a * gm[ax] + gm_s * gauss();
            }
            g[ax] = (float)(w_b[ax] + eps + gm[ax] + sg * gauss());
            a[ax] = (float)(f_b[ax] + sa * gauss());
            m[ax] = (float)(m_b[ax] + sm * gauss());
        }
        sink_put(&k, i, o->rate, g, a, m, q);
    }
    if (sink_close(&k) != 0) {
        return 1;
    }
    if (o->truth != NULL) {
        FILE *fp = fopen(o->truth, "w");
        if (fp == NULL) {
            fprintf(stderr, "upright-calsynth: %s: cannot create\n", o->truth);
            return 1;
        }
        fprintf(fp, "# truth of upright-calsynth still --seed %llu: eq. 17 per axis (C2 without the earth rate)\n",
                (unsigned long long)o->seed);
        fprintf(fp, "# earth rate on the body axes [rad/s]: %.9g %.9g %.9g\n", w_b[0], w_b[1], w_b[2]);
        fprintf(fp, "# attitude roll pitch yaw [deg]: %.9g %.9g %.9g; gyro noise %.6g rad/s/sqrt(Hz)\n", o->att[0],
                o->att[1], o->att[2], o->gyr_d);
        fputs("upright-params 1\n", fp);
        static const char *const ax[3] = {"x", "y", "z"};
        for (int i = 0; i < 3; i++) {
            char nm[64];
            snprintf(nm, sizeof nm, "fusion.drift_c1_%s", ax[i]);
            put_param(fp, nm, o->c1[i], "rad/s");
            snprintf(nm, sizeof nm, "fusion.drift_c2_%s", ax[i]);
            put_param(fp, nm, o->c2[i], "rad/s");
            snprintf(nm, sizeof nm, "fusion.drift_tau_s_%s", ax[i]);
            put_param(fp, nm, o->tau[i], "s");
        }
        if (fclose(fp) != 0) {
            return 1;
        }
    }
    return 0;
}

/* The static orientations: gravity along each body axis (6), then the 12
 * edges between two axes (45 deg), each with its own yaw. */
static void position(int k, double q[4])
{
    static const double faces[6][2] = {/* roll, pitch [deg] putting +z, -z, +x, -x, +y, -y up */
                                       {0, 0}, {180, 0}, {0, -90}, {0, 90}, {90, 0}, {-90, 0}};
    static const double edges[12][2] = {{45, 0},   {-45, 0},   {135, 0}, {-135, 0}, {0, 45},   {0, -45},
                                        {180, 45}, {180, -45}, {90, 45}, {90, -45}, {-90, 45}, {-90, -45}};
    double yaw = 25.0 * (double)k + 10.0;
    if (k < 6) {
        q_from_euler(faces[k][0] * DEG, faces[k][1] * DEG, yaw * DEG, q);
    } else {
        q_from_euler(edges[(k - 6) % 12][0] * DEG, edges[(k - 6) % 12][1] * DEG, yaw * DEG, q);
    }
}

/* Rotation from qa to qb about one body axis: axis u and angle phi with
 * qb = qa (x) Exp(phi u). */
static void rel_rot(const double qa[4], const double qb[4], double u[3], double *phi)
{
    double qi[4] = {qa[0], -qa[1], -qa[2], -qa[3]}, d[4];
    q_mul(qi, qb, d);
    if (d[0] < 0.0) {
        for (int i = 0; i < 4; i++) {
            d[i] = -d[i];
        }
    }
    double s = sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
    *phi = 2.0 * atan2(s, d[0]);
    for (int i = 0; i < 3; i++) {
        u[i] = s > 1e-12 ? d[i + 1] / s : (i == 0);
    }
}

typedef struct distort {
    double gb[3], Ka[9], oa[3], Km[9], hm[3];
} distort_t;

static void distortion(distort_t *d)
{
    static const double gb[3] = {0.012, -0.021, 0.0075};
    static const double Ka[9] = {1.021, 0.006, -0.004, -0.003, 0.987, 0.008, 0.005, -0.007, 1.012};
    static const double oa[3] = {0.14, -0.22, 0.31};
    static const double Km[9] = {1.08, 0.06, -0.03, 0.06, 0.93, 0.04, -0.03, 0.04, 1.12};
    static const double hm[3] = {24.0, -13.5, 41.0};
    memcpy(d->gb, gb, sizeof gb);
    memcpy(d->Ka, Ka, sizeof Ka);
    memcpy(d->oa, oa, sizeof oa);
    memcpy(d->Km, Km, sizeof Km);
    memcpy(d->hm, hm, sizeof hm);
}

static void emit_imu(sink_t *k, const opts_t *o, const distort_t *d, long *idx, const double q[4], const double w_b[3])
{
    double R[9], f[3], b[3], we[3], web[3], a[3], m[3];
    q_to_m3(q, R);
    m3_tmulv(R, k_g_enu, f);
    m3_tmulv(R, k_b_enu, b);
    earth_rate_enu(o, we);
    m3_tmulv(R, we, web);
    m3_mulv(d->Ka, f, a);
    m3_mulv(d->Km, b, m);
    double sg = o->gyr_d * sqrt(o->rate), sa = o->acc_d * sqrt(o->rate);
    float gf[3], af[3], mf[3];
    for (int i = 0; i < 3; i++) {
        gf[i] = (float)(w_b[i] + web[i] + d->gb[i] + sg * gauss());
        af[i] = (float)(a[i] + d->oa[i] + sa * gauss());
        mf[i] = (float)(m[i] + d->hm[i] + o->mag_s * gauss());
    }
    sink_put(k, *idx, o->rate, gf, af, mf, q);
    (*idx)++;
}

/* A rotation from qa to qb over dur seconds, smooth (cosine) angle profile:
 * the body rate is the angle's derivative about the fixed body axis. */
static void emit_move(sink_t *k, const opts_t *o, const distort_t *d, long *idx, const double qa[4], const double qb[4],
                      double dur)
{
    double u[3], phi;
    rel_rot(qa, qb, u, &phi);
    long n = (long)llround(dur * o->rate);
    double prev = 0.0;
    for (long i = 1; i <= n; i++) {
        double s = (double)i / (double)n;
        double ang = phi * 0.5 * (1.0 - cos(PI * s));
        double rate = (ang - prev) * o->rate; /* the mean rate over the sample period */
        prev = ang;
        double dq[4], q[4], w[3] = {u[0] * rate, u[1] * rate, u[2] * rate};
        q_exp(u, ang, dq);
        q_mul(qa, dq, q);
        emit_imu(k, o, d, idx, q, w);
    }
}

static int run_imu(const opts_t *o)
{
    sink_t k;
    if (sink_open(&k, o) != 0) {
        return 1;
    }
    distort_t d;
    distortion(&d);
    long idx = 0;
    double q[4], qn[4], zero[3] = {0, 0, 0};
    position(0, q);
    long nh = (long)llround(o->hold * o->rate);
    for (int p = 0; p < o->positions; p++) {
        if (p > 0) {
            position(p, qn);
            emit_move(&k, o, &d, &idx, q, qn, o->move);
            memcpy(q, qn, sizeof q);
        }
        for (long i = 0; i < nh; i++) {
            emit_imu(&k, o, &d, &idx, q, zero);
        }
    }
    for (double t = 0.0; t < o->tumble; t += 1.0) { /* random orientations, 1 s apart */
        double axis[3] = {gauss(), gauss(), gauss()},
               nrm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
        for (int i = 0; i < 3; i++) {
            axis[i] /= nrm;
        }
        double r[4];
        q_exp(axis, 2.0 * PI * uniform(), r);
        q_normalize(r);
        emit_move(&k, o, &d, &idx, q, r, 1.0);
        memcpy(q, r, sizeof q);
    }
    for (long i = 0; i < nh; i++) { /* still at the end */
        emit_imu(&k, o, &d, &idx, q, zero);
    }
    if (sink_close(&k) != 0) {
        return 1;
    }
    if (o->truth != NULL) {
        FILE *fp = fopen(o->truth, "w");
        if (fp == NULL) {
            fprintf(stderr, "upright-calsynth: %s: cannot create\n", o->truth);
            return 1;
        }
        double Ki[9], KtK[9], Ma[9], Mm[9], t[9];
        m3_inv(d.Ka, Ki);
        m3_transpose(Ki, t);
        m3_mul(t, Ki, KtK);
        m3_sym_sqrt(KtK, Ma);
        m3_inv(d.Km, Ki);
        m3_transpose(Ki, t);
        m3_mul(t, Ki, KtK);
        m3_sym_sqrt(KtK, Mm);
        double s = cbrt(m3_det(Mm));
        for (int i = 0; i < 9; i++) {
            Mm[i] /= s;
        }
        fprintf(fp,
                "# truth of upright-calsynth imu --positions %d --seed %llu: the calibration that maps the\n"
                "# distorted sensors back (acc_m: symmetric factor of K_a^-1; mag_soft: of K_m^-1, det 1)\n"
                "# gyro bias without the earth rate (which averages out over opposite positions)\n",
                o->positions, (unsigned long long)o->seed);
        fputs("upright-params 1\n", fp);
        static const char *const ax[3] = {"x", "y", "z"};
        char nm[64];
        for (int i = 0; i < 3; i++) {
            snprintf(nm, sizeof nm, "cal.gyr_bias_%s", ax[i]);
            put_param(fp, nm, d.gb[i], "rad/s");
        }
        for (int i = 0; i < 3; i++) {
            snprintf(nm, sizeof nm, "cal.acc_offset_%s", ax[i]);
            put_param(fp, nm, d.oa[i], "m/s^2");
        }
        for (int i = 0; i < 9; i++) {
            snprintf(nm, sizeof nm, "cal.acc_m_%d%d", i / 3, i % 3);
            put_param(fp, nm, Ma[i], "");
        }
        for (int i = 0; i < 3; i++) {
            snprintf(nm, sizeof nm, "cal.mag_hard_%s", ax[i]);
            put_param(fp, nm, d.hm[i], "uT");
        }
        for (int i = 0; i < 9; i++) {
            snprintf(nm, sizeof nm, "cal.mag_soft_%d%d", i / 3, i % 3);
            put_param(fp, nm, Mm[i], "");
        }
        if (fclose(fp) != 0) {
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    opts_t o;
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return 0;
    }
    if (parse_opts(argc, argv, &o) != 0) {
        usage(stderr);
        return 2;
    }
    seed_rng(o.seed);
    return o.mode == 0 ? run_still(&o) : run_imu(&o);
}
