/* SPDX-License-Identifier: Apache-2.0 */
/* hall_gpiod.c — wheel hall sensors on libgpiod v2 edge events (see hal_linux.h). */
#define _GNU_SOURCE
#include <errno.h>
#include <gpiod.h>
#include <stdio.h>
#include <string.h>

#include "hal_linux.h"

void hal_linux_hall_config_default(hal_linux_hall_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->chip = "/dev/gpiochip0";
    for (int w = 0; w < 2; w++) {
        for (int k = 0; k < 3; k++) cfg->offset[w][k] = HAL_LINUX_GPIO_NONE;
    }
    hall_speed_config_t hc;
    hall_speed_config_default(&hc);
    cfg->counts_per_rev = hc.counts_per_rev;
    cfg->window_us = hc.window_us;
    cfg->timeout_us = hc.timeout_us;
    cfg->consumer = "upright-hall";
}

/* Current 3-bit state of both wheels from the line values. */
static int read_states(hal_linux_hall_t *h, uint8_t st[2])
{
    enum gpiod_line_value v[6];
    if (gpiod_line_request_get_values_subset(h->req, 6, h->offset, v) != 0) return -1;
    for (int w = 0; w < 2; w++) {
        st[w] = 0u;
        for (int k = 0; k < 3; k++) {
            if (v[3 * w + k] == GPIOD_LINE_VALUE_ERROR) return -1;
            if (v[3 * w + k] == GPIOD_LINE_VALUE_ACTIVE) st[w] = (uint8_t)(st[w] | (1u << k));
        }
    }
    return 0;
}

/* The six line offsets (0..511, each once) into h->offset, and one speed
 * estimator per wheel from the settings. */
static hal_status_t setup_lines(hal_linux_hall_t *h, const hal_linux_hall_config_t *cfg)
{
    for (int i = 0; i < 6; i++) {
        const int o = cfg->offset[i / 3][i % 3];
        if (o < 0 || o > 511) {
            fprintf(stderr, "hal_linux_hall_open: %s wheel H%d: line offset %d out of range 0..511\n",
                    i < 3 ? "left" : "right", i % 3 + 1, o);
            return HAL_E_PARAM;
        }
        for (int j = 0; j < i; j++) {
            if (h->offset[j] == (unsigned int)o) {
                fprintf(stderr, "hal_linux_hall_open: line offset %d used twice\n", o);
                return HAL_E_PARAM;
            }
        }
        h->offset[i] = (unsigned int)o;
    }
    for (int w = 0; w < 2; w++) {
        hall_speed_config_t hc;
        hall_speed_config_default(&hc);
        hc.counts_per_rev = cfg->counts_per_rev;
        hc.window_us = cfg->window_us;
        hc.timeout_us = cfg->timeout_us;
        hc.min_edge_us = cfg->min_edge_us;
        hc.reverse = cfg->reverse[w];
        if (hall_speed_init(&h->est[w], &hc) != HAL_OK) {
            fprintf(stderr,
                    "hal_linux_hall_open: settings out of range (counts/rev 1..%u, window 0..200000 us, "
                    "timeout 1000..2000000 us, min edge 0..100000 us, reverse 0/1)\n",
                    HALL_SPEED_CPR_MAX);
            return HAL_E_PARAM;
        }
    }
    h->counts_per_rev = cfg->counts_per_rev;
    return HAL_OK;
}

/* Requests the six lines as inputs with edge events on both edges
 * (monotonic clock), then reads their states as the estimators' start. */
static hal_status_t request_lines(hal_linux_hall_t *h, const hal_linux_hall_config_t *cfg,
                                  struct gpiod_line_settings *ls, struct gpiod_line_config *lc,
                                  struct gpiod_request_config *rc)
{
    gpiod_line_settings_set_direction(ls, GPIOD_LINE_DIRECTION_INPUT);
    gpiod_line_settings_set_edge_detection(ls, GPIOD_LINE_EDGE_BOTH);
    gpiod_line_settings_set_event_clock(ls, GPIOD_LINE_CLOCK_MONOTONIC);
    if (cfg->pull_up) gpiod_line_settings_set_bias(ls, GPIOD_LINE_BIAS_PULL_UP);
    if (gpiod_line_config_add_line_settings(lc, h->offset, 6, ls) != 0) {
        fprintf(stderr, "hal_linux_hall_open: line settings: %s\n", strerror(errno));
        return HAL_E_PARAM;
    }
    gpiod_request_config_set_consumer(rc, cfg->consumer ? cfg->consumer : "upright-hall");
    gpiod_request_config_set_event_buffer_size(rc, 512);
    h->events = gpiod_edge_event_buffer_new(HAL_LINUX_HALL_EVENT_BUF);
    if (h->events == NULL) {
        return HAL_E_IO;
    }
    h->req = gpiod_chip_request_lines(h->chip, rc, lc);
    if (h->req == NULL) {
        fprintf(stderr, "hal_linux_hall_open: requesting lines %u,%u,%u,%u,%u,%u of %s: %s\n", h->offset[0],
                h->offset[1], h->offset[2], h->offset[3], h->offset[4], h->offset[5], cfg->chip, strerror(errno));
        return errno == EBUSY ? HAL_E_NODEV : (errno == EINVAL ? HAL_E_PARAM : HAL_E_IO);
    }
    /* Events before this instant are in the values read next. */
    h->t_open_ns = (uint64_t)hal_linux_monotonic_ns();
    if (read_states(h, h->state) != 0) {
        fprintf(stderr, "hal_linux_hall_open: reading the lines: %s\n", strerror(errno));
        return HAL_E_IO;
    }
    h->next_seqno = 1;
    const uint32_t t = hal_linux_now_us(NULL);
    for (int w = 0; w < 2; w++) (void)hall_speed_edge(&h->est[w], t, h->state[w]);
    return HAL_OK;
}

