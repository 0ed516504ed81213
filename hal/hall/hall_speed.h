/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hall_speed.h — wheel speed and tick count from hall-sensor (or A/B
 * encoder) edges: the target-independent part of the odometry drivers
 * (hal/stm32f405/hall.c, hal/linux/hall_gpiod.c). Plain C11, single
 * precision, no heap, no libm; one hall_speed_t per wheel.
 *
 * Input: one event per edge, hall_speed_edge(t_us, state), with the
 * microsecond time of the edge (hal_clock time base, wrapping uint32) and
 * the sensor state read after it:
 *   HALL_SPEED_HALL3  3-bit hall state (bit 0 = H1, 1 = H2, 2 = H3).
 *                     Forward is the sequence 1-3-2-6-4-5-1 (config.reverse:
 *                     its reverse 1-5-4-6-2-3-1). States 0 and 7 are invalid.
 *                     Inverting all three lines (active-low sensors) maps the
 *                     sequence onto itself, so polarity needs no setting.
 *   HALL_SPEED_QUAD   2-bit A/B encoder state (bit 0 = A, 1 = B), forward
 *                     00-01-11-10-00 (A leads B). States 4..7 are invalid.
 * Each change to the neighbouring state of the sequence is one tick, +1
 * forward, -1 backward (ticks wrap modulo 2^32). An event with the same
 * state as before is ignored (an interrupt that saw an edge twice).
 * Errors, each counted once in hall_speed_t.errors:
 *   - an invalid state (the position is then unknown until the next valid
 *     state, which re-synchronises without a tick);
 *   - an illegal jump (a valid state more than one step away: edges were
 *     missed; no tick is counted, the position re-synchronises);
 *   - a glitch: a change less than min_edge_us after the previous change
 *     (an edge rate of twice HAL_ODOMETRY_SPEED_MAX or more). It is still
 *     counted when it is a legal step, so a glitch pulse (+1 then -1)
 *     leaves the ticks right; its timing is not used for the speed.
 *   - hall_speed_resync (a driver lost events or re-enabled its inputs).
 *
 * Speed (hall_speed_eval at time t_now), rad/s of the wheel, + forward:
 *   From the newest run of edges in one direction (a reversal starts a new
 *   run). With k the largest number of edge intervals, at most n_pos (6
 *   hall, 4 quad: one electrical cycle, over which the sensors' placement
 *   errors cancel exactly), whose span fits in window_us (at least 1):
 *       speed = k * (2 pi / counts_per_rev) / span.
 *   So at low speed it is the last edge period (k = 1), at high speed the
 *   count of one full cycle over its time. Crossovers with counts_per_rev
 *   C and window W: k >= 2 from 2 (2 pi / C) / W, the full cycle from
 *   n_pos (2 pi / C) / W; defaults (C = 90, W = 20 ms): 7.0 and 20.9 rad/s.
 *   Lag: half the span (<= W / 2) plus the time since the newest edge.
 *   A slowing wheel: once the time since the newest edge exceeds the mean
 *   interval, that time is used instead (the wheel cannot be faster).
 *   0 with fewer than two edges in the run (just started, just reversed)
 *   and once no edge came for timeout_us (the error there is at most
 *   2 pi / C / timeout: 0.28 rad/s by default).
 *   At constant speed the error is the timestamp resolution over the span:
 *   |error| <= |speed| * 1 us / span (span >= one edge period; >= the full
 *   cycle above the second crossover), plus float rounding (~1e-6).
 *
 * Ownership: hall_speed_edge / hall_speed_resync / hall_speed_expire write
 * the state (an interrupt handler, or the one thread of a Linux driver);
 * hall_speed_eval only reads it (a consistent copy is enough) and keeps
 * what it has reported in the caller's errors_seen. hall_speed_expire must
 * run at least every 2^31 us (the drivers call it in every read) so that an
 * edge after a very long stop is not timed against one from before it.
 */
#ifndef UPRIGHT_HALL_SPEED_H
#define UPRIGHT_HALL_SPEED_H

