/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_hal_linux.c — tests of the Linux HAL backend (hal/linux/) against
 * real kernel interfaces. Runs inside the test VM (vcan0, gpio-sim,
 * i2c-stub) except "pwm", which runs anywhere on a folder.
 *
 * usage: test_hal_linux can-burst IFNAME FRAMES
 *        test_hal_linux can-errors IFNAME
 *        test_hal_linux can-filter IFNAME   (CAN_RAW_FILTER: command ids only, no RTR, no 29-bit)
 *        test_hal_linux can-filter-table   (the filter table; runs anywhere)
 *        test_hal_linux gpio /dev/gpiochipN SIM_SYSFS_DIR
 *        test_hal_linux rt RATE_HZ SECONDS [/dev/gpiochipN SIM_SYSFS_DIR]   (deadlines, or data-ready edges)
 *        test_hal_linux rt-nopriv RATE_HZ SECONDS   (as uid 65534: SCHED_FIFO refused, loop still runs)
 *        test_hal_linux wdog /dev/gpiochipN SIM_SYSFS_DIR   (a stalled loop: watchdog forces the enable line low)
 *        test_hal_linux i2c /dev/i2c-N ADDR
 *        test_hal_linux pwm SCRATCH_DIR
 * Prints one line per check ("ok" / "FAIL") and figures; exit 0 = all passed.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

#define TCASE_LOG /* every check printed: the guest log is the record */
#include "../common/tcase.h"

static double now_s(void)
{
    return (double)hal_linux_monotonic_ns() * 1e-9;
}

/* ---- CAN ------------------------------------------------------------- */

static int can_burst(const char *ifname, long frames)
{
    hal_linux_can_t tx, big, small;
    CHECK(hal_linux_can_open(&tx, ifname, 0, 0) == HAL_OK, "open sender on %s", ifname);
    CHECK(hal_linux_can_open(&big, ifname, 8 * 1024 * 1024, 0) == HAL_OK, "open receiver with 8 MB buffer (granted %d)",
          big.rcvbuf);
    /* A receiver with the smallest buffer shows that drops are counted, not hidden. */
    CHECK(hal_linux_can_open(&small, ifname, 1, 0) == HAL_OK, "open receiver with minimal buffer (granted %d)",
          small.rcvbuf);
    if (g_fail) return 1;
    hal_can_t h;
    hal_linux_can_hal(&tx, &h);
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    CHECK(h.send(h.ctx, &(hal_can_frame_t){.id = 0x800, .len = 1}) == HAL_E_PARAM, "11-bit id 0x800 refused");
    CHECK(h.send(h.ctx, &(hal_can_frame_t){.id = 0x100, .len = 9}) == HAL_E_PARAM, "length 9 refused");
    CHECK(h.send(h.ctx, &(hal_can_frame_t){.id = HAL_CAN_EFF | 0x20000000u, .len = 0}) == HAL_E_PARAM,
          "29-bit id over range refused");
    double t0 = now_s();
    long again = 0;
    for (long i = 0; i < frames; i++) {
        f.id = (i & 1) ? (HAL_CAN_EFF | 0x1ABCDE0u) : 0x321;
        f.len = 8;
        uint32_t seq = (uint32_t)i;
        memcpy(f.data, &seq, 4);
        memcpy(f.data + 4, &seq, 4);
        hal_status_t st;
        int tries = 0;
        while ((st = h.send(h.ctx, &f)) == HAL_E_AGAIN && tries++ < 1000) {
            again++;
            struct pollfd p = {.fd = tx.fd, .events = POLLOUT};
            poll(&p, 1, 10);
        }
        if (st != HAL_OK) {
            CHECK(0, "send frame %ld: status %d", i, st);
            return 1;
        }
    }
    double t1 = now_s();
    printf("figure can_burst_send: %ld frames in %.3f s (%.0f frames/s), %ld EAGAIN retries\n", frames, t1 - t0,
           (double)frames / (t1 - t0), again);
    /* The whole burst was queued before any read: the buffers take it all. */
    long got = 0, in_order = 1;
    hal_can_frame_t r;
    while (hal_linux_can_recv(&big, &r) == HAL_OK) {
        uint32_t seq;
        memcpy(&seq, r.data, 4);
        uint32_t want_id = (got & 1) ? (HAL_CAN_EFF | 0x1ABCDE0u) : 0x321u;
        if (seq != (uint32_t)got || r.id != want_id || r.len != 8) in_order = 0;
        got++;
    }
    hal_can_status_t st;
    hal_linux_can_status(&big, &st);
    CHECK(got == frames && in_order && st.rx_overflows == 0,
          "large buffer: %ld of %ld frames received in order, %u reported lost", got, frames, st.rx_overflows);
    long got_small = 0;
    while (hal_linux_can_recv(&small, &r) == HAL_OK) got_small++;
    hal_linux_can_status(&small, &st);
    printf("figure can_burst_small_buffer: %ld received, %u dropped (SO_RXQ_OVFL)\n", got_small, st.rx_overflows);
    CHECK(got_small + (long)st.rx_overflows == frames && st.rx_overflows > 0,
          "minimal buffer: every lost frame is counted (%ld received + %u dropped = %ld sent)", got_small,
          st.rx_overflows, frames);
    hal_linux_can_close(&tx);
    hal_linux_can_close(&big);
    hal_linux_can_close(&small);
    return g_fail ? 1 : 0;
}

