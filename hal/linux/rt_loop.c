/* SPDX-License-Identifier: Apache-2.0 */
/* rt_loop.c — the fixed-rate loop clock and a software watchdog (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"

#define NS_PER_S 1000000000LL

int64_t hal_linux_monotonic_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * NS_PER_S + ts.tv_nsec;
}

void hal_linux_rt_config_default(hal_linux_rt_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->rate_hz = 500.0f;
    cfg->priority = 80;
    cfg->lock_memory = 1;
}

/* Touches stack pages now so no page fault happens in the loop. */
static void prefault_stack(void)
{
    volatile unsigned char buf[64 * 1024];
    for (size_t i = 0; i < sizeof buf; i += 4096) {
        buf[i] = 0;
    }
}

hal_status_t hal_linux_rt_start(hal_linux_rt_t *rt, const hal_linux_rt_config_t *cfg, hal_clock_t *out)
{
    if (rt == NULL || cfg == NULL || out == NULL || !(cfg->rate_hz >= 1.0f && cfg->rate_hz <= 10000.0f) ||
        cfg->priority < 0 || cfg->priority > 99) {
        fprintf(stderr, "hal_linux_rt_start: bad argument (rate 1..10000 Hz, priority 0..99)\n");
        return HAL_E_PARAM;
    }
    memset(rt, 0, sizeof *rt);
    rt->period_ns = (int64_t)(1e9f / cfg->rate_hz + 0.5f);
    rt->drdy = cfg->drdy;
    rt->drdy_timeout_us = cfg->drdy_timeout_us ? cfg->drdy_timeout_us : (uint32_t)(3 * rt->period_ns / 1000);
    if (cfg->lock_memory) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            rt->memory_locked = 1;
            prefault_stack();
        } else {
            fprintf(stderr, "hal_linux_rt_start: warning: mlockall: %s: page faults may delay the loop\n",
                    strerror(errno));
        }
    }
    if (cfg->priority > 0) {
        struct sched_param sp = {.sched_priority = cfg->priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            rt->fifo_active = 1;
        } else {
            fprintf(stderr,
                    "hal_linux_rt_start: warning: SCHED_FIFO priority %d: %s: running with normal "
                    "scheduling, deadlines may be missed\n",
                    cfg->priority, strerror(errno));
        }
    }
    out->now_us = hal_linux_now_us;
    out->wait_tick = hal_linux_rt_wait_tick;
    out->cycles = hal_linux_cycles;
    out->ctx = rt;
    return HAL_OK;
}

uint32_t hal_linux_now_us(void *ctx)
{
    (void)ctx;
    return (uint32_t)((uint64_t)hal_linux_monotonic_ns() / 1000u);
}

uint32_t hal_linux_cycles(void *ctx)
{
    (void)ctx;
    return (uint32_t)(uint64_t)hal_linux_monotonic_ns();
}

hal_status_t hal_linux_rt_wait_tick(void *ctx, uint32_t *missed)
{
    hal_linux_rt_t *rt = ctx;
    uint32_t m = 0;
    if (rt == NULL) {
        return HAL_E_PARAM;
    }
    if (missed) {
        *missed = 0;
    }
    if (rt->drdy != NULL) {
        uint32_t n = 0;
        hal_status_t st = hal_linux_gpio_wait_edge(rt->drdy, rt->drdy_timeout_us, &n);
        if (st != HAL_OK) {
            return st; /* HAL_E_TIMEOUT: data-ready lost */
        }
        m = n - 1; /* several edges since the last tick: samples were missed */
    } else {
        int64_t now = hal_linux_monotonic_ns();
        if (!rt->started) {
            rt->next_ns = now + rt->period_ns;
            rt->started = 1;
        } else if (now > rt->next_ns + rt->period_ns) {
            /* Late by more than a period: skip the ticks that passed. */
            int64_t late = (now - rt->next_ns) / rt->period_ns;
            m = (uint32_t)late;
            rt->next_ns += late * rt->period_ns;
        }
        struct timespec ts = {.tv_sec = (time_t)(rt->next_ns / NS_PER_S), .tv_nsec = (long)(rt->next_ns % NS_PER_S)};
        int r;
        int tries = 0;
        do { /* EINTR: retry (the deadline is absolute, so the bound holds) */
            r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        } while (r == EINTR && ++tries < 1000);
        if (r != 0 && r != EINTR) {
            return HAL_E_IO;
        }
        rt->next_ns += rt->period_ns;
    }
    rt->overruns += m;
    rt->ticks++;
    if (missed) {
        *missed = m;
    }
    return HAL_OK;
}

