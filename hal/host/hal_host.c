/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_host.c — host HAL backend (virtual clock, recording motor, GPIO,
 * watchdog model, in-memory CAN, power). See hal_host.h.
 */
#include "hal_host.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* ---- clock ---------------------------------------------------------------- */

static uint32_t clock_now(void *ctx)
{
    return ((const hal_host_clock_t *)ctx)->now_us;
}

static hal_status_t clock_wait_tick(void *ctx, uint32_t *missed)
{
    hal_host_clock_t *c = (hal_host_clock_t *)ctx;
    uint32_t n = 0;
    /* Signed difference: correct across the 2^32 wrap. */
    int32_t late = (int32_t)(c->now_us - c->next_tick_us);
    if (late > 0) {
        n = ((uint32_t)late - 1u) / c->period_us + 1u; /* deadlines strictly before now */
        c->next_tick_us += n * c->period_us;
    }
    c->now_us = c->next_tick_us;
    c->next_tick_us += c->period_us;
    c->ticks++;
    c->missed_total += n;
    if (missed != NULL) {
        *missed = n;
    }
    return HAL_OK;
}

static uint32_t clock_cycles(void *ctx)
{
    return ((const hal_host_clock_t *)ctx)->cycles;
}

hal_status_t hal_host_clock_init(hal_host_clock_t *c, uint32_t start_us, uint32_t period_us, hal_clock_t *ops)
{
    if (c == NULL || period_us == 0u) {
        return HAL_E_PARAM;
    }
    memset(c, 0, sizeof(*c));
    c->now_us = start_us;
    c->period_us = period_us;
    c->next_tick_us = start_us + period_us;
    if (ops != NULL) {
        ops->now_us = clock_now;
        ops->wait_tick = clock_wait_tick;
        ops->cycles = clock_cycles;
        ops->ctx = c;
    }
    return HAL_OK;
}

void hal_host_clock_advance(hal_host_clock_t *c, uint32_t us)
{
    c->now_us += us; /* wraps */
}

/* ---- motor ---------------------------------------------------------------- */

static hal_status_t motor_set(void *ctx, const float duty[2])
{
    hal_host_motor_t *m = (hal_host_motor_t *)ctx;
    m->set_calls++;
    if (duty == NULL || !isfinite(duty[0]) || !isfinite(duty[1])) {
        m->duty[0] = 0.0f;
        m->duty[1] = 0.0f;
        m->rejected++;
        return HAL_E_RANGE;
    }
    int clamped = 0;
    for (int i = 0; i < 2; i++) {
        float d = duty[i];
        if (d > 1.0f) {
            d = 1.0f;
            clamped = 1;
        } else if (d < -1.0f) {
            d = -1.0f;
            clamped = 1;
        }
        m->duty[i] = d;
    }
    if (clamped) {
        m->clamped++;
    }
    return HAL_OK;
}

static hal_status_t motor_enable(void *ctx, int on)
{
    hal_host_motor_t *m = (hal_host_motor_t *)ctx;
    int v = on ? 1 : 0;
    m->enable_calls++;
    if (v && !m->enabled) m->enable_on++;
    if (!v && m->enabled) m->enable_off++;
    m->enabled = v;
    return HAL_OK;
}

void hal_host_motor_init(hal_host_motor_t *m, hal_motor_t *ops)
{
    memset(m, 0, sizeof(*m));
    if (ops != NULL) {
        ops->set = motor_set;
        ops->enable = motor_enable;
        ops->ctx = m;
    }
}

float hal_host_motor_output(const hal_host_motor_t *m, int wheel)
{
    if (m == NULL || wheel < 0 || wheel > 1 || !m->enabled) {
        return 0.0f;
    }
    return m->duty[wheel];
}

/* ---- GPIO ----------------------------------------------------------------- */

static int line_ok(hal_gpio_line_t line)
{
    return (int)line >= 0 && (int)line < HAL_GPIO_NUM_LINES;
}

static int line_is_output(hal_gpio_line_t line)
{
    return line == HAL_GPIO_MOTOR_ENABLE || line == HAL_GPIO_LED;
}

static hal_status_t gpio_write(void *ctx, hal_gpio_line_t line, int value)
{
    hal_host_gpio_t *g = (hal_host_gpio_t *)ctx;
    if (!line_ok(line) || !line_is_output(line)) {
        return HAL_E_PARAM;
    }
    g->value[line] = value ? 1 : 0;
    g->writes[line]++;
    return HAL_OK;
}

static hal_status_t gpio_read(void *ctx, hal_gpio_line_t line, int *value)
{
    hal_host_gpio_t *g = (hal_host_gpio_t *)ctx;
    if (!line_ok(line) || value == NULL) {
        return HAL_E_PARAM;
    }
    *value = g->value[line];
    return HAL_OK;
}

