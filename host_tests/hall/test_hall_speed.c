/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_hall_speed.c — the shared hall / encoder speed estimator
 * (hal/hall/hall_speed.h) on synthetic edge streams with known speeds.
 *
 * Edge times are computed in double from the true motion and truncated to
 * whole microseconds, as a free-running 1 MHz timer captures them. Each
 * case asserts the bound hall_speed.h states for it:
 *   - constant speed, both directions, low to high: |error| <= |w| * 1 us /
 *     (k T - 1 us) + 3e-6 |w|, k = intervals in the span (1 below the first
 *     crossover, 6 above the second), T the edge period; ticks exact;
 *   - hall placement errors (each of the six edges shifted by up to 5 % of
 *     a period): they show in single-period estimates (> 3 %) and cancel
 *     above the full-cycle crossover (quantisation bound again);
 *   - reversal: 0 until the second edge of the new run, never the old sign
 *     after the reversing edge, then the new speed; ticks exact;
 *   - stop: |speed| never rises, follows 2 pi / C / age once the edge is
 *     late, 0 from timeout_us on (and with a settable timeout);
 *   - invalid states 0 / 7, an illegal jump, a glitch: HAL_E_RANGE once per
 *     event, for as long as the state is invalid, ticks untouched (jump) or
 *     right (glitch pulse), then HAL_OK again;
 *   - timer wrap at 2^32 us inside a run, and a stop longer than 2^32 us
 *     (hall_speed_expire): no false speed;
 *   - A/B quadrature, over-range, duplicates, window 0, bad settings.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "../common/tcase.h"
#include "hall_speed.h"

#define TWO_PI 6.283185307179586

static const uint8_t fwd[6] = {1, 3, 2, 6, 4, 5};

static hall_speed_t H;
static uint32_t seen;

static void setup(uint32_t cpr, uint32_t window_us, uint32_t timeout_us, int reverse)
{
    hall_speed_config_t c;
    hall_speed_config_default(&c);
    c.counts_per_rev = cpr;
    c.window_us = window_us;
    c.timeout_us = timeout_us;
    c.reverse = (uint8_t)reverse;
    CHECK(hall_speed_init(&H, &c) == HAL_OK);
    seen = 0;
}

static double rd(uint32_t t, hal_status_t *st, uint32_t *ticks)
{
    float v = NAN;
    uint32_t tk = 0;
    hal_status_t s = hall_speed_eval(&H, t, &seen, &v, &tk);
    if (st) *st = s;
    if (ticks) *ticks = tk;
    return (double)v;
}

/* state index i (any integer) of the forward sequence */
static uint32_t st_at(long i)
{
    long m = ((i % 6) + 6) % 6;
    return fwd[m];
}

/* Constant speed w [rad/s] (sign = direction), edges from t0; reads at
 * several times between edges once the ring is full. Returns the worst
 * relative error and checks it against the bound for k intervals. */
static double run_constant(double w, uint32_t cpr, uint32_t window_us, uint32_t t0, int k_expect, long edges)
{
    setup(cpr, window_us, 250000u, 0);
    const double T = TWO_PI / cpr / fabs(w) * 1e6; /* edge period [us] */
    const int dir = w > 0 ? 1 : -1;
    CHECK(hall_speed_edge(&H, t0, st_at(0)) == HALL_SPEED_SYNC);
    double worst = 0.0;
    int bad = 0;
    for (long i = 1; i <= edges; i++) {
        const double te = (double)t0 + (double)i * T;
        const uint32_t tq = (uint32_t)(uint64_t)floor(te);
        CHECK(hall_speed_edge(&H, tq, st_at(dir * i)) == HALL_SPEED_COUNTED);
        if (i < 8) continue;
        for (int j = 0; j < 4; j++) { /* reads before the next edge */
            const double tr = te + (double)j / 4.0 * T;
            const uint32_t trq = (uint32_t)(uint64_t)floor(tr);
            if (trq >= (uint32_t)(uint64_t)floor(te + T) && trq != tq) continue;
            hal_status_t s;
            const double v = rd(trq, &s, 0);
            bad += s != HAL_OK;
            const double rel = fabs(v - w) / fabs(w);
            if (rel > worst) worst = rel;
        }
    }
    uint32_t ticks;
    rd((uint32_t)(uint64_t)floor((double)t0 + (double)edges * T), 0, &ticks);
    CHECK_EQ((int32_t)ticks, dir * edges);
    CHECK_EQ(bad, 0);
    const double bound = 1.0 / (k_expect * T - 1.0) + 3e-6;
    if (!(worst <= bound)) {
        fprintf(stderr, "w=%g cpr=%u: worst relative error %.3g > bound %.3g (k=%d, T=%.1f us)\n", w, cpr, worst, bound,
                k_expect, T);
    }
    CHECK(worst <= bound);
    return worst;
}

