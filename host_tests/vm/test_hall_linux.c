/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_hall_linux.c — the Linux hall-sensor odometry (hal/linux/
 * hall_gpiod.c) against the real kernel's GPIO character device, inside the
 * test VM: gpio-sim lines 5 6 7 (left wheel H1 H2 H3) and 8 9 10 (right),
 * driven from sysfs ("pull") by a thread at known edge rates with absolute
 * deadlines, while the main thread reads the odometry every 2 ms like a
 * 500 Hz firmware step.
 *
 * usage: test_hall_linux /dev/gpiochipN SIM_SYSFS_DIR
 * Checks (one "ok"/"FAIL" line each, figures printed):
 *   - bad settings, a missing chip, lines in use are refused;
 *   - left forward at 130 edges/s (9.08 rad/s), right backward at 40
 *     edges/s (2.79 rad/s) at once: ticks exact (+156 / -48), no error,
 *     every reading of the right sign, the median of the first reading
 *     after each edge within a factor 1.5 of the edge rate the VM achieved (a
 *     scale check: after a stall the driving thread catches up with edges
 *     3 ms apart, which biases it by up to ~10 %), and 98 % of the
 *     readings inside the bracket of speeds that the driving thread's own
 *     edge times allow (its clock read before and after each
 *     sysfs write: the kernel stamps the edge in between). The VM's timer
 *     jitter makes single periods differ from the nominal rate by up to
 *     +-30 %; the estimator itself is exact to 1 us / span (host_tests/
 *     hall). A reading during or up to 0.5 ms after a write, or whose
 *     interval count the write times leave open, is not judged;
 *   - reversal: the left wheel back 39 edges: ticks 117, speed negative;
 *   - stop: 2 pi / 90 / age once the edge is late, 0 after the 250 ms timeout;
 *   - invalid states 7 and 0: HAL_E_RANGE while they last, then OK, ticks kept;
 *   - a glitch pulse (< min_edge_us): HAL_E_RANGE once, ticks kept;
 *   - 1200 edges with no read overflow the kernel's event buffer: the
 *     sequence gap is detected, reported once, the state re-read.
 */
#define _GNU_SOURCE
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

#define TCASE_LOG /* every check printed: the guest log is the record */
#include "../common/tcase.h"

#define TWO_PI 6.283185307179586
static const uint8_t fwd[6] = {1, 3, 2, 6, 4, 5};
static const int line0[2] = {5, 8}; /* H1 of the left / right wheel */
static char simdir[256];
static int pull_fd[16];
static uint8_t cur[2]; /* states the lines are at */

static void sim_open(void)
{
    for (int l = 5; l <= 10; l++) {
        char p[300];
        snprintf(p, sizeof p, "%s/sim_gpio%d/pull", simdir, l);
        pull_fd[l] = open(p, O_WRONLY);
        if (pull_fd[l] < 0) {
            perror(p);
            exit(1);
        }
    }
}

static void sim_pull(int line, int up)
{
    const char *v = up ? "pull-up" : "pull-down";
    if (pwrite(pull_fd[line], v, strlen(v), 0) < 0) perror("pull");
}

/* Moves wheel w to state s, one line at a time (H1 first). */
static void set_state(int w, uint8_t s)
{
    for (int k = 0; k < 3; k++) {
        const uint8_t b = (uint8_t)(1u << k);
        if ((cur[w] ^ s) & b) sim_pull(line0[w] + k, (s & b) != 0);
    }
    cur[w] = s;
}

static int pos_of(uint8_t s)
{
    for (int i = 0; i < 6; i++)
        if (fwd[i] == s) return i;
    return -1;
}

static void sleep_until(int64_t t)
{
    struct timespec ts = {.tv_sec = (time_t)(t / 1000000000LL), .tv_nsec = (long)(t % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) != 0) {
    }
}

/* ---- the driver thread: edges at known rates, and their times ---- */
#define MAXE 512
typedef struct {
    double rate[2]; /* edges/s per wheel (0 = still) */
    int dir[2];
    long edges[2]; /* to produce */
    long done[2];
    int64_t t0_ns[2][MAXE], t1_ns[2][MAXE]; /* clock before / after each edge's write */
    volatile int finished;
} drive_t;

static drive_t D;