void hal_host_gpio_init(hal_host_gpio_t *g, hal_gpio_t *ops)
{
    memset(g, 0, sizeof(*g));
    if (ops != NULL) {
        ops->write = gpio_write;
        ops->read = gpio_read;
        ops->ctx = g;
    }
}

hal_status_t hal_host_gpio_set_input(hal_host_gpio_t *g, hal_gpio_line_t line, int value)
{
    if (g == NULL || !line_ok(line) || line_is_output(line)) {
        return HAL_E_PARAM;
    }
    g->value[line] = value ? 1 : 0;
    return HAL_OK;
}

int hal_host_gpio_get(const hal_host_gpio_t *g, hal_gpio_line_t line)
{
    if (g == NULL || !line_ok(line)) {
        return 0;
    }
    return g->value[line];
}

/* ---- watchdog ------------------------------------------------------------- */

int hal_host_watchdog_poll(hal_host_watchdog_t *w)
{
    if (w->started && !w->expired) {
        uint32_t since = w->clock->now_us - w->last_kick_us; /* wrap-safe */
        if (since > w->timeout_us) {
            w->expired = 1;
            w->expiries++;
            w->expired_at_us = w->last_kick_us + w->timeout_us;
        }
    }
    return w->expired;
}

static hal_status_t wdg_start(void *ctx, uint32_t timeout_ms)
{
    hal_host_watchdog_t *w = (hal_host_watchdog_t *)ctx;
    if (timeout_ms == 0u || timeout_ms > 32000u) {
        return HAL_E_RANGE;
    }
    w->timeout_us = timeout_ms * 1000u;
    w->started = 1;
    w->last_kick_us = w->clock->now_us;
    return HAL_OK;
}

static void wdg_kick(void *ctx)
{
    hal_host_watchdog_t *w = (hal_host_watchdog_t *)ctx;
    if (!w->started) {
        return;
    }
    if (hal_host_watchdog_poll(w)) {
        return; /* too late: the reset already happened */
    }
    w->last_kick_us = w->clock->now_us;
    w->kicks++;
}

static int wdg_caused_reset(void *ctx)
{
    return ((const hal_host_watchdog_t *)ctx)->caused_reset_flag;
}

void hal_host_watchdog_init(hal_host_watchdog_t *w, const hal_host_clock_t *clock, hal_watchdog_t *ops)
{
    memset(w, 0, sizeof(*w));
    w->clock = clock;
    if (ops != NULL) {
        ops->start = wdg_start;
        ops->kick = wdg_kick;
        ops->caused_reset = wdg_caused_reset;
        ops->ctx = w;
    }
}

void hal_host_watchdog_reset(hal_host_watchdog_t *w)
{
    w->caused_reset_flag = w->expired ? 1 : 0;
    w->started = 0;
    w->expired = 0;
}

/* ---- CAN ------------------------------------------------------------------ */

static int ring_push(hal_host_can_ring_t *r, const hal_can_frame_t *f)
{
    if (r->count >= HAL_HOST_CAN_QUEUE) {
        return 0;
    }
    r->f[(r->head + r->count) % HAL_HOST_CAN_QUEUE] = *f;
    r->count++;
    return 1;
}

static int ring_pop(hal_host_can_ring_t *r, hal_can_frame_t *f)
{
    if (r->count == 0u) {
        return 0;
    }
    *f = r->f[r->head];
    r->head = (r->head + 1u) % HAL_HOST_CAN_QUEUE;
    r->count--;
    return 1;
}

static int frame_ok(const hal_can_frame_t *f)
{
    if (f->len > 8u) {
        return 0;
    }
    if (f->id & HAL_CAN_EFF) {
        return (f->id & ~HAL_CAN_EFF) <= 0x1FFFFFFFu;
    }
    return f->id <= 0x7FFu;
}

static hal_status_t can_send(void *ctx, const hal_can_frame_t *f)
{
    hal_host_can_t *c = (hal_host_can_t *)ctx;
    if (f == NULL || !frame_ok(f)) {
        return HAL_E_PARAM;
    }
    if (c->st.bus_off) { /* a bus-off controller sends nothing */
        c->st.tx_dropped++;
        return HAL_E_BUS;
    }
    if (!ring_push(&c->tx, f)) {
        c->st.tx_dropped++;
        return HAL_E_AGAIN;
    }
    c->sent++;
    return HAL_OK;
}

static hal_status_t can_recv(void *ctx, hal_can_frame_t *f)
{
    hal_host_can_t *c = (hal_host_can_t *)ctx;
    if (f == NULL) {
        return HAL_E_PARAM;
    }
    if (!ring_pop(&c->rx, f)) {
        return HAL_E_AGAIN;
    }
    c->received++;
    return HAL_OK;
}