/* ---- software watchdog ----------------------------------------------- */

static hal_linux_wdog_t *volatile wdog_active;
static timer_t wdog_timer;

static void wdog_handler(int sig)
{
    (void)sig;
    hal_linux_wdog_t *w = wdog_active;
    if (w != NULL) {
        hal_linux_gpio_force_enable_off(w->gpio);
        hal_linux_pwm_force_off(w->pwm);
    }
    static const char msg[] = "upright: watchdog expired: motors forced off, exiting\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(3);
}

static void wdog_arm(const hal_linux_wdog_t *w)
{
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    its.it_value.tv_sec = (time_t)(w->timeout_ms / 1000u);
    its.it_value.tv_nsec = (long)(w->timeout_ms % 1000u) * 1000000L;
    timer_settime(wdog_timer, 0, &its, NULL);
}

static hal_status_t wdog_start(void *ctx, uint32_t timeout_ms)
{
    hal_linux_wdog_t *w = ctx;
    if (w == NULL || timeout_ms == 0 || timeout_ms > 60000u) {
        return HAL_E_PARAM;
    }
    if (w->started) {
        return HAL_OK; /* cannot be stopped or changed once started */
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = wdog_handler;
    sigemptyset(&sa.sa_mask);
    if (sigaction(SIGALRM, &sa, NULL) != 0) {
        return HAL_E_IO;
    }
    struct sigevent sev;
    memset(&sev, 0, sizeof sev);
    sev.sigev_notify = SIGEV_SIGNAL;
    sev.sigev_signo = SIGALRM;
    if (timer_create(CLOCK_MONOTONIC, &sev, &wdog_timer) != 0) {
        return HAL_E_IO;
    }
    w->timeout_ms = timeout_ms;
    wdog_active = w;
    w->started = 1;
    w->last_kick_ns = hal_linux_monotonic_ns();
    wdog_arm(w);
    return HAL_OK;
}

static void wdog_kick(void *ctx)
{
    hal_linux_wdog_t *w = ctx;
    if (w != NULL && w->started) {
        wdog_arm(w);
        int64_t now = hal_linux_monotonic_ns();
        if (now - w->last_kick_ns > w->max_gap_ns) {
            w->max_gap_ns = now - w->last_kick_ns;
        }
        w->last_kick_ns = now;
    }
}

static int wdog_caused_reset(void *ctx)
{
    (void)ctx;
    return 0; /* a watchdog exit ends the process: a restarted process cannot tell */
}

void hal_linux_wdog_hal(hal_linux_wdog_t *w, const hal_linux_pwm_t *pwm, const hal_linux_gpio_t *gpio,
                        hal_watchdog_t *out)
{
    memset(w, 0, sizeof *w);
    w->pwm = pwm;
    w->gpio = gpio;
    out->start = wdog_start;
    out->kick = wdog_kick;
    out->caused_reset = wdog_caused_reset;
    out->ctx = w;
}

void hal_linux_wdog_shutdown(hal_linux_wdog_t *w)
{
    if (w != NULL && w->started) {
        struct itimerspec its;
        memset(&its, 0, sizeof its);
        timer_settime(wdog_timer, 0, &its, NULL);
        w->started = 0;
        wdog_active = NULL;
    }
}