static void *drive(void *arg)
{
    (void)arg;
    const int64_t t0 = hal_linux_monotonic_ns() + 20000000LL;
    int64_t next[2], last[2] = {0, 0};
    for (int w = 0; w < 2; w++) next[w] = D.rate[w] > 0 ? t0 : INT64_MAX;
    for (;;) {
        int w = next[0] <= next[1] ? 0 : 1;
        if (next[w] == INT64_MAX) break;
        /* after a stall, no two edges of a wheel closer than 3 ms (a real
         * wheel does not jump); the schedule catches up after that */
        int64_t at = next[w] > last[w] + 3000000LL ? next[w] : last[w] + 3000000LL;
        sleep_until(at);
        int p = pos_of(cur[w]) + D.dir[w];
        const long i = D.done[w];
        D.t0_ns[w][i % MAXE] = hal_linux_monotonic_ns();
        set_state(w, fwd[((p % 6) + 6) % 6]);
        D.t1_ns[w][i % MAXE] = last[w] = hal_linux_monotonic_ns();
        D.done[w]++;
        next[w] = D.done[w] < D.edges[w] ? t0 + (int64_t)((double)D.done[w] * 1e9 / D.rate[w]) : INT64_MAX;
    }
    D.finished = 1;
    return NULL;
}

/* ---- readings every 2 ms while the thread drives ---- */
#define MAXS 4000
static float sp[2][MAXS];
static uint32_t st_us[MAXS];
static int nsamp, n_err;

static void run_drive(hal_odometry_t *od, hal_odometry_sample_t *last)
{
    pthread_t th;
    nsamp = n_err = 0;
    D.finished = 0;
    D.done[0] = D.done[1] = 0;
    pthread_create(&th, NULL, drive, NULL);
    int64_t t = hal_linux_monotonic_ns();
    while (!D.finished) {
        t += 2000000LL;
        sleep_until(t);
        hal_odometry_sample_t o;
        hal_status_t st = od->read(od->ctx, &o);
        if (st == HAL_E_AGAIN) continue;
        if (st != HAL_OK) {
            n_err++;
            continue;
        }
        *last = o;
        /* once both wheels are into their runs (3 edges) */
        if (D.done[0] >= 3 && (D.rate[1] == 0 || D.done[1] >= 3) && nsamp < MAXS) {
            sp[0][nsamp] = o.wheel_speed[0];
            sp[1][nsamp] = o.wheel_speed[1];
            st_us[nsamp] = o.t_us;
            nsamp++;
        }
    }
    pthread_join(th, NULL);
    usleep(5000);
    hal_status_t st;
    while ((st = od->read(od->ctx, last)) == HAL_E_AGAIN) usleep(100);
    if (st != HAL_OK) n_err++;
}