static void test_constant(void)
{
    /* defaults: C = 90, W = 20 ms: k >= 2 from 7.0 rad/s, k = 6 from 20.9 rad/s */
    struct {
        double w;
        int k;
    } c[] = {{0.5, 1},   {2.0, 1},  {6.0, 1},  {25.0, 6},  {45.0, 6},
             {150.0, 6}, {-0.5, 1}, {-6.0, 1}, {-45.0, 6}, {-150.0, 6}};
    for (unsigned i = 0; i < sizeof c / sizeof c[0]; i++) {
        const double e = run_constant(c[i].w, 90u, 20000u, 1000u, c[i].k, 400);
        printf("  constant %7.2f rad/s (k=%d): worst relative error %.2e\n", c[i].w, c[i].k, e);
    }
    /* partial averaging between the crossovers: 10 rad/s, T = 6981 us, 2 intervals fit 20 ms */
    run_constant(10.0, 90u, 20000u, 1000u, 2, 300);
    /* window 0: always one edge period, even fast */
    run_constant(45.0, 90u, 0u, 1000u, 1, 300);
    /* a fine encoder-like count: 2048 edges/rev at 20 rad/s (T = 153 us) */
    run_constant(20.0, 2048u, 20000u, 1000u, 6, 2000);
}

static void test_wrap(void)
{
    /* the run straddles the 2^32 us wrap of the timer */
    const double T = TWO_PI / 90.0 / 30.0 * 1e6;
    run_constant(30.0, 90u, 20000u, (uint32_t)(0xFFFFFFFFu - (uint32_t)(20.0 * T)), 6, 60);
    run_constant(-3.0, 90u, 20000u, 0xFFFFFFFFu - 100000u, 1, 60);
}

/* Placement error: edge i at (i + d[i mod 6]) T. */
static void placement(double w, double *worst)
{
    static const double d[6] = {0.0, 0.05, -0.03, 0.04, -0.05, 0.02};
    setup(90u, 20000u, 250000u, 0);
    const double T = TWO_PI / 90.0 / w * 1e6;
    CHECK(hall_speed_edge(&H, 0u, st_at(0)) == HALL_SPEED_SYNC);
    *worst = 0.0;
    for (long i = 1; i <= 120; i++) {
        const uint32_t tq = (uint32_t)floor(((double)i + d[i % 6]) * T + 5000.0);
        hall_speed_edge(&H, tq, st_at(i));
        if (i < 8) continue;
        const double e = fabs(rd(tq, 0, 0) - w) / w;
        if (e > *worst) *worst = e;
    }
}

static void test_placement(void)
{
    double lo, hi;
    placement(4.0, &lo);  /* k = 1: single edge periods carry the placement error */
    placement(30.0, &hi); /* k = 6: a full electrical cycle, the errors cancel */
    printf("  placement error +-5 %%: worst %.2f %% at 4 rad/s, %.4f %% at 30 rad/s\n", lo * 100.0, hi * 100.0);
    CHECK(lo > 0.03);
    const double T = TWO_PI / 90.0 / 30.0 * 1e6;
    CHECK(hi <= 1.0 / (6.0 * T - 1.0) + 3e-6);
}

static void test_reversal(void)
{
    setup(90u, 20000u, 250000u, 0);
    const uint32_t T = 10000u; /* 6.98 rad/s */
    const double w = TWO_PI / 90.0 / 1e-2;
    uint32_t t = 100u;
    long i = 0;
    hall_speed_edge(&H, t, st_at(i));
    for (int e = 0; e < 20; e++) {
        t += T;
        CHECK(hall_speed_edge(&H, t, st_at(++i)) == HALL_SPEED_COUNTED);
    }
    CHECK(fabs(rd(t + 10u, 0, 0) - w) < 1e-3 * w);
    /* the wheel stops and comes back: the same transition crossed back */
    t += 3u * T;
    CHECK(hall_speed_edge(&H, t, st_at(--i)) == HALL_SPEED_COUNTED);
    int wrong_sign = 0;
    for (uint32_t a = 0; a < T; a += 500u) wrong_sign += rd(t + a, 0, 0) > 0.0;
    CHECK_EQ(wrong_sign, 0);
    CHECK(rd(t + 10u, 0, 0) == 0.0); /* one edge of the new run: no period yet */
    for (int e = 0; e < 10; e++) {
        t += T;
        CHECK(hall_speed_edge(&H, t, st_at(--i)) == HALL_SPEED_COUNTED);
        CHECK(fabs(rd(t, 0, 0) + w) < 1e-3 * w);
    }
    uint32_t ticks;
    hal_status_t s;
    rd(t, &s, &ticks);
    CHECK(s == HAL_OK);
    CHECK_EQ((int32_t)ticks, 20 - 1 - 10);
}