static void inject_error(int s, canid_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
    struct can_frame e;
    memset(&e, 0, sizeof e);
    e.can_id = CAN_ERR_FLAG | cls;
    e.len = CAN_ERR_DLC;
    e.data[1] = d1;
    e.data[6] = tec;
    e.data[7] = rec;
    if (write(s, &e, sizeof e) != (ssize_t)sizeof e) perror("inject error frame");
}

static int can_errors(const char *ifname)
{
    hal_linux_can_t c;
    CHECK(hal_linux_can_open(&c, ifname, 0, 0) == HAL_OK, "open %s", ifname);
    CHECK(hal_linux_can_open(&(hal_linux_can_t){0}, "nosuchcan0", 0, 0) == HAL_E_NODEV,
          "missing interface -> HAL_E_NODEV");
    CHECK(hal_linux_can_open(&(hal_linux_can_t){0}, "", 0, 0) == HAL_E_PARAM, "empty name -> HAL_E_PARAM");
    /* Error frames as a CAN controller driver sends them, injected on vcan. */
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    struct sockaddr_can a = {.can_family = AF_CAN, .can_ifindex = (int)if_nametoindex(ifname)};
    bind(s, (struct sockaddr *)&a, sizeof a);
    hal_can_frame_t f;
    hal_can_status_t st;
    inject_error(s, CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_RX_PASSIVE, 97, 131);
    struct can_frame d = {.can_id = 0x55, .len = 2, .data = {0xAA, 0xBB}};
    if (write(s, &d, sizeof d) != (ssize_t)sizeof d) perror("write");
    hal_status_t r = hal_linux_can_recv(&c, &f);
    hal_linux_can_status(&c, &st);
    CHECK(r == HAL_OK && f.id == 0x55 && f.len == 2 && f.data[1] == 0xBB,
          "data frame after an error frame is returned");
    CHECK(st.error_passive == 1 && st.bus_off == 0 && st.tec == 97 && st.rec == 131 && st.error_frames == 1,
          "error-passive reported (passive %u, tec %u, rec %u, error frames %u)", st.error_passive, st.tec, st.rec,
          st.error_frames);
    inject_error(s, CAN_ERR_BUSOFF, 0, 0, 0);
    CHECK(hal_linux_can_recv(&c, &f) == HAL_E_AGAIN, "an error frame alone yields HAL_E_AGAIN");
    hal_linux_can_status(&c, &st);
    CHECK(st.bus_off == 1 && st.error_frames == 2, "bus-off reported");
    inject_error(s, CAN_ERR_RESTARTED, 0, 0, 0);
    hal_linux_can_recv(&c, &f);
    hal_linux_can_status(&c, &st);
    CHECK(st.bus_off == 0 && st.error_passive == 0 && st.error_frames == 3, "controller restart clears bus-off");
    close(s);
    hal_linux_can_close(&c);
    return g_fail ? 1 : 0;
}

