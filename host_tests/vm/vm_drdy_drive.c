/* SPDX-License-Identifier: Apache-2.0 */
/*
 * vm_drdy_drive.c — drives the IMU data-ready line of the gpio-sim chip
 * (inside the test VM) like a sensor would, and optionally raises the
 * motor-driver fault line mid-run to time how fast the enable line drops.
 *
 * usage: vm_drdy_drive SIMDIR DRDY_LINE RATE_HZ EDGES [ENABLE_LINE FAULT_LINE]
 *   Produces EDGES rising edges on sim_gpio<DRDY_LINE> at RATE_HZ (absolute
 *   deadlines). With ENABLE_LINE/FAULT_LINE: once the enable line is high
 *   (the firmware balances), the fault line is pulled up half a period after
 *   an edge; the tool then polls the enable line and reports how many
 *   data-ready edges (= firmware steps) it stayed high.
 * Prints key=value lines: edges=, enable_seen=, fault_edge=, steps_to_off=,
 * off_after_us= (from the first edge after the fault). Exit 0, or 1 when the
 * enable line never went high or did not drop within 10 edges.
 */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static char dir[256];

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void sleep_until(int64_t t)
{
    struct timespec ts = {.tv_sec = (time_t)(t / 1000000000LL), .tv_nsec = (long)(t % 1000000000LL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
}

static int open_attr(int line, const char *attr, int flags)
{
    char p[320];
    snprintf(p, sizeof p, "%s/sim_gpio%d/%s", dir, line, attr);
    int fd = open(p, flags);
    if (fd < 0) {
        perror(p);
        exit(1);
    }
    return fd;
}

static void pull(int fd, int up)
{
    const char *v = up ? "pull-up" : "pull-down";
    if (pwrite(fd, v, strlen(v), 0) < 0) perror("pull");
}

static int value(int fd)
{
    char b[4] = {0};
    return pread(fd, b, 2, 0) > 0 && b[0] == '1';
}

int main(int argc, char **argv)
{
    if (argc != 5 && argc != 7) {
        fprintf(stderr, "usage: %s SIMDIR DRDY_LINE RATE_HZ EDGES [ENABLE_LINE FAULT_LINE]\n", argv[0]);
        return 2;
    }
    snprintf(dir, sizeof dir, "%s", argv[1]);
    int drdy = atoi(argv[2]);
    double rate = atof(argv[3]);
    long edges = atol(argv[4]);
    int with_fault = argc == 7;
    int fd_drdy = open_attr(drdy, "pull", O_WRONLY);
    int fd_en = with_fault ? open_attr(atoi(argv[5]), "value", O_RDONLY) : -1;
    int fd_fault = with_fault ? open_attr(atoi(argv[6]), "pull", O_WRONLY) : -1;
    if (with_fault) pull(fd_fault, 0);
    pull(fd_drdy, 0);
    int64_t period = (int64_t)(1e9 / rate), t = now_ns() + period;
    long fault_edge = -1, off_edge = -1, enable_seen = -1;
    int64_t fault_first_edge_ns = 0, off_ns = 0;
    long k;
    for (k = 0; k < edges; k++, t += period) {
        sleep_until(t);
        pull(fd_drdy, 1);
        pull(fd_drdy, 0);
        int64_t edge_ns = now_ns();
        if (!with_fault || off_edge >= 0) continue;
        if (fault_edge >= 0 && k == fault_edge + 1) fault_first_edge_ns = edge_ns;
        /* Between this edge and the next: watch the enable line. */
        int64_t half = t + period / 2;
        if (fault_edge < 0) {
            sleep_until(half);
            if (value(fd_en)) {
                if (enable_seen < 0) enable_seen = k;
                if (k >= enable_seen + 20) { /* balancing for 20 steps: raise the fault now */
                    pull(fd_fault, 1);
                    fault_edge = k;
                }
            }
        } else {
            /* Poll until shortly before the next edge; at least once, even
             * when this process runs late (the VM stalls at times). */
            do {
                if (!value(fd_en)) {
                    off_edge = k;
                    off_ns = now_ns();
                    break;
                }
            } while (now_ns() < t + period - period / 10);
            if (off_edge < 0 && k > fault_edge + 10) break;
        }
    }
    printf("edges=%ld\nrate_hz=%.1f\n", k, rate);
    if (with_fault) {
        printf("enable_seen=%ld\nfault_edge=%ld\nsteps_to_off=%ld\noff_after_us=%.0f\n", enable_seen, fault_edge,
               off_edge >= 0 ? off_edge - fault_edge : -1L,
               off_edge >= 0 ? (double)(off_ns - fault_first_edge_ns) / 1e3 : -1.0);
        return (enable_seen >= 0 && off_edge >= 0) ? 0 : 1;
    }
    return 0;
}