static void test_stop(void)
{
    setup(90u, 20000u, 250000u, 0);
    const uint32_t T = 5000u;
    uint32_t t = 0u;
    hall_speed_edge(&H, t, st_at(0));
    for (long i = 1; i <= 12; i++) hall_speed_edge(&H, t += T, st_at(i));
    const double step = TWO_PI / 90.0;
    double prev = rd(t, 0, 0);
    CHECK(fabs(prev - step / 5e-3) < 1e-3 * step / 5e-3);
    int rises = 0, off_bound = 0;
    for (uint32_t a = 100u; a < 250000u; a += 100u) {
        double v = rd(t + a, 0, 0);
        rises += v > prev;
        prev = v;
        if (a > T + 1u && fabs(v - step / (a * 1e-6)) > 1e-5 * v) off_bound++;
    }
    CHECK_EQ(rises, 0);
    CHECK_EQ(off_bound, 0);
    CHECK(rd(t + 249999u, 0, 0) > 0.0);
    CHECK(rd(t + 250000u, 0, 0) == 0.0);
    CHECK(rd(t + 4000000u, 0, 0) == 0.0);
    /* a settable timeout */
    setup(90u, 20000u, 50000u, 0);
    t = 0u;
    hall_speed_edge(&H, t, st_at(0));
    for (long i = 1; i <= 12; i++) hall_speed_edge(&H, t += T, st_at(i));
    CHECK(rd(t + 49999u, 0, 0) > 0.0 && rd(t + 50000u, 0, 0) == 0.0);
    /* the first edge after a stop starts a new run: no speed from the old edge */
    hall_speed_edge(&H, t + 60000u, st_at(13));
    CHECK(rd(t + 60001u, 0, 0) == 0.0);
    hall_speed_edge(&H, t + 65000u, st_at(14));
    CHECK(fabs(rd(t + 65000u, 0, 0) - step / 5e-3) < 1e-3 * step / 5e-3);
}

static void test_long_stop(void)
{
    setup(90u, 20000u, 250000u, 0);
    uint32_t t = 0u;
    hall_speed_edge(&H, t, st_at(0));
    for (long i = 1; i <= 12; i++) hall_speed_edge(&H, t += 5000u, st_at(i));
    /* parked for 2^32 + 3000 us with the drivers' reads (expire) every second */
    uint64_t tt = t;
    for (uint64_t k = 0; k < 4295u; k++) {
        tt += 1000000u;
        hall_speed_expire(&H, (uint32_t)tt);
        CHECK(rd((uint32_t)tt, 0, 0) == 0.0 || k == 0);
    }
    const uint32_t back = (uint32_t)((uint64_t)t + 0x100000000ull + 3000u);
    hall_speed_expire(&H, back - 1000u);
    hal_status_t s;
    CHECK(hall_speed_edge(&H, back, st_at(13)) == HALL_SPEED_COUNTED);
    CHECK(rd(back, &s, 0) == 0.0); /* not 2 pi / 90 / 3 ms from the edge before the stop */
    CHECK(s == HAL_OK);
}