/* The acceptance filter's table, without a kernel. */
static int can_filter_table(void)
{
    const uint16_t ids[3] = {0x120, 0x125, 0x7FF};
    hal_linux_can_filter_t t[HAL_LINUX_CAN_FILTER_MAX];
    CHECK(hal_linux_can_filter_table(ids, 3, t, HAL_LINUX_CAN_FILTER_MAX) == 3, "3 ids -> 3 entries");
    for (int i = 0; i < 3; i++) {
        CHECK(t[i].can_id == ids[i] && t[i].can_mask == (CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG),
              "entry %d: id 0x%x, mask 0x%x: the id, and standard data frames only", i, t[i].can_id, t[i].can_mask);
        /* what the kernel computes (linux/can/raw.c): (id & mask) == (can_id & mask) */
        uint32_t rtr = ids[i] | CAN_RTR_FLAG, eff = ids[i] | CAN_EFF_FLAG, other = (ids[i] ^ 1u) & CAN_SFF_MASK;
        CHECK((ids[i] & t[i].can_mask) == (t[i].can_id & t[i].can_mask), "entry %d passes its data frame", i);
        CHECK((rtr & t[i].can_mask) != (t[i].can_id & t[i].can_mask) &&
                  (eff & t[i].can_mask) != (t[i].can_id & t[i].can_mask) &&
                  (other & t[i].can_mask) != (t[i].can_id & t[i].can_mask),
              "entry %d drops its RTR frame, the 29-bit frame of the same number and id ^ 1", i);
    }
    const uint16_t bad[1] = {0x800};
    CHECK(hal_linux_can_filter_table(bad, 1, t, HAL_LINUX_CAN_FILTER_MAX) == -1, "id 0x800 refused");
    CHECK(hal_linux_can_filter_table(ids, HAL_LINUX_CAN_FILTER_MAX + 1u, t, HAL_LINUX_CAN_FILTER_MAX + 1u) == -1,
          "more than HAL_LINUX_CAN_FILTER_MAX ids refused");
    CHECK(hal_linux_can_filter_table(ids, 3, t, 2) == -1, "a table too small refused");
    CHECK(hal_linux_can_filter_table(NULL, 1, t, 4) == -1, "NULL ids refused");
    CHECK(hal_linux_can_filter_table(NULL, 0, t, 4) == 0, "no ids: an empty table");
    hal_linux_can_t closed = {.fd = -1};
    CHECK(hal_linux_can_set_filter(&closed, ids, 3) == HAL_E_PARAM, "set_filter on a closed socket: HAL_E_PARAM");
    return g_fail ? 1 : 0;
}

/* The filter on a real socket: only the command ids' data frames arrive. */
static int can_filter(const char *ifname)
{
    hal_linux_can_t c;
    CHECK(hal_linux_can_open(&c, ifname, 0, 0) == HAL_OK, "open %s", ifname);
    const uint16_t ids[2] = {0x120, 0x125};
    CHECK(hal_linux_can_set_filter(&c, ids, 2) == HAL_OK, "CAN_RAW_FILTER set (2 ids)");
    const uint16_t bad[1] = {0x800};
    CHECK(hal_linux_can_set_filter(&c, bad, 1) == HAL_E_PARAM, "id 0x800 refused, the filter unchanged");
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    struct sockaddr_can a = {.can_family = AF_CAN, .can_ifindex = (int)if_nametoindex(ifname)};
    CHECK(s >= 0 && bind(s, (struct sockaddr *)&a, sizeof a) == 0, "sender socket");
    const canid_t sent[] = {0x121, 0x120 | CAN_RTR_FLAG, 0x120 | CAN_EFF_FLAG, 0x000, 0x120, 0x7FF, 0x125, 0x124};
    for (size_t i = 0; i < sizeof sent / sizeof sent[0]; i++) {
        struct can_frame d = {.can_id = sent[i], .len = 1, .data = {(uint8_t)i}};
        if (write(s, &d, sizeof d) != (ssize_t)sizeof d) perror("write");
    }
    inject_error(s, CAN_ERR_BUSOFF, 0, 0, 0);
    hal_can_frame_t f;
    CHECK(hal_linux_can_recv(&c, &f) == HAL_OK && f.id == 0x120 && f.data[0] == 4, "0x120's data frame arrives");
    CHECK(hal_linux_can_recv(&c, &f) == HAL_OK && f.id == 0x125 && f.data[0] == 6,
          "then 0x125's (0x121, 0x120 RTR, 29-bit 0x120, 0x000, 0x7FF, 0x124 dropped)");
    CHECK(hal_linux_can_recv(&c, &f) == HAL_E_AGAIN, "nothing else");
    hal_can_status_t st;
    hal_linux_can_status(&c, &st);
    CHECK(st.bus_off == 1 && st.error_frames == 1, "error frames still reach the status (bus-off)");
    CHECK(hal_linux_can_set_filter(&c, NULL, 0) == HAL_OK, "an empty filter");
    struct can_frame d = {.can_id = 0x120, .len = 0};
    if (write(s, &d, sizeof d) != (ssize_t)sizeof d) perror("write");
    CHECK(hal_linux_can_recv(&c, &f) == HAL_E_AGAIN, "passes no data frame");
    close(s);
    hal_linux_can_close(&c);
    return g_fail ? 1 : 0;
}

/* ---- GPIO ------------------------------------------------------------ */

static char simdir[256];

