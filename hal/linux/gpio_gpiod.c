/* SPDX-License-Identifier: Apache-2.0 */
/* gpio_gpiod.c — hal_gpio_t and the data-ready edge on libgpiod v2 (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <gpiod.h>
#include <linux/gpio.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>

#include "hal_linux.h"

static const char *const line_names[HAL_GPIO_NUM_LINES] = {"motor-enable", "led", "motor-fault", "stop-button"};

static int is_output(int line)
{
    return line == HAL_GPIO_MOTOR_ENABLE || line == HAL_GPIO_LED;
}

void hal_linux_gpio_config_default(hal_linux_gpio_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->chip = "/dev/gpiochip0";
    for (int i = 0; i < HAL_GPIO_NUM_LINES; i++) {
        cfg->offset[i] = HAL_LINUX_GPIO_NONE;
    }
    cfg->drdy_offset = HAL_LINUX_GPIO_NONE;
    cfg->consumer = "upright";
}

static hal_status_t gpio_fail(hal_linux_gpio_t *g, const char *what, hal_status_t st)
{
    fprintf(stderr, "hal_linux_gpio_open: %s: %s\n", what, strerror(errno));
    hal_linux_gpio_close(g);
    return st;
}

/* Offsets: each at most once, 0..511 or NONE. */
static hal_status_t check_offsets(const hal_linux_gpio_config_t *cfg)
{
    int all[HAL_GPIO_NUM_LINES + 1];
    for (int i = 0; i <= HAL_GPIO_NUM_LINES; i++) {
        all[i] = i < HAL_GPIO_NUM_LINES ? cfg->offset[i] : cfg->drdy_offset;
        if (all[i] < HAL_LINUX_GPIO_NONE || all[i] > 511) {
            fprintf(stderr, "hal_linux_gpio_open: line offset %d out of range 0..511\n", all[i]);
            return HAL_E_PARAM;
        }
        for (int j = 0; j < i; j++) {
            if (all[i] >= 0 && all[i] == all[j]) {
                fprintf(stderr, "hal_linux_gpio_open: line offset %d used twice\n", all[i]);
                return HAL_E_PARAM;
            }
        }
    }
    return HAL_OK;
}

/* The settings of every configured line into lc (outputs start inactive;
 * the data-ready line with edge detection on the monotonic clock, and its
 * event buffer); *n_lines counts them. */
static hal_status_t add_lines(hal_linux_gpio_t *g, const hal_linux_gpio_config_t *cfg, struct gpiod_line_config *lc,
                              struct gpiod_line_settings *ls, unsigned int *n_lines)
{
    for (int i = 0; i < HAL_GPIO_NUM_LINES; i++) {
        if (cfg->offset[i] < 0) {
            continue;
        }
        gpiod_line_settings_reset(ls);
        if (is_output(i)) {
            gpiod_line_settings_set_direction(ls, GPIOD_LINE_DIRECTION_OUTPUT);
            gpiod_line_settings_set_output_value(ls, GPIOD_LINE_VALUE_INACTIVE);
        } else {
            gpiod_line_settings_set_direction(ls, GPIOD_LINE_DIRECTION_INPUT);
        }
        gpiod_line_settings_set_active_low(ls, cfg->active_low[i] != 0);
        unsigned int off = (unsigned int)cfg->offset[i];
        if (gpiod_line_config_add_line_settings(lc, &off, 1, ls) != 0) {
            fprintf(stderr, "hal_linux_gpio_open: line %u (%s): %s\n", off, line_names[i], strerror(errno));
            return HAL_E_PARAM;
        }
        (*n_lines)++;
    }
    if (cfg->drdy_offset >= 0) {
        gpiod_line_settings_reset(ls);
        gpiod_line_settings_set_direction(ls, GPIOD_LINE_DIRECTION_INPUT);
        gpiod_line_settings_set_edge_detection(ls,
                                               cfg->drdy_falling ? GPIOD_LINE_EDGE_FALLING : GPIOD_LINE_EDGE_RISING);
        gpiod_line_settings_set_event_clock(ls, GPIOD_LINE_CLOCK_MONOTONIC);
        unsigned int off = (unsigned int)cfg->drdy_offset;
        if (gpiod_line_config_add_line_settings(lc, &off, 1, ls) != 0) {
            return HAL_E_PARAM;
        }
        (*n_lines)++;
        g->events = gpiod_edge_event_buffer_new(HAL_LINUX_GPIO_EVENT_BUF);
        if (g->events == NULL) {
            return HAL_E_IO;
        }
    }
    return HAL_OK;
}