#include <stdint.h>
#include "hal_odometry.h"
#include "hal_status.h"

#define HALL_SPEED_RING    8u    /* edge times kept per wheel (power of two, > n_pos) */
#define HALL_SPEED_CPR_MAX 4096u /* counts_per_rev range 1..this */

enum {
    HALL_SPEED_HALL3 = 0,
    HALL_SPEED_QUAD = 1
};

/* hall_speed_edge results */
enum {
    HALL_SPEED_ERROR = -1,  /* invalid state, illegal jump or glitch (counted in errors) */
    HALL_SPEED_SAME = 0,    /* no change: ignored */
    HALL_SPEED_COUNTED = 1, /* one tick */
    HALL_SPEED_SYNC = 2     /* first valid state, or back from an invalid one: no tick */
};

typedef struct hall_speed_config {
    uint8_t kind;            /* HALL_SPEED_HALL3 or HALL_SPEED_QUAD */
    uint8_t reverse;         /* 1: the reverse sequence is forward */
    uint32_t counts_per_rev; /* edges per wheel revolution, 1..HALL_SPEED_CPR_MAX */
    uint32_t window_us;      /* span for the averaged speed, 0..200000 (0: always one edge period) */
    uint32_t timeout_us;     /* no edge for this long: speed 0, 1000..2000000 */
    uint32_t min_edge_us;    /* glitch threshold, 0 = half the edge period at HAL_ODOMETRY_SPEED_MAX
                              * (15708 / counts_per_rev us, at least 1), else 1..100000 */
} hall_speed_config_t;

typedef struct hall_speed {
    /* set by hall_speed_init */
    float k_rad_us; /* 2 pi / counts_per_rev * 1e6: rad per edge, per us */
    uint32_t window_us, timeout_us, min_edge_us;
    int8_t pos_of[8]; /* state -> position in the sequence, -1 invalid */
    int8_t sign;      /* +1, or -1 reversed */
    uint8_t n_pos;    /* sequence length: 6 hall, 4 quad */
    /* written per event */
    int8_t pos;          /* position 0..n_pos-1; -1: none yet or invalid state */
    int8_t dir;          /* direction of the current run, +1 / -1 */
    uint8_t invalid;     /* 1: the newest state is invalid */
    uint8_t have_change; /* t_change holds the time of a change */
    uint8_t n;           /* edge times in the ring for the current run, 0..HALL_SPEED_RING */
    uint8_t head;        /* ring index of the newest edge time */
    uint8_t last_state;  /* newest input state */
    uint32_t t_change;   /* time of the newest change (for the glitch test) */
    uint32_t ticks;      /* + forward, wrapping */
    uint32_t errors;     /* errors since init (see above) */
    uint32_t t_edge[HALL_SPEED_RING];
} hall_speed_t;

void hall_speed_config_default(hall_speed_config_t *c); /* HALL3, 90 counts, 20 ms window, 250 ms timeout */
/* HAL_E_PARAM (state untouched) for a setting out of range. */
hal_status_t hall_speed_init(hall_speed_t *h, const hall_speed_config_t *c);
/* One edge event (see above); returns HALL_SPEED_*. state > 7 is invalid. */
int hall_speed_edge(hall_speed_t *h, uint32_t t_us, uint32_t state);
/* Position taken from state without a tick (inputs were lost or re-enabled):
 * counted as an error; the run restarts. */
void hall_speed_resync(hall_speed_t *h, uint32_t state);
/* Ends the run when no edge came for timeout_us before t_now. */
void hall_speed_expire(hall_speed_t *h, uint32_t t_now);
/* Speed at t_now [rad/s] and ticks. HAL_OK; HAL_E_RANGE when errors grew
 * since *errors_seen (reported once: *errors_seen is updated), while the
 * newest state is invalid, or when |speed| > HAL_ODOMETRY_SPEED_MAX (the
 * values are filled in every case). */
hal_status_t hall_speed_eval(const hall_speed_t *h, uint32_t t_now, uint32_t *errors_seen, float *speed,
                             uint32_t *ticks);

#endif