static int cmpf(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* The speed hall_speed.h gives at t_us from wheel w's logged edges: the
 * kernel stamps each edge between the clock before and after its write, so
 * the speed lies between the values of the shortest and the longest spans
 * (and ages) those windows allow: [*lo, *hi] in magnitude. Returns 0 when
 * the reading cannot be judged: during or just after an edge's write, or the number of
 * intervals in the 20 ms window differs inside those windows. */
static int reference(int w, uint32_t t_us, double *lo, double *hi, long *n_in)
{
    const double step = TWO_PI / 90.0, window = 20000.0, timeout = 250000.0;
    long n = 0;
    for (long i = 0; i < D.done[w] && i < MAXE; i++) {
        /* the kernel stamps the edge in its hard IRQ and queues the event
         * from the IRQ thread: a read up to 0.5 ms after the write may not
         * see it yet (not judged) */
        const uint32_t a = (uint32_t)(D.t0_ns[w][i] / 1000), b = (uint32_t)(D.t1_ns[w][i] / 1000) + 500u;
        if ((int32_t)(t_us - a) >= 0 && (int32_t)(b - t_us) >= 0) return 0;
        if ((int32_t)(t_us - b) > 0) n = i + 1;
    }
    *lo = *hi = 0.0;
    *n_in = n;
    if (n < 2) return 1;
    const double t0l = (double)D.t0_ns[w][n - 1] * 1e-3, t1l = (double)D.t1_ns[w][n - 1] * 1e-3;
    const double now = (double)t_us + 4294967296.0 * floor(t1l / 4294967296.0);
    const double age_min = now - t1l - 1.0, age_max = now - t0l;
    if (age_min >= timeout || age_max >= timeout) return age_min >= timeout;
    double v[2];
    for (int e = 0; e < 2; e++) { /* e = 0: the longest spans, e = 1: the shortest */
        const double tl = e ? t0l : t1l + 1.0, age = e ? age_min : age_max;
        long k = 1;
        double span = tl - (double)(e ? D.t1_ns[w][n - 2] : D.t0_ns[w][n - 2]) * 1e-3;
        for (long j = 2; j <= 6 && j <= n - 1; j++) {
            const double sj = tl - (double)(e ? D.t1_ns[w][n - 1 - j] : D.t0_ns[w][n - 1 - j]) * 1e-3;
            const double sk = t1l - (double)D.t0_ns[w][n - 1 - j] * 1e-3,
                         sm = t0l - (double)D.t1_ns[w][n - 1 - j] * 1e-3;
            if ((sk > window) != (sm > window)) return 0; /* k not determined */
            if (sj > window) break;
            span = sj;
            k = j;
        }
        v[e] = age * (double)k > span ? step / (age * 1e-6) : step * (double)k / (span * 1e-6);
    }
    *lo = v[0] < v[1] ? v[0] : v[1];
    *hi = v[0] < v[1] ? v[1] : v[0];
    return 1;
}

static void speed_checks(int w, double nominal, const char *what)
{
    static float s[MAXS];
    int wrong = 0, near = 0, compared = 0, ns = 0;
    double worst = 0.0, width = 0.0;
    const double sign = nominal > 0 ? 1.0 : -1.0;
    long n_prev = -1;
    for (int i = 0; i < nsamp; i++) {
        double lo, hi;
        long n_in = -1;
        const int judged = reference(w, st_us[i], &lo, &hi, &n_in);
        /* one reading per edge, the first after it: a median not weighted by how long an interval lasted */
        if (judged && n_in != n_prev && n_in >= 3) s[ns++] = sp[w][i];
        if (judged) n_prev = n_in;
        /* the opposite sign never; 0 only where the edges allow it (a stall of 250 ms) */
        wrong += (double)sp[w][i] * sign < 0.0 || (sp[w][i] == 0.0f && judged && hi > 0.0);
        if (judged && hi > 0.0) {
            /* outside the bracket by more than float rounding: relative miss */
            const double m = fabs((double)sp[w][i]);
            const double e = m < lo ? (lo - m) / lo : m > hi ? (m - hi) / hi : 0.0;
            compared++;
            near += e <= 1e-4;
            if (e > worst) worst = e;
            width += (hi - lo) / hi;
        }
    }
    qsort(s, (size_t)ns, sizeof s[0], cmpf);
    const double med = ns ? (double)s[ns / 2] : 0.0;
    const double lo = ns ? (double)s[ns / 20] : 0.0, hi = ns ? (double)s[ns - 1 - ns / 20] : 0.0;
    /* the rate the VM achieved: the schedule slips when the host is loaded */
    const long n = D.done[w] < MAXE ? D.done[w] : MAXE;
    const double achieved =
        n > 1 ? sign * TWO_PI / 90.0 * (double)(n - 1) / ((double)(D.t1_ns[w][n - 1] - D.t1_ns[w][0]) * 1e-9) : 0.0;
    printf("     %s: %d readings; first after each of %d edges: median %.4f rad/s (nominal %.4f, achieved %.4f: "
           "%+.2f %%), 5..95 %% %.4f..%.4f; against the logged edge times: %d of %d inside their bracket "
           "(mean width %.2f %%), worst miss %.2f %%\n",
           what, nsamp, ns, med, nominal, achieved, (med / achieved - 1.0) * 100.0, lo, hi, near, compared,
           compared ? width / compared * 100.0 : 0.0, worst * 100.0);
    CHECK(nsamp > 50 && wrong == 0, "%s: every reading has the right sign (%d wrong)", what, wrong);
    /* a coarse scale check (a unit mistake is a factor of 2..1000): after
     * the VM's stalls the schedule catches up with 3 ms edges, which biases
     * any median (by up to ~10 % on an idle host, beyond 25 % once at load
     * 12): within a factor of 1.5 either way here; the bracket below, from
     * the logged edge times, is the precise check and holds under any load */
    CHECK(ns > 20 && fabs(med) >= fabs(achieved) / 1.5 && fabs(med) <= 1.5 * fabs(achieved),
          "%s: median (one reading per edge) within a factor 1.5 of the achieved edge rate", what);
    CHECK(compared > nsamp / 2 && near >= 0.98 * compared,
          "%s: 98 %% of the readings inside the bracket of the logged edge times", what);
}

static void cfg_lines(hal_linux_hall_config_t *c, const char *chip)
{
    hal_linux_hall_config_default(c);
    c->chip = chip;
    for (int w = 0; w < 2; w++) {
        for (int k = 0; k < 3; k++) c->offset[w][k] = line0[w] + k;
    }
    c->min_edge_us = 2000u; /* the glitch check below; the driving thread keeps edges >= 3 ms apart */
}

static hal_status_t read_now(hal_odometry_t *od, hal_odometry_sample_t *o)
{
    hal_status_t st;
    usleep(2000);
    while ((st = od->read(od->ctx, o)) == HAL_E_AGAIN) usleep(100);
    return st;
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (argc != 3) {
        fprintf(stderr, "usage: %s /dev/gpiochipN SIM_SYSFS_DIR\n", argv[0]);
        return 2;
    }
    const char *chip = argv[1];
    snprintf(simdir, sizeof simdir, "%s", argv[2]);
    sim_open();
    /* both wheels at state 1: H1 high */
    for (int w = 0; w < 2; w++) {
        sim_pull(line0[w], 1);
        sim_pull(line0[w] + 1, 0);
        sim_pull(line0[w] + 2, 0);
        cur[w] = 1;
    }
    hal_linux_hall_config_t c;
    hal_linux_hall_t h, h2;
    cfg_lines(&c, "/dev/nosuchgpiochip");
    CHECK(hal_linux_hall_open(&h, &c) == HAL_E_NODEV, "missing chip -> HAL_E_NODEV");
    cfg_lines(&c, chip);
    c.offset[1][2] = 5;
    CHECK(hal_linux_hall_open(&h, &c) == HAL_E_PARAM, "line used twice -> HAL_E_PARAM");
    cfg_lines(&c, chip);
    c.offset[0][1] = -1;
    CHECK(hal_linux_hall_open(&h, &c) == HAL_E_PARAM, "a wheel with a missing line -> HAL_E_PARAM");
    cfg_lines(&c, chip);
    c.offset[1][0] = 99;
    CHECK(hal_linux_hall_open(&h, &c) != HAL_OK, "offset beyond the chip refused");
    cfg_lines(&c, chip);
    c.counts_per_rev = 0;
    CHECK(hal_linux_hall_open(&h, &c) == HAL_E_PARAM, "0 counts/rev -> HAL_E_PARAM");
    cfg_lines(&c, chip);
    c.reverse[1] = 1; /* the right wheel mounted mirrored */
    CHECK(hal_linux_hall_open(&h, &c) == HAL_OK, "request lines 5-10 of %s", chip);
    if (g_fail) return 1;
    CHECK(hal_linux_hall_open(&h2, &c) == HAL_E_NODEV, "the same lines again: busy -> HAL_E_NODEV");
    hal_odometry_t od;
    hal_linux_hall_hal(&h, &od);
    CHECK(od.counts_per_rev == 90u && od.ctx == &h, "hal_odometry_t filled (90 counts/rev)");
    hal_odometry_sample_t o;
    hal_status_t st = read_now(&od, &o);
    CHECK(st == HAL_OK && o.wheel_speed[0] == 0.0f && o.wheel_speed[1] == 0.0f && o.ticks[0] == 0u && o.ticks[1] == 0u,
          "standing: speed 0, ticks 0 (status %d)", st);
    uint32_t t1 = o.t_us;
    CHECK(od.read(od.ctx, &o) == HAL_E_AGAIN || o.t_us != t1, "a read in the same microsecond: HAL_E_AGAIN");

    /* left forward at 130 edges/s; right, whose reverse setting is on,
     * through the reverse sequence (its forward) at 40 edges/s. Rates away
     * from the window's crossovers (2 x 7.7 ms and 25 ms against 20 ms). */
    const double step = TWO_PI / 90.0;
    D.rate[0] = 130.0;
    D.dir[0] = +1;
    D.edges[0] = 156;
    D.rate[1] = 40.0;
    D.dir[1] = -1;
    D.edges[1] = 48;
    run_drive(&od, &o);
    printf("     events %u, lost %u, read errors %d\n", h.n_events, h.lost, n_err);
    CHECK((int32_t)o.ticks[0] == 156 && (int32_t)o.ticks[1] == 48,
          "ticks exact: left %d (156), right %d (48: the reverse sequence on a reversed wheel)", (int32_t)o.ticks[0],
          (int32_t)o.ticks[1]);
    CHECK(n_err == 0 && h.lost == 0, "no error while driving (%d)", n_err);
    speed_checks(0, step * 130.0, "left 130 edges/s");
    speed_checks(1, step * 40.0, "right 40 edges/s");

    /* reversal: left back 39 edges */
    D.rate[0] = 130.0;
    D.dir[0] = -1;
    D.edges[0] = 39;
    D.rate[1] = 0.0;
    D.edges[1] = 0;
    run_drive(&od, &o);
    CHECK((int32_t)o.ticks[0] == 117 && (int32_t)o.ticks[1] == 48, "after the reversal: ticks %d (117), %d (48)",
          (int32_t)o.ticks[0], (int32_t)o.ticks[1]);
    CHECK(n_err == 0, "no error through the reversal (%d)", n_err);
    speed_checks(0, -step * 130.0, "left reversed");

    /* stop */
    usleep(150000);
    st = read_now(&od, &o);
    {
        /* no edge for longer than the last interval: speed = -2 pi / 90 / age,
         * the age between the clock before and after the last edge's write */
        const long n = D.done[0] - 1;
        const double age_max = (double)(uint32_t)(o.t_us - (uint32_t)(D.t0_ns[0][n] / 1000)),
                     age_min = (double)(uint32_t)(o.t_us - (uint32_t)(D.t1_ns[0][n] / 1000)) - 1.0;
        const double v = -(double)o.wheel_speed[0];
        const int ok = age_min >= 250000.0
                           ? v == 0.0
                           : v >= step / (age_max * 1e-6) * 0.9999 && v <= step / (age_min * 1e-6) * 1.0001;
        CHECK(st == HAL_OK && ok, "stopping: speed %.4f rad/s = -2 pi / 90 / age (age %.1f..%.1f ms)",
              (double)o.wheel_speed[0], age_min * 1e-3, age_max * 1e-3);
    }
    usleep(120000);
    st = read_now(&od, &o);
    CHECK(st == HAL_OK && o.wheel_speed[0] == 0.0f && o.wheel_speed[1] == 0.0f, "stopped: 0 after the 250 ms timeout");

    /* invalid states: from a two-bit state one line to 7, from a one-bit state one line to 0 */
    for (int pass = 0; pass < 2; pass++) {
        const int want_bits = pass == 0 ? 2 : 1;
        uint32_t tk;
        for (;;) { /* legal forward steps until the state has want_bits lines high */
            int bits = (cur[0] & 1) + ((cur[0] >> 1) & 1) + ((cur[0] >> 2) & 1);
            if (bits == want_bits) break;
            set_state(0, fwd[(pos_of(cur[0]) + 1) % 6]);
            usleep(5000);
        }
        st = read_now(&od, &o);
        tk = o.ticks[0];
        const uint8_t back = cur[0], bad = pass == 0 ? 7u : 0u;
        set_state(0, bad);
        st = read_now(&od, &o);
        CHECK(st == HAL_E_RANGE, "invalid state %u -> HAL_E_RANGE", bad);
        st = read_now(&od, &o);
        CHECK(st == HAL_E_RANGE, "and again while it lasts");
        set_state(0, back);
        st = read_now(&od, &o);
        CHECK(st == HAL_OK && o.ticks[0] == tk, "valid again -> HAL_OK (status %d), ticks kept (%d, %d)", st,
              (int32_t)tk, (int32_t)o.ticks[0]);
    }

    /* a glitch: one line to a valid neighbour and back, faster than
     * min_edge_us (2 ms; retried if the VM stalls between the writes) */
    int k = 0;
    while (k < 3 && pos_of((uint8_t)(cur[0] ^ (1u << k))) < 0) k++;
    const uint32_t tk2 = o.ticks[0];
    double width = 0.0;
    int tries = 0;
    do {
        int64_t a = hal_linux_monotonic_ns();
        sim_pull(line0[0] + k, ((cur[0] >> k) & 1u) == 0u);
        sim_pull(line0[0] + k, ((cur[0] >> k) & 1u) != 0u);
        width = (double)(hal_linux_monotonic_ns() - a) * 1e-3;
        st = read_now(&od, &o);
        usleep(3000);
    } while (width > 1500.0 && ++tries < 3);
    CHECK(st == HAL_E_RANGE && o.ticks[0] == tk2, "glitch pulse of %.0f us on H%d -> HAL_E_RANGE, ticks kept", width,
          k + 1);
    st = read_now(&od, &o);
    CHECK(st == HAL_OK, "reported once");

    /* 1200 edges with no read: the kernel's event buffer overflows */
    const uint32_t lost0 = h.lost;
    for (int i = 0; i < 1200; i++) {
        int p = pos_of(cur[1]) + 1;
        set_state(1, fwd[p % 6]);
    }
    st = read_now(&od, &o);
    CHECK(st == HAL_E_RANGE && h.lost > lost0, "kernel buffer overflow: %u events lost, detected -> HAL_E_RANGE",
          h.lost - lost0);
    st = read_now(&od, &o);
    CHECK(st == HAL_OK, "re-synchronised from the lines: HAL_OK after one report");
    hal_linux_hall_close(&h);
    CHECK(od.read(od.ctx, &o) == HAL_E_NODEV, "closed: HAL_E_NODEV");
    printf("%s\n", g_fail ? "test_hall_linux: FAILED" : "test_hall_linux: all passed");
    return g_fail ? 1 : 0;
}
