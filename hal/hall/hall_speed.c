/* SPDX-License-Identifier: Apache-2.0 */
/* hall_speed.c — edge decoding and speed estimate (see hall_speed.h). */
#include "hall_speed.h"

#define RING_MASK (HALL_SPEED_RING - 1u)
_Static_assert((HALL_SPEED_RING & RING_MASK) == 0u && HALL_SPEED_RING > 6u, "ring: power of two, > n_pos");

void hall_speed_config_default(hall_speed_config_t *c)
{
    c->kind = HALL_SPEED_HALL3;
    c->reverse = 0u;
    c->counts_per_rev = 90u; /* 15 pole pairs x 6 hall edges */
    c->window_us = 20000u;
    c->timeout_us = 250000u;
    c->min_edge_us = 0u;
}

hal_status_t hall_speed_init(hall_speed_t *h, const hall_speed_config_t *c)
{
    if (!h || !c || c->kind > HALL_SPEED_QUAD || c->reverse > 1u || c->counts_per_rev < 1u ||
        c->counts_per_rev > HALL_SPEED_CPR_MAX || c->window_us > 200000u || c->timeout_us < 1000u ||
        c->timeout_us > 2000000u || c->min_edge_us > 100000u) {
        return HAL_E_PARAM;
    }
    /* forward sequences: hall 1-3-2-6-4-5, quadrature 0-1-3-2 */
    static const int8_t hall3[8] = {-1, 0, 2, 1, 4, 5, 3, -1};
    static const int8_t quad[8] = {0, 1, 3, 2, -1, -1, -1, -1};
    const int8_t *tab = c->kind == HALL_SPEED_HALL3 ? hall3 : quad;
    for (unsigned i = 0; i < 8u; i++) h->pos_of[i] = tab[i];
    h->n_pos = c->kind == HALL_SPEED_HALL3 ? 6u : 4u;
    h->sign = c->reverse ? -1 : 1;
    h->k_rad_us = 6283185.5f / (float)c->counts_per_rev;
    h->window_us = c->window_us;
    h->timeout_us = c->timeout_us;
    /* half the edge period at HAL_ODOMETRY_SPEED_MAX: pi / (C * 200 rad/s) s */
    uint32_t me = c->min_edge_us;
    if (me == 0u) {
        me = (uint32_t)(3141592.7f / HAL_ODOMETRY_SPEED_MAX) / c->counts_per_rev;
        if (me < 1u) me = 1u;
    }
    h->min_edge_us = me;
    h->pos = -1;
    h->dir = 1;
    h->invalid = 0u;
    h->have_change = 0u;
    h->n = 0u;
    h->head = 0u;
    h->last_state = 0xFFu;
    h->t_change = 0u;
    h->ticks = 0u;
    h->errors = 0u;
    for (unsigned i = 0; i < HALL_SPEED_RING; i++) h->t_edge[i] = 0u;
    return HAL_OK;
}