static void test_invalid(void)
{
    setup(90u, 20000u, 250000u, 0);
    uint32_t t = 0u, ticks = 0u;
    long i = 0;
    hal_status_t s;
    hall_speed_edge(&H, t, st_at(0));
    for (int e = 0; e < 12; e++) hall_speed_edge(&H, t += 5000u, st_at(++i));
    rd(t, &s, &ticks);
    CHECK(s == HAL_OK && ticks == 12u);
    /* invalid state 7: reported while it lasts, no speed, ticks kept */
    CHECK(hall_speed_edge(&H, t += 5000u, 7u) == HALL_SPEED_ERROR);
    double v = rd(t + 1u, &s, &ticks);
    CHECK(s == HAL_E_RANGE && v == 0.0 && ticks == 12u);
    rd(t + 2u, &s, 0);
    CHECK(s == HAL_E_RANGE);
    CHECK(hall_speed_edge(&H, t += 100u, 0u) == HALL_SPEED_ERROR); /* 7 -> 0: one more */
    CHECK_EQ(H.errors, 2u);
    CHECK(hall_speed_edge(&H, t += 100u, 0u) == HALL_SPEED_ERROR); /* the same invalid state again */
    CHECK_EQ(H.errors, 2u);
    CHECK(hall_speed_edge(&H, t += 5000u, st_at(i)) == HALL_SPEED_SYNC);
    rd(t + 1u, &s, &ticks);
    CHECK(s == HAL_E_RANGE); /* the 7 -> 0 error, not yet seen */
    rd(t + 2u, &s, &ticks);
    CHECK(s == HAL_OK && ticks == 12u);
    /* back to counting */
    for (int e = 0; e < 3; e++) CHECK(hall_speed_edge(&H, t += 5000u, st_at(++i)) == HALL_SPEED_COUNTED);
    rd(t, &s, &ticks);
    CHECK(s == HAL_OK && ticks == 15u);
    /* illegal jump (two steps): reported once, no tick, re-synchronised */
    i += 2;
    CHECK(hall_speed_edge(&H, t += 5000u, st_at(i)) == HALL_SPEED_ERROR);
    rd(t + 1u, &s, &ticks);
    CHECK(s == HAL_E_RANGE && ticks == 15u);
    rd(t + 2u, &s, &ticks);
    CHECK(s == HAL_OK);
    CHECK(hall_speed_edge(&H, t += 5000u, st_at(++i)) == HALL_SPEED_COUNTED);
    rd(t, &s, &ticks);
    CHECK(s == HAL_OK && ticks == 16u);
    /* three steps (the opposite state) */
    i += 3;
    CHECK(hall_speed_edge(&H, t += 5000u, st_at(i)) == HALL_SPEED_ERROR);
    rd(t, &s, &ticks);
    CHECK(s == HAL_E_RANGE && ticks == 16u);
    /* a glitch pulse 20 us wide (min_edge 174 us at 90 counts): ticks +1 -1, one report */
    CHECK(hall_speed_edge(&H, t += 5000u, st_at(++i)) == HALL_SPEED_COUNTED);
    rd(t, &s, 0);
    CHECK(hall_speed_edge(&H, t += 2000u, st_at(i + 1)) == HALL_SPEED_COUNTED);
    CHECK(hall_speed_edge(&H, t += 20u, st_at(i)) == HALL_SPEED_ERROR);
    rd(t, &s, &ticks);
    CHECK(s == HAL_E_RANGE && ticks == 17u);
    CHECK(rd(t + 1u, &s, 0) == 0.0 && s == HAL_OK); /* the run restarted */
    /* duplicates are ignored */
    CHECK(hall_speed_edge(&H, t + 3000u, st_at(i)) == HALL_SPEED_SAME);
    CHECK_EQ(H.errors, 5u); /* 7, 7 -> 0, the jump, the three steps, the glitch */
    /* resync (a driver lost events) counts as an error */
    hall_speed_resync(&H, st_at(i + 1));
    rd(t + 4001u, &s, &ticks);
    CHECK(s == HAL_E_RANGE && ticks == 17u);
    CHECK(hall_speed_edge(&H, t + 9000u, st_at(i + 2)) == HALL_SPEED_COUNTED);
    rd(t + 9001u, &s, &ticks);
    CHECK(s == HAL_OK && ticks == 18u);
    /* state > 7 */
    CHECK(hall_speed_edge(&H, t + 10000u, 9u) == HALL_SPEED_ERROR);
    /* an invalid state as the very first input is an error too (sensor unplugged) */
    setup(90u, 20000u, 250000u, 0);
    CHECK(hall_speed_edge(&H, 0u, 7u) == HALL_SPEED_ERROR);
    rd(1u, &s, 0);
    CHECK(s == HAL_E_RANGE);
    rd(2u, &s, 0);
    CHECK(s == HAL_E_RANGE); /* and stays reported while it lasts */
}

static void test_reverse_setting(void)
{
    setup(90u, 20000u, 250000u, 1); /* 1-5-4-6-2-3 is forward */
    uint32_t t = 0u, ticks;
    hall_speed_edge(&H, t, st_at(0));
    for (long i = 1; i <= 20; i++) hall_speed_edge(&H, t += 4000u, st_at(-i));
    double v = rd(t, 0, &ticks);
    const double w = TWO_PI / 90.0 / 4e-3;
    CHECK(fabs(v - w) < 1e-3 * w && ticks == 20u);
    for (long i = 19; i >= 10; i--) hall_speed_edge(&H, t += 4000u, st_at(-i));
    v = rd(t, 0, &ticks);
    CHECK(fabs(v + w) < 1e-3 * w && ticks == 10u);
}