static hal_status_t can_status(void *ctx, hal_can_status_t *st)
{
    const hal_host_can_t *c = (const hal_host_can_t *)ctx;
    if (st == NULL) {
        return HAL_E_PARAM;
    }
    *st = c->st;
    return HAL_OK;
}

void hal_host_can_init(hal_host_can_t *c, hal_can_t *ops)
{
    memset(c, 0, sizeof(*c));
    if (ops != NULL) {
        ops->send = can_send;
        ops->recv = can_recv;
        ops->status = can_status;
        ops->ctx = c;
    }
}

hal_status_t hal_host_can_inject(hal_host_can_t *c, const hal_can_frame_t *f)
{
    if (c == NULL || f == NULL || !frame_ok(f)) {
        return HAL_E_PARAM;
    }
    if (!ring_push(&c->rx, f)) {
        c->st.rx_overflows++;
        return HAL_E_AGAIN;
    }
    return HAL_OK;
}

hal_status_t hal_host_can_take(hal_host_can_t *c, hal_can_frame_t *f)
{
    if (c == NULL || f == NULL) {
        return HAL_E_PARAM;
    }
    return ring_pop(&c->tx, f) ? HAL_OK : HAL_E_AGAIN;
}

/* ---- power ---------------------------------------------------------------- */

static hal_status_t power_supply_v(void *ctx, float *volts)
{
    hal_host_power_t *p = (hal_host_power_t *)ctx;
    if (volts == NULL) {
        return HAL_E_PARAM;
    }
    p->reads++;
    if (p->status != HAL_OK) {
        return p->status;
    }
    *volts = p->volts;
    return HAL_OK;
}

void hal_host_power_init(hal_host_power_t *p, float volts, hal_power_t *ops)
{
    memset(p, 0, sizeof(*p));
    p->volts = volts;
    p->status = HAL_OK;
    if (ops != NULL) {
        ops->supply_v = power_supply_v;
        ops->ctx = p;
    }
}

void hal_host_power_set(hal_host_power_t *p, float volts)
{
    p->volts = volts;
}

/* ---- IMU push source ------------------------------------------------------ */

static hal_status_t imu_read(void *ctx, hal_imu_sample_t *out)
{
    hal_host_imu_t *s = (hal_host_imu_t *)ctx;
    if (out == NULL) {
        return HAL_E_PARAM;
    }
    if (s->status != HAL_OK) {
        return s->status;
    }
    if (!s->pending) {
        s->reads_again++;
        return HAL_E_AGAIN;
    }
    *out = s->sample;
    s->pending = 0;
    s->reads_ok++;
    return HAL_OK;
}

void hal_host_imu_init(hal_host_imu_t *s, hal_imu_t *ops)
{
    memset(s, 0, sizeof(*s));
    s->status = HAL_OK;
    if (ops != NULL) {
        ops->read = imu_read;
        ops->ctx = s;
    }
}

void hal_host_imu_push(hal_host_imu_t *s, const hal_imu_sample_t *sample)
{
    if (s->pending) {
        s->overwritten++;
    }
    s->sample = *sample;
    s->pending = 1;
    s->pushes++;
}

/* ---- board ---------------------------------------------------------------- */

hal_status_t hal_host_board(hal_host_t *h, uint32_t start_us, uint32_t period_us, float supply_v, const hal_imu_t *imu,
                            hal_board_t *board)
{
    if (h == NULL || board == NULL) {
        return HAL_E_PARAM;
    }
    memset(h, 0, sizeof(*h));
    hal_status_t st = hal_host_clock_init(&h->clock, start_us, period_us, &h->clock_ops);
    if (st != HAL_OK) {
        return st;
    }
    hal_host_motor_init(&h->motor, &h->motor_ops);
    hal_host_gpio_init(&h->gpio, &h->gpio_ops);
    hal_host_watchdog_init(&h->watchdog, &h->clock, &h->watchdog_ops);
    hal_host_can_init(&h->can, &h->can_ops);
    hal_host_power_init(&h->power, supply_v, &h->power_ops);
    hal_host_imu_init(&h->imu, &h->imu_ops);
    board->imu = imu != NULL ? imu : &h->imu_ops;
    board->motor = &h->motor_ops;
    board->clock = &h->clock_ops;
    board->watchdog = &h->watchdog_ops;
    board->gpio = &h->gpio_ops;
    board->power = &h->power_ops;
    board->can = &h->can_ops;
    board->odometry = NULL; /* no wheel sensors on the replay board */
    return HAL_OK;
}