static int sim_read(int line)
{
    char p[300], b[8] = {0};
    snprintf(p, sizeof p, "%s/sim_gpio%d/value", simdir, line);
    int fd = open(p, O_RDONLY);
    if (fd < 0) return -1;
    ssize_t n = read(fd, b, sizeof b - 1);
    close(fd);
    return n > 0 ? atoi(b) : -1;
}

static void sim_pull(int line, int up)
{
    char p[300];
    snprintf(p, sizeof p, "%s/sim_gpio%d/pull", simdir, line);
    int fd = open(p, O_WRONLY);
    if (fd < 0) {
        perror(p);
        return;
    }
    const char *v = up ? "pull-up" : "pull-down";
    if (write(fd, v, strlen(v)) < 0) perror(p);
    close(fd);
}

static void gpio_cfg(hal_linux_gpio_config_t *cfg, const char *chip, int drdy)
{
    hal_linux_gpio_config_default(cfg);
    cfg->chip = chip;
    cfg->offset[HAL_GPIO_MOTOR_ENABLE] = 0;
    cfg->offset[HAL_GPIO_LED] = 1;
    cfg->offset[HAL_GPIO_MOTOR_FAULT] = 2;
    cfg->offset[HAL_GPIO_STOP_BUTTON] = 3;
    cfg->active_low[HAL_GPIO_LED] = 1;
    cfg->active_low[HAL_GPIO_STOP_BUTTON] = 1;
    cfg->drdy_offset = drdy ? 4 : HAL_LINUX_GPIO_NONE;
}

static int gpio_test(const char *chip)
{
    hal_linux_gpio_config_t cfg;
    hal_linux_gpio_t g;
    gpio_cfg(&cfg, "/dev/nosuchgpiochip", 1);
    CHECK(hal_linux_gpio_open(&g, &cfg) == HAL_E_NODEV, "missing chip -> HAL_E_NODEV");
    gpio_cfg(&cfg, chip, 1);
    cfg.offset[HAL_GPIO_LED] = 0;
    CHECK(hal_linux_gpio_open(&g, &cfg) == HAL_E_PARAM, "line used twice -> HAL_E_PARAM");
    gpio_cfg(&cfg, chip, 1);
    cfg.drdy_offset = 99;
    CHECK(hal_linux_gpio_open(&g, &cfg) != HAL_OK, "offset beyond the chip refused");
    gpio_cfg(&cfg, chip, 1);
    sim_pull(2, 0);
    sim_pull(3, 1); /* stop button released: active low, line high */
    sim_pull(4, 0);
    CHECK(hal_linux_gpio_open(&g, &cfg) == HAL_OK, "request 5 lines of %s", chip);
    if (g_fail) return 1;
    hal_gpio_t h;
    hal_linux_gpio_hal(&g, &h);
    CHECK(sim_read(0) == 0, "motor enable starts low");
    CHECK(h.write(h.ctx, HAL_GPIO_MOTOR_ENABLE, 1) == HAL_OK && sim_read(0) == 1, "enable on drives the line high");
    hal_linux_gpio_force_enable_off(&g);
    CHECK(sim_read(0) == 0, "signal-safe force-off drives it low");
    CHECK(h.write(h.ctx, HAL_GPIO_LED, 1) == HAL_OK && sim_read(1) == 0, "active-low LED on drives the line low");
    CHECK(h.write(h.ctx, HAL_GPIO_MOTOR_FAULT, 1) == HAL_E_PARAM, "writing an input refused");
    int v = -1;
    CHECK(h.read(h.ctx, HAL_GPIO_MOTOR_FAULT, &v) == HAL_OK && v == 0, "fault input reads 0 when pulled down");
    sim_pull(2, 1);
    CHECK(h.read(h.ctx, HAL_GPIO_MOTOR_FAULT, &v) == HAL_OK && v == 1, "fault input reads 1 when pulled up");
    CHECK(h.read(h.ctx, HAL_GPIO_STOP_BUTTON, &v) == HAL_OK && v == 0, "active-low stop button released reads 0");
    sim_pull(3, 0);
    CHECK(h.read(h.ctx, HAL_GPIO_STOP_BUTTON, &v) == HAL_OK && v == 1, "stop button pressed (line low) reads 1");
    sim_pull(2, 0);
    sim_pull(3, 1);
    /* Data-ready edges: 5 rising edges queued, then read at once. */
    uint32_t n = 0;
    for (int i = 0; i < 5; i++) {
        sim_pull(4, 1);
        sim_pull(4, 0);
    }
    CHECK(hal_linux_gpio_wait_edge(&g, 100000, &n) == HAL_OK && n == 5, "5 rising edges counted (%u), falling ignored",
          n);
    double t0 = now_s();
    hal_status_t st = hal_linux_gpio_wait_edge(&g, 50000, &n);
    double dt = now_s() - t0;
    CHECK(st == HAL_E_TIMEOUT && n == 0 && dt >= 0.045 && dt < 1.0,
          "no edge: HAL_E_TIMEOUT after %.1f ms (bound 50 ms)", dt * 1e3);
    hal_linux_gpio_close(&g);
    return g_fail ? 1 : 0;
}