/* Requests the n_lines lines of lc; then the position of the enable line
 * in the request, for the signal-safe off. */
static hal_status_t request_lines(hal_linux_gpio_t *g, const hal_linux_gpio_config_t *cfg, struct gpiod_line_config *lc,
                                  struct gpiod_request_config *rc, unsigned int n_lines)
{
    gpiod_request_config_set_consumer(rc, cfg->consumer ? cfg->consumer : "upright");
    gpiod_request_config_set_event_buffer_size(rc, 64);
    g->req = gpiod_chip_request_lines(g->chip, rc, lc);
    if (g->req == NULL) {
        fprintf(stderr, "hal_linux_gpio_open: requesting %u lines of %s: %s\n", n_lines, cfg->chip, strerror(errno));
        return errno == EBUSY ? HAL_E_NODEV : (errno == EINVAL ? HAL_E_PARAM : HAL_E_IO);
    }
    if (cfg->offset[HAL_GPIO_MOTOR_ENABLE] >= 0) {
        unsigned int offs[HAL_GPIO_NUM_LINES + 1];
        size_t k = gpiod_line_request_get_requested_offsets(g->req, offs, HAL_GPIO_NUM_LINES + 1);
        for (size_t i = 0; i < k; i++) {
            if (offs[i] == (unsigned int)cfg->offset[HAL_GPIO_MOTOR_ENABLE]) {
                g->enable_index = (int)i;
            }
        }
    }
    return HAL_OK;
}

hal_status_t hal_linux_gpio_open(hal_linux_gpio_t *g, const hal_linux_gpio_config_t *cfg)
{
    if (g == NULL || cfg == NULL || cfg->chip == NULL) {
        fprintf(stderr, "hal_linux_gpio_open: bad argument\n");
        return HAL_E_PARAM;
    }
    memset(g, 0, sizeof *g);
    g->enable_index = -1;
    g->drdy_offset = HAL_LINUX_GPIO_NONE;
    if (check_offsets(cfg) != HAL_OK) {
        return HAL_E_PARAM;
    }
    for (int i = 0; i < HAL_GPIO_NUM_LINES; i++) {
        g->offset[i] = cfg->offset[i];
    }
    g->drdy_offset = cfg->drdy_offset;

    g->chip = gpiod_chip_open(cfg->chip);
    if (g->chip == NULL) {
        return gpio_fail(g, cfg->chip, errno == ENOENT ? HAL_E_NODEV : HAL_E_IO);
    }
    struct gpiod_line_config *lc = gpiod_line_config_new();
    struct gpiod_line_settings *ls = gpiod_line_settings_new();
    struct gpiod_request_config *rc = gpiod_request_config_new();
    hal_status_t st = HAL_E_IO;
    unsigned int n_lines = 0;
    if (lc != NULL && ls != NULL && rc != NULL) {
        st = add_lines(g, cfg, lc, ls, &n_lines);
    }
    if (st == HAL_OK && n_lines == 0) {
        fprintf(stderr, "hal_linux_gpio_open: no line configured\n");
        st = HAL_E_PARAM;
    }
    if (st == HAL_OK) {
        st = request_lines(g, cfg, lc, rc, n_lines);
    }
    if (lc) gpiod_line_config_free(lc);
    if (ls) gpiod_line_settings_free(ls);
    if (rc) gpiod_request_config_free(rc);
    if (st != HAL_OK) {
        hal_linux_gpio_close(g);
    }
    return st;
}

void hal_linux_gpio_hal(hal_linux_gpio_t *g, hal_gpio_t *out)
{
    out->write = hal_linux_gpio_write;
    out->read = hal_linux_gpio_read;
    out->ctx = g;
}

void hal_linux_gpio_close(hal_linux_gpio_t *g)
{
    if (g == NULL) {
        return;
    }
    if (g->req) {
        gpiod_line_request_release(g->req);
        g->req = NULL;
    }
    if (g->events) {
        gpiod_edge_event_buffer_free(g->events);
        g->events = NULL;
    }
    if (g->chip) {
        gpiod_chip_close(g->chip);
        g->chip = NULL;
    }
    g->enable_index = -1;
}