int hall_speed_edge(hall_speed_t *h, uint32_t t_us, uint32_t state)
{
    const int p = state < 8u ? h->pos_of[state] : -1;
    if (p < 0) {
        /* an invalid state: one error per change into or between invalid states */
        if (!h->invalid || state != h->last_state) h->errors++;
        h->invalid = 1u;
        h->pos = -1;
        h->n = 0u;
        h->last_state = (uint8_t)(state < 8u ? state : 0xFFu);
        return HALL_SPEED_ERROR;
    }
    h->last_state = (uint8_t)state;
    if (h->pos < 0) { /* first state, or back from an invalid one */
        h->pos = (int8_t)p;
        h->invalid = 0u;
        h->n = 0u;
        h->have_change = 0u;
        return HALL_SPEED_SYNC;
    }
    const unsigned d = (unsigned)(p - h->pos + (int)h->n_pos) % h->n_pos;
    if (d == 0u) return HALL_SPEED_SAME;
    const int glitch = h->have_change && (uint32_t)(t_us - h->t_change) < h->min_edge_us;
    h->pos = (int8_t)p;
    h->t_change = t_us;
    h->have_change = 1u;
    if (d != 1u && d != h->n_pos - 1u) { /* more than one step: edges were missed */
        h->errors++;
        h->n = 0u;
        return HALL_SPEED_ERROR;
    }
    const int8_t step = (int8_t)(d == 1u ? h->sign : -h->sign);
    h->ticks = step > 0 ? h->ticks + 1u : h->ticks - 1u;
    if (glitch) {
        h->errors++;
        h->n = 0u;
        return HALL_SPEED_ERROR;
    }
    if (h->n > 0u && (step != h->dir || (uint32_t)(t_us - h->t_edge[h->head]) >= h->timeout_us)) {
        h->n = 0u; /* reversal, or the first edge after a stop */
    }
    h->dir = step;
    h->head = (uint8_t)((h->head + 1u) & RING_MASK);
    h->t_edge[h->head] = t_us;
    if (h->n < HALL_SPEED_RING) h->n++;
    return HALL_SPEED_COUNTED;
}

void hall_speed_resync(hall_speed_t *h, uint32_t state)
{
    h->errors++;
    h->n = 0u;
    h->have_change = 0u;
    const int p = state < 8u ? h->pos_of[state] : -1;
    h->pos = (int8_t)p;
    h->invalid = (uint8_t)(p < 0);
    h->last_state = (uint8_t)(state < 8u ? state : 0xFFu);
}

void hall_speed_expire(hall_speed_t *h, uint32_t t_now)
{
    if (h->n > 0u) {
        const uint32_t age = t_now - h->t_edge[h->head];
        if ((int32_t)age >= 0 && age >= h->timeout_us) h->n = 0u;
    }
    if (h->have_change) {
        const uint32_t age = t_now - h->t_change;
        if ((int32_t)age >= 0 && age >= h->timeout_us) h->have_change = 0u;
    }
}

hal_status_t hall_speed_eval(const hall_speed_t *h, uint32_t t_now, uint32_t *errors_seen, float *speed,
                             uint32_t *ticks)
{
    hal_status_t st = HAL_OK;
    const uint32_t errors = h->errors;
    if (errors != *errors_seen) {
        *errors_seen = errors;
        st = HAL_E_RANGE;
    }
    if (h->invalid) st = HAL_E_RANGE;
    *ticks = h->ticks;
    float v = 0.0f;
    const unsigned n = h->n <= HALL_SPEED_RING ? h->n : HALL_SPEED_RING;
    if (n >= 2u) {
        const uint32_t t_last = h->t_edge[h->head & RING_MASK];
        uint32_t age = t_now - t_last;
        if ((int32_t)age < 0) age = 0u; /* an edge newer than t_now (read raced an edge) */
        if (age < h->timeout_us) {
            /* k intervals: the most, up to one full cycle, that fit in the window (>= 1) */
            const unsigned kmax = n - 1u < h->n_pos ? n - 1u : h->n_pos;
            uint32_t span = t_last - h->t_edge[(h->head - 1u) & RING_MASK];
            unsigned k = 1u;
            for (unsigned j = 2u; j <= kmax; j++) {
                const uint32_t s = t_last - h->t_edge[(h->head - j) & RING_MASK];
                if (s > h->window_us) break;
                span = s;
                k = j;
            }
            if (span == 0u) span = 1u; /* two edges in the same microsecond */
            /* a slowing wheel: no edge for longer than the mean interval */
            v = (float)age * (float)k > (float)span ? h->k_rad_us / (float)age : h->k_rad_us * (float)k / (float)span;
            if (h->dir < 0) v = -v;
        }
    }
    *speed = v;
    if (v > HAL_ODOMETRY_SPEED_MAX || v < -HAL_ODOMETRY_SPEED_MAX) st = HAL_E_RANGE;
    return st;
}