/* ---- real-time loop ---------------------------------------------------- */

static volatile int drive_run;
static long drive_period_us;
static volatile long drive_edges;

static void *drive_thread(void *arg)
{
    (void)arg;
    int64_t next = hal_linux_monotonic_ns();
    while (drive_run) {
        next += drive_period_us * 1000;
        struct timespec ts = {.tv_sec = (time_t)(next / 1000000000), .tv_nsec = (long)(next % 1000000000)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        sim_pull(4, 1);
        drive_edges++;
        sim_pull(4, 0);
    }
    return NULL;
}

static int rt_test(float rate, float seconds, const char *chip)
{
    hal_linux_rt_config_t cfg;
    hal_linux_rt_t rt;
    hal_clock_t clk;
    hal_linux_gpio_t g;
    hal_linux_rt_config_default(&cfg);
    cfg.rate_hz = 0.0f;
    CHECK(hal_linux_rt_start(&rt, &cfg, &clk) == HAL_E_PARAM, "rate 0 refused");
    hal_linux_rt_config_default(&cfg);
    cfg.rate_hz = rate;
    pthread_t th;
    if (chip) {
        hal_linux_gpio_config_t gc;
        gpio_cfg(&gc, chip, 1);
        CHECK(hal_linux_gpio_open(&g, &gc) == HAL_OK, "gpio open");
        cfg.drdy = &g;
        cfg.priority = 0;             /* the driver thread must not be starved on one CPU */
        cfg.drdy_timeout_us = 200000; /* the TCG VM stalls for tens of ms at times */
        drive_period_us = (long)(1e6f / rate);
        drive_run = 1;
        pthread_create(&th, NULL, drive_thread, NULL);
    }
    CHECK(hal_linux_rt_start(&rt, &cfg, &clk) == HAL_OK, "start loop at %.0f Hz (SCHED_FIFO %s, mlockall %s)",
          (double)rate, rt.fifo_active ? "on" : "off", rt.memory_locked ? "on" : "off");
    long ticks = (long)(rate * seconds);
    double t0 = now_s();
    uint32_t missed_total = 0, m;
    hal_status_t st = HAL_OK;
    for (long i = 0; i < ticks && st == HAL_OK; i++) {
        st = clk.wait_tick(clk.ctx, &m);
        missed_total += m;
    }
    double dt = now_s() - t0;
    double steps = (double)rt.ticks + (double)missed_total;
    printf("figure rt_loop: %s, %u ticks + %u missed in %.3f s, mean period %.1f us (nominal %.1f us)\n",
           chip ? "data-ready paced" : "deadline paced", rt.ticks, missed_total, dt, dt / steps * 1e6,
           1e6 / (double)rate);
    CHECK(st == HAL_OK, "every wait_tick returned HAL_OK");
    CHECK(rt.overruns == missed_total, "overruns counted (%u)", rt.overruns);
    /* Deadline paced: the timer counts every expiration, the missed ones
     * included, so the mean period holds however loaded the machine is.
     * Data-ready paced: the period is the edges' (a thread of this test that
     * sleeps between them and runs late on a loaded machine), so what must
     * hold is one tick per edge, below, not the nominal period. */
    if (!chip)
        CHECK(dt / steps > 0.9 / (double)rate && dt / steps < 1.1 / (double)rate,
              "mean tick period within 10%% of nominal");
    if (chip) {
        drive_run = 0;
        pthread_join(th, NULL);
        long edges = drive_edges;
        CHECK(labs(edges - (long)steps) <= 2, "one tick per data-ready edge (%ld edges, %.0f ticks+missed)", edges,
              steps);
        uint32_t n;
        hal_linux_gpio_wait_edge(&g, 1000, &n); /* drain */
        double t1 = now_s();
        st = clk.wait_tick(clk.ctx, &m);
        CHECK(st == HAL_E_TIMEOUT, "without edges wait_tick times out (%.1f ms, bound %u us)", (now_s() - t1) * 1e3,
              rt.drdy_timeout_us);
        hal_linux_gpio_close(&g);
    }
    return g_fail ? 1 : 0;
}

static void make_pwm_dir(const char *dir);
static long readnum(const char *dir, int ch, const char *attr);

/* ---- software watchdog ---------------------------------------------- */

static int wdog_test(const char *chip, const char *pwmdir)
{
    hal_linux_gpio_config_t gc;
    gpio_cfg(&gc, chip, 0);
    make_pwm_dir(pwmdir);
    pid_t pid = fork();
    if (pid == 0) {
        hal_linux_gpio_t g;
        hal_gpio_t h;
        hal_linux_wdog_t w;
        hal_watchdog_t wd;
        hal_linux_pwm_config_t pc;
        hal_linux_pwm_t pw;
        if (hal_linux_gpio_open(&g, &gc) != HAL_OK) _exit(10);
        hal_linux_gpio_hal(&g, &h);
        hal_linux_pwm_config_default(&pc);
        pc.root = pwmdir;
        pc.gate = &h;
        if (hal_linux_pwm_open(&pw, &pc) != HAL_OK) _exit(14);
        hal_motor_t m;
        hal_linux_pwm_hal(&pw, &m);
        const float d[2] = {0.5f, -0.5f};
        if (m.enable(m.ctx, 1) != HAL_OK || m.set(m.ctx, d) != HAL_OK) _exit(15);
        hal_linux_wdog_hal(&w, &pw, &g, &wd);
        if (wd.start(wd.ctx, 0) != HAL_E_PARAM) _exit(11);
        if (wd.start(wd.ctx, 100) != HAL_OK) _exit(12);
        for (int i = 0; i < 10; i++) { /* kicked: survives 0.5 s */
            struct timespec ts = {0, 50000000L};
            nanosleep(&ts, NULL);
            wd.kick(wd.ctx);
        }
        if (sim_read(0) != 1 || readnum(pwmdir, 0, "duty_cycle") != 25000 || readnum(pwmdir, 0, "enable") != 1)
            _exit(13);
        for (;;) { /* the loop stalls: no more kicks */
            pause();
        }
    }
    double t0 = now_s();
    int status = 0;
    waitpid(pid, &status, 0);
    double dt = now_s() - t0;
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 3, "stalled loop ended by the watchdog (exit %d)",
          WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    CHECK(dt >= 0.55 && dt < 2.0, "after the last kick + 100 ms (%.3f s in all, 0.5 s of kicks)", dt);
    CHECK(readnum(pwmdir, 0, "enable") == 0 && readnum(pwmdir, 3, "enable") == 0 &&
              readnum(pwmdir, 0, "duty_cycle") == 0 && readnum(pwmdir, 3, "duty_cycle") == 0,
          "the handler forced every PWM channel to duty 0 and disabled "
          "(the enable line's force-off is checked in the gpio test)");
    return g_fail ? 1 : 0;
}

/* ---- I2C ------------------------------------------------------------- */

static int i2c_test(const char *dev, unsigned addr)
{
    hal_linux_i2c_t b;
    hal_bus_t h;
    CHECK(hal_linux_i2c_open(&b, dev, 0x80) == HAL_E_PARAM, "address 0x80 refused");
    CHECK(hal_linux_i2c_open(&b, "/dev/i2c-99", 0x68) == HAL_E_NODEV, "missing adapter -> HAL_E_NODEV");
    CHECK(hal_linux_i2c_open(&b, dev, (uint16_t)addr) == HAL_OK, "open %s at 0x%02x (%s)", dev, addr,
          b.smbus_only ? "SMBus I2C-block" : "I2C_RDWR");
    if (g_fail) return 1;
    hal_linux_i2c_hal(&b, &h);
    uint8_t w[40], r[40];
    for (int i = 0; i < 40; i++) w[i] = (uint8_t)(0x30 + 7 * i);
    CHECK(h.write(h.ctx, 0x10, w, 40, 10000) == HAL_OK, "write 40 registers from 0x10");
    memset(r, 0, sizeof r);
    CHECK(h.read(h.ctx, 0x10, r, 40, 10000) == HAL_OK && memcmp(r, w, 40) == 0, "read them back");
    CHECK(h.read(h.ctx, 0x15, r, 3, 10000) == HAL_OK && r[0] == w[5] && r[2] == w[7], "read from the middle");
    CHECK(h.read(h.ctx, 0x10, r, 0, 10000) == HAL_E_PARAM, "zero-length read refused");
    hal_linux_i2c_close(&b);
    hal_linux_i2c_t nb;
    if (hal_linux_i2c_open(&nb, dev, 0x50) == HAL_OK) {
        hal_linux_i2c_hal(&nb, &h);
        hal_status_t st = h.read(h.ctx, 0x00, r, 1, 10000);
        CHECK(st != HAL_OK && nb.errors == 1, "no device at 0x50: error %d, counted", st);
        hal_linux_i2c_close(&nb);
    }
    return g_fail ? 1 : 0;
}

/* ---- PWM on a folder ------------------------------------------------- */

static void mkfile(const char *p, const char *v)
{
    FILE *f = fopen(p, "w");
    if (f) {
        fputs(v, f);
        fclose(f);
    }
}

static long readnum(const char *dir, int ch, const char *attr)
{
    char p[600], b[32] = {0};
    snprintf(p, sizeof p, "%s/pwmchip0/pwm%d/%s", dir, ch, attr);
    FILE *f = fopen(p, "r");
    if (!f) return -1;
    if (!fgets(b, sizeof b, f)) b[0] = 0;
    fclose(f);
    if (strcmp(b, "normal") == 0) return 100;
    if (strcmp(b, "inversed") == 0) return 101;
    return strtol(b, NULL, 10);
}

static int pwm_gate_value = -1;
static hal_status_t fake_gate_write(void *ctx, hal_gpio_line_t l, int v)
{
    (void)ctx;
    if (l == HAL_GPIO_MOTOR_ENABLE) pwm_gate_value = v;
    return HAL_OK;
}

static void make_pwm_dir(const char *dir)
{
    char p[600];
    snprintf(p, sizeof p, "%s/pwmchip0", dir);
    mkdir(dir, 0755);
    mkdir(p, 0755);
    for (int ch = 0; ch < 4; ch++) {
        snprintf(p, sizeof p, "%s/pwmchip0/pwm%d", dir, ch);
        mkdir(p, 0755);
        const char *attr[] = {"period", "duty_cycle", "enable", "polarity"};
        const char *init[] = {"1000", "777", "1", "normal"};
        for (int a = 0; a < 4; a++) {
            snprintf(p, sizeof p, "%s/pwmchip0/pwm%d/%s", dir, ch, attr[a]);
            mkfile(p, init[a]);
        }
    }
}

static int pwm_test(const char *dir)
{
    make_pwm_dir(dir);
    hal_linux_pwm_config_t cfg;
    hal_linux_pwm_t pw;
    hal_gpio_t gate = {.write = fake_gate_write};
    hal_linux_pwm_config_default(&cfg);
    cfg.root = dir;
    cfg.channel[1] = 0;
    CHECK(hal_linux_pwm_open(&pw, &cfg) == HAL_E_PARAM, "channel used twice refused");
    hal_linux_pwm_config_default(&cfg);
    cfg.root = dir;
    cfg.chip = 7;
    CHECK(hal_linux_pwm_open(&pw, &cfg) == HAL_E_NODEV, "missing pwmchip7 -> HAL_E_NODEV");
    hal_linux_pwm_config_default(&cfg);
    cfg.root = dir;
    cfg.period_ns = 40000;
    cfg.gate = &gate;
    CHECK(hal_linux_pwm_open(&pw, &cfg) == HAL_OK, "open 4 channels under %s", dir);
    if (g_fail) return 1;
    hal_motor_t m;
    hal_linux_pwm_hal(&pw, &m);
    CHECK(readnum(dir, 0, "period") == 40000 && readnum(dir, 3, "period") == 40000, "period written");
    CHECK(readnum(dir, 0, "duty_cycle") == 0 && readnum(dir, 2, "enable") == 0 && pwm_gate_value == 0,
          "starts disabled, duty 0, gate off");
    CHECK(readnum(dir, 1, "polarity") == 100, "polarity normal");
    float d[2] = {0.5f, -0.25f};
    m.set(m.ctx, d);
    CHECK(readnum(dir, 0, "duty_cycle") == 0, "set while disabled drives nothing");
    CHECK(m.enable(m.ctx, 1) == HAL_OK && readnum(dir, 0, "enable") == 1 && readnum(dir, 3, "enable") == 1 &&
              pwm_gate_value == 1,
          "enable: PWM enabled, gate on");
    CHECK(m.set(m.ctx, d) == HAL_OK, "set +0.5 / -0.25");
    CHECK(readnum(dir, 0, "duty_cycle") == 20000 && readnum(dir, 1, "duty_cycle") == 0 &&
              readnum(dir, 2, "duty_cycle") == 0 && readnum(dir, 3, "duty_cycle") == 10000,
          "left forward 20000 ns, right reverse 10000 ns");
    d[0] = -3.0f;
    d[1] = 2.0f;
    m.set(m.ctx, d);
    CHECK(readnum(dir, 0, "duty_cycle") == 0 && readnum(dir, 1, "duty_cycle") == 40000 &&
              readnum(dir, 2, "duty_cycle") == 40000 && readnum(dir, 3, "duty_cycle") == 0,
          "out of range clamped to full duty");
    d[0] = 0.0f / 0.0f;
    CHECK(m.set(m.ctx, d) == HAL_E_PARAM && readnum(dir, 1, "duty_cycle") == 0, "NaN refused, that wheel undriven");
    CHECK(m.enable(m.ctx, 0) == HAL_OK && pwm_gate_value == 0 && readnum(dir, 2, "duty_cycle") == 0 &&
              readnum(dir, 2, "enable") == 0,
          "disable: gate off, duty 0, PWM disabled");
    m.enable(m.ctx, 1);
    d[0] = d[1] = 0.9f;
    m.set(m.ctx, d);
    hal_linux_pwm_force_off(&pw);
    CHECK(readnum(dir, 0, "duty_cycle") == 0 && readnum(dir, 0, "enable") == 0 && readnum(dir, 2, "duty_cycle") == 0,
          "signal-safe force-off zeroes duty and disables");
    hal_linux_pwm_close(&pw);
    return g_fail ? 1 : 0;
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (argc >= 4 && strcmp(argv[1], "can-burst") == 0) return can_burst(argv[2], atol(argv[3]));
    if (argc >= 3 && strcmp(argv[1], "can-errors") == 0) return can_errors(argv[2]);
    if (argc >= 3 && strcmp(argv[1], "can-filter") == 0) return can_filter(argv[2]);
    if (argc >= 2 && strcmp(argv[1], "can-filter-table") == 0) return can_filter_table();
    if (argc >= 4 && strcmp(argv[1], "gpio") == 0) {
        snprintf(simdir, sizeof simdir, "%s", argv[3]);
        return gpio_test(argv[2]);
    }
    if (argc >= 4 && strcmp(argv[1], "rt") == 0) {
        if (argc >= 6) snprintf(simdir, sizeof simdir, "%s", argv[5]);
        return rt_test(strtof(argv[2], NULL), strtof(argv[3], NULL), argc >= 6 ? argv[4] : NULL);
    }
    if (argc >= 4 && strcmp(argv[1], "wdog") == 0) {
        snprintf(simdir, sizeof simdir, "%s", argv[3]);
        return wdog_test(argv[2], "/tmp/pwmwd");
    }
    if (argc >= 4 && strcmp(argv[1], "rt-nopriv") == 0) {
        if (setresgid(65534, 65534, 65534) != 0 || setresuid(65534, 65534, 65534) != 0) {
            perror("dropping privileges");
            return 1;
        }
        hal_linux_rt_config_t cfg;
        hal_linux_rt_t rt;
        hal_clock_t clk;
        hal_linux_rt_config_default(&cfg);
        cfg.rate_hz = strtof(argv[2], NULL);
        CHECK(hal_linux_rt_start(&rt, &cfg, &clk) == HAL_OK && rt.fifo_active == 0,
              "unprivileged: SCHED_FIFO refused, falls back with a warning (fifo %u)", rt.fifo_active);
        long n = (long)(cfg.rate_hz * strtof(argv[3], NULL));
        uint32_t m, missed = 0;
        double t0 = now_s();
        for (long i = 0; i < n; i++) {
            if (clk.wait_tick(clk.ctx, &m) != HAL_OK) {
                CHECK(0, "wait_tick failed");
                break;
            }
            missed += m;
        }
        double dt = now_s() - t0;
        CHECK(dt > 0.9 * (double)(n + (long)missed) / (double)cfg.rate_hz &&
                  dt < 1.5 * (double)(n + (long)missed) / (double)cfg.rate_hz,
              "loop still paced: %ld ticks + %u missed in %.3f s", n, missed, dt);
        return g_fail ? 1 : 0;
    }
    if (argc >= 4 && strcmp(argv[1], "i2c") == 0) return i2c_test(argv[2], (unsigned)strtoul(argv[3], NULL, 0));
    if (argc >= 3 && strcmp(argv[1], "pwm") == 0) return pwm_test(argv[2]);
    fprintf(stderr,
            "usage: %s can-burst IF N | can-errors IF | can-filter IF | can-filter-table | gpio CHIP SIMDIR | rt RATE "
            "SECONDS [CHIP SIMDIR] | "
            "i2c DEV ADDR | pwm DIR\n",
            argv[0]);
    return 2;
}