static void test_quadrature(void)
{
    hall_speed_config_t c;
    hall_speed_config_default(&c);
    c.kind = HALL_SPEED_QUAD;
    c.counts_per_rev = 400u;
    CHECK(hall_speed_init(&H, &c) == HAL_OK);
    seen = 0;
    static const uint8_t q[4] = {0, 1, 3, 2};
    uint32_t t = 0u, ticks;
    hall_speed_edge(&H, t, q[0]);
    for (int i = 1; i <= 40; i++) CHECK(hall_speed_edge(&H, t += 1000u, q[i % 4]) == HALL_SPEED_COUNTED);
    const double w = TWO_PI / 400.0 / 1e-3;
    hal_status_t s;
    double v = rd(t, &s, &ticks);
    CHECK(s == HAL_OK && fabs(v - w) < 1e-3 * w && ticks == 40u);
    CHECK(hall_speed_edge(&H, t += 1000u, q[(40 + 2) % 4]) == HALL_SPEED_ERROR); /* both lines at once */
    CHECK(hall_speed_edge(&H, t += 1000u, 4u) == HALL_SPEED_ERROR);              /* no such state */
    rd(t, &s, &ticks);
    CHECK(s == HAL_E_RANGE && ticks == 40u);
}

static void test_over_range(void)
{
    hall_speed_config_t c;
    hall_speed_config_default(&c);
    c.min_edge_us = 1u;
    CHECK(hall_speed_init(&H, &c) == HAL_OK);
    seen = 0;
    uint32_t t = 0u;
    hall_speed_edge(&H, t, st_at(0));
    for (long i = 1; i <= 20; i++) hall_speed_edge(&H, t += 200u, st_at(i)); /* 349 rad/s */
    hal_status_t s;
    double v = rd(t, &s, 0);
    CHECK(s == HAL_E_RANGE && v > 300.0);
    /* default min_edge: half the edge period at 200 rad/s */
    hall_speed_config_default(&c);
    CHECK(hall_speed_init(&H, &c) == HAL_OK && H.min_edge_us == 174u);
    c.counts_per_rev = HALL_SPEED_CPR_MAX;
    CHECK(hall_speed_init(&H, &c) == HAL_OK && H.min_edge_us == 3u);
}

static void test_settings(void)
{
    hall_speed_config_t c, b;
    hall_speed_config_default(&c);
    CHECK(hall_speed_init(&H, &c) == HAL_OK);
    CHECK(hall_speed_init(0, &c) == HAL_E_PARAM && hall_speed_init(&H, 0) == HAL_E_PARAM);
    b = c;
    b.kind = 2u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.reverse = 2u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.counts_per_rev = 0u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.counts_per_rev = HALL_SPEED_CPR_MAX + 1u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.window_us = 200001u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.timeout_us = 999u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.timeout_us = 2000001u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    b = c;
    b.min_edge_us = 100001u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM);
    /* a refused setting leaves a working estimator untouched */
    setup(90u, 20000u, 250000u, 0);
    hall_speed_edge(&H, 0u, 1u);
    hall_speed_edge(&H, 5000u, 3u);
    b = c;
    b.counts_per_rev = 0u;
    CHECK(hall_speed_init(&H, &b) == HAL_E_PARAM && H.ticks == 1u);
    /* before any input: speed 0, ticks 0, no error */
    setup(90u, 20000u, 250000u, 0);
    hal_status_t s;
    uint32_t ticks = 99u;
    CHECK(rd(123u, &s, &ticks) == 0.0 && s == HAL_OK && ticks == 0u);
}

int main(int argc, char **argv)
{
    static const struct tcase cases[] = {
        {"constant", test_constant},
        {"wrap", test_wrap},
        {"placement", test_placement},
        {"reversal", test_reversal},
        {"stop", test_stop},
        {"long_stop", test_long_stop},
        {"invalid", test_invalid},
        {"reverse_setting", test_reverse_setting},
        {"quadrature", test_quadrature},
        {"over_range", test_over_range},
        {"settings", test_settings},
    };
    return tcase_main(cases, sizeof cases / sizeof cases[0], argc, argv);
}