hal_status_t hal_linux_hall_open(hal_linux_hall_t *h, const hal_linux_hall_config_t *cfg)
{
    if (h == NULL || cfg == NULL || cfg->chip == NULL) {
        fprintf(stderr, "hal_linux_hall_open: bad argument\n");
        return HAL_E_PARAM;
    }
    memset(h, 0, sizeof *h);
    hal_status_t st = setup_lines(h, cfg);
    if (st != HAL_OK) {
        return st;
    }
    h->chip = gpiod_chip_open(cfg->chip);
    if (h->chip == NULL) {
        fprintf(stderr, "hal_linux_hall_open: %s: %s\n", cfg->chip, strerror(errno));
        return errno == ENOENT ? HAL_E_NODEV : HAL_E_IO;
    }
    struct gpiod_line_settings *ls = gpiod_line_settings_new();
    struct gpiod_line_config *lc = gpiod_line_config_new();
    struct gpiod_request_config *rc = gpiod_request_config_new();
    st = (ls == NULL || lc == NULL || rc == NULL) ? HAL_E_IO : request_lines(h, cfg, ls, lc, rc);
    if (ls) gpiod_line_settings_free(ls);
    if (lc) gpiod_line_config_free(lc);
    if (rc) gpiod_request_config_free(rc);
    if (st != HAL_OK) hal_linux_hall_close(h);
    return st;
}

void hal_linux_hall_hal(hal_linux_hall_t *h, hal_odometry_t *out)
{
    out->read = hal_linux_hall_read;
    out->counts_per_rev = h->counts_per_rev;
    out->ctx = h;
}

void hal_linux_hall_close(hal_linux_hall_t *h)
{
    if (h == NULL) return;
    if (h->req) {
        gpiod_line_request_release(h->req);
        h->req = NULL;
    }
    if (h->events) {
        gpiod_edge_event_buffer_free(h->events);
        h->events = NULL;
    }
    if (h->chip) {
        gpiod_chip_close(h->chip);
        h->chip = NULL;
    }
}

static void apply(hal_linux_hall_t *h, struct gpiod_edge_event *ev, int *gap)
{
    const unsigned long seq = gpiod_edge_event_get_global_seqno(ev);
    if (seq != h->next_seqno) {
        h->lost += (uint32_t)(seq - h->next_seqno);
        *gap = 1;
    }
    h->next_seqno = seq + 1;
    const uint64_t ts = gpiod_edge_event_get_timestamp_ns(ev);
    if (ts < h->t_open_ns) return; /* already in the state read at open */
    const unsigned int off = gpiod_edge_event_get_line_offset(ev);
    int i = 0;
    while (i < 6 && h->offset[i] != off) i++;
    if (i == 6) return;
    const int w = i / 3;
    const uint8_t bit = (uint8_t)(1u << (i % 3));
    h->state[w] = gpiod_edge_event_get_event_type(ev) == GPIOD_EDGE_EVENT_RISING_EDGE ? (uint8_t)(h->state[w] | bit)
                                                                                      : (uint8_t)(h->state[w] & ~bit);
    (void)hall_speed_edge(&h->est[w], (uint32_t)(ts / 1000u), h->state[w]);
    h->n_events++;
}

hal_status_t hal_linux_hall_read(void *ctx, hal_odometry_sample_t *out)
{
    hal_linux_hall_t *h = ctx;
    if (h == NULL || out == NULL) return HAL_E_PARAM;
    if (h->req == NULL) return HAL_E_NODEV;
    hal_status_t st = HAL_OK;
    int gap = 0, n = 0, eintr = 0;
    for (;;) {
        if (n >= HAL_LINUX_HALL_DRAIN_MAX) {
            h->drain_capped++;
            break;
        }
        const int r = gpiod_line_request_wait_edge_events(h->req, 0);
        if (r < 0 && errno == EINTR && ++eintr < 8) continue;
        if (r < 0) {
            st = HAL_E_IO;
            break;
        }
        if (r == 0) break;
        const int k = gpiod_line_request_read_edge_events(h->req, h->events, HAL_LINUX_HALL_EVENT_BUF);
        if (k < 0) {
            if (errno == EINTR && ++eintr < 8) continue;
            st = HAL_E_IO;
            break;
        }
        for (int i = 0; i < k; i++) apply(h, gpiod_edge_event_buffer_get_event(h->events, (unsigned long)i), &gap);
        n += k;
        if (k < HAL_LINUX_HALL_EVENT_BUF) break;
    }
    const uint32_t now = hal_linux_now_us(NULL);
    if (gap) {
        uint8_t s[2];
        if (read_states(h, s) == 0) {
            for (int w = 0; w < 2; w++) {
                h->state[w] = s[w];
                hall_speed_resync(&h->est[w], s[w]);
            }
        } else {
            st = HAL_E_IO;
        }
    }
    if (st != HAL_OK) return st;
    if (h->read_once && now == h->last_read_us) return HAL_E_AGAIN;
    h->read_once = 1u;
    h->last_read_us = now;
    out->t_us = now;
    for (int w = 0; w < 2; w++) {
        hall_speed_expire(&h->est[w], now);
        const hal_status_t sw = hall_speed_eval(&h->est[w], now, &h->seen[w], &out->wheel_speed[w], &out->ticks[w]);
        if (sw != HAL_OK) st = sw;
    }
    return st;
}