hal_status_t hal_linux_gpio_write(void *ctx, hal_gpio_line_t line, int value)
{
    hal_linux_gpio_t *g = ctx;
    if (g == NULL || (int)line < 0 || line >= HAL_GPIO_NUM_LINES || !is_output((int)line)) {
        return HAL_E_PARAM;
    }
    if (g->req == NULL || g->offset[line] < 0) {
        return HAL_E_NODEV;
    }
    if (gpiod_line_request_set_value(g->req, (unsigned int)g->offset[line],
                                     value ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE) != 0) {
        return HAL_E_IO;
    }
    return HAL_OK;
}

hal_status_t hal_linux_gpio_read(void *ctx, hal_gpio_line_t line, int *value)
{
    hal_linux_gpio_t *g = ctx;
    if (g == NULL || value == NULL || (int)line < 0 || line >= HAL_GPIO_NUM_LINES) {
        return HAL_E_PARAM;
    }
    if (g->req == NULL || g->offset[line] < 0) {
        return HAL_E_NODEV;
    }
    enum gpiod_line_value v = gpiod_line_request_get_value(g->req, (unsigned int)g->offset[line]);
    if (v == GPIOD_LINE_VALUE_ERROR) {
        return HAL_E_IO;
    }
    *value = v == GPIOD_LINE_VALUE_ACTIVE ? 1 : 0;
    return HAL_OK;
}

hal_status_t hal_linux_gpio_wait_edge(hal_linux_gpio_t *g, uint32_t timeout_us, uint32_t *n)
{
    if (g == NULL || n == NULL) {
        return HAL_E_PARAM;
    }
    *n = 0;
    if (g->req == NULL || g->drdy_offset < 0 || g->events == NULL) {
        return HAL_E_NODEV;
    }
    int64_t timeout_ns = (int64_t)timeout_us * 1000;
    int64_t deadline = hal_linux_monotonic_ns() + timeout_ns;
    int eintr = 0;
    /* Bounded: one wait (retried on signals until the deadline), then
     * drain what is queued (at most 4 buffers). */
    for (int round = 0; round < 4; round++) {
        int64_t left = round == 0 ? deadline - hal_linux_monotonic_ns() : 0;
        int r = gpiod_line_request_wait_edge_events(g->req, left > 0 ? left : 0);
        if (r < 0 && errno == EINTR && round == 0 && ++eintr < 100) {
            round--; /* a signal interrupted the wait: wait the rest */
            continue;
        }
        if (r < 0) {
            return errno == EINTR ? (*n ? HAL_OK : HAL_E_TIMEOUT) : HAL_E_IO;
        }
        if (r == 0) {
            break;
        }
        int k = gpiod_line_request_read_edge_events(g->req, g->events, HAL_LINUX_GPIO_EVENT_BUF);
        if (k < 0) {
            return HAL_E_IO;
        }
        for (int i = 0; i < k; i++) {
            struct gpiod_edge_event *ev = gpiod_edge_event_buffer_get_event(g->events, (unsigned long)i);
            if (ev != NULL && gpiod_edge_event_get_line_offset(ev) == (unsigned int)g->drdy_offset) {
                (*n)++;
                g->last_edge_ns = (uint64_t)gpiod_edge_event_get_timestamp_ns(ev);
            }
        }
        if (k < HAL_LINUX_GPIO_EVENT_BUF) {
            break;
        }
    }
    g->edges += *n;
    return *n ? HAL_OK : HAL_E_TIMEOUT;
}

void hal_linux_gpio_force_enable_off(const hal_linux_gpio_t *g)
{
    if (g == NULL || g->req == NULL || g->enable_index < 0) {
        return;
    }
    struct gpio_v2_line_values v;
    memset(&v, 0, sizeof v);
    v.mask = 1ULL << g->enable_index;
    v.bits = 0; /* logical inactive: the kernel applies active-low */
    (void)ioctl(gpiod_line_request_get_fd(g->req), GPIO_V2_LINE_SET_VALUES_IOCTL, &v);
}
