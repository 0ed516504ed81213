/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_hal_host.c — the host HAL backend (hal/host/hal_host.h): virtual
 * clock and tick, watchdog expiry, CAN rings and overflow counting, motor,
 * GPIO, power. One ctest per case: test_hal_host <case>
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hal_host.h"

#include "tcase.h"

static void t_clock_ticks(void)
{
    hal_host_clock_t c;
    hal_clock_t ops;
    CHECK_EQ(hal_host_clock_init(&c, 0u, 0u, &ops), HAL_E_PARAM);
    CHECK_EQ(hal_host_clock_init(&c, 100u, 2000u, &ops), HAL_OK);
    CHECK_EQ(ops.now_us(ops.ctx), 100);
    uint32_t missed = 99;
    /* on time: each wait moves to the next deadline */
    for (uint32_t k = 1; k <= 5; k++) {
        hal_host_clock_advance(&c, 300u); /* the step took 300 us */
        CHECK_EQ(ops.wait_tick(ops.ctx, &missed), HAL_OK);
        CHECK_EQ(missed, 0);
        CHECK_EQ(ops.now_us(ops.ctx), 100u + k * 2000u);
    }
    /* step ends exactly on the deadline: not missed */
    hal_host_clock_advance(&c, 2000u);
    ops.wait_tick(ops.ctx, &missed);
    CHECK_EQ(missed, 0);
    CHECK_EQ(c.now_us, 100u + 6u * 2000u);
    /* overrun by 1 us past one deadline: one missed, resume on the next one */
    hal_host_clock_advance(&c, 2001u);
    ops.wait_tick(ops.ctx, &missed);
    CHECK_EQ(missed, 1);
    CHECK_EQ(c.now_us, 100u + 8u * 2000u);
    /* a 9 ms stall: deadlines at +2, +4, +6, +8 ms passed */
    hal_host_clock_advance(&c, 9000u);
    ops.wait_tick(ops.ctx, &missed);
    CHECK_EQ(missed, 4);
    CHECK_EQ(c.now_us, 100u + 13u * 2000u);
    CHECK_EQ(c.missed_total, 5);
    CHECK_EQ(c.ticks, 8);
    CHECK_EQ(ops.cycles(ops.ctx), 0);
    c.cycles = 1234u;
    CHECK_EQ(ops.cycles(ops.ctx), 1234);
    CHECK_EQ(ops.wait_tick(ops.ctx, NULL), HAL_OK); /* missed pointer optional */
}

static void t_clock_wrap(void)
{
    hal_host_clock_t c;
    hal_clock_t ops;
    const uint32_t start = 0xFFFFF000u; /* 4096 us before the wrap */
    CHECK_EQ(hal_host_clock_init(&c, start, 1000u, &ops), HAL_OK);
    uint32_t prev = ops.now_us(ops.ctx), missed = 0;
    for (int k = 0; k < 10; k++) {
        ops.wait_tick(ops.ctx, &missed);
        CHECK_EQ(missed, 0);
        uint32_t now = ops.now_us(ops.ctx);
        CHECK_EQ(now - prev, 1000u); /* unsigned difference across the wrap */
        prev = now;
    }
    CHECK(c.now_us < start); /* it did wrap */
    CHECK_EQ(c.now_us, start + 10u * 1000u);
    /* overrun across the wrap */
    CHECK_EQ(hal_host_clock_init(&c, 0xFFFFFC00u, 1000u, &ops), HAL_OK);
    hal_host_clock_advance(&c, 3500u); /* deadlines at +1000, +2000, +3000 passed */
    ops.wait_tick(ops.ctx, &missed);
    CHECK_EQ(missed, 3);
    CHECK_EQ(c.now_us, 0xFFFFFC00u + 4000u);
}

static void t_watchdog(void)
{
    hal_host_clock_t c;
    hal_clock_t cops;
    hal_host_watchdog_t w;
    hal_watchdog_t ops;
    hal_host_clock_init(&c, 5000u, 2000u, &cops);
    hal_host_watchdog_init(&w, &c, &ops);
    CHECK_EQ(ops.caused_reset(ops.ctx), 0);
    /* not started: never expires */
    hal_host_clock_advance(&c, 10000000u);
    CHECK_EQ(hal_host_watchdog_poll(&w), 0);
    CHECK_EQ(ops.start(ops.ctx, 0u), HAL_E_RANGE);
    CHECK_EQ(ops.start(ops.ctx, 32001u), HAL_E_RANGE);
    CHECK_EQ(ops.start(ops.ctx, 100u), HAL_OK);
    /* kicked in time for a while */
    for (int i = 0; i < 50; i++) {
        hal_host_clock_advance(&c, 99000u);
        ops.kick(ops.ctx);
        CHECK_EQ(hal_host_watchdog_poll(&w), 0);
    }
    CHECK_EQ(w.kicks, 50);
    /* exactly the timeout: still fine; one microsecond more: expired */
    hal_host_clock_advance(&c, 100000u);
    CHECK_EQ(hal_host_watchdog_poll(&w), 0);
    const uint32_t last_kick = w.last_kick_us;
    hal_host_clock_advance(&c, 1u);
    CHECK_EQ(hal_host_watchdog_poll(&w), 1);
    CHECK_EQ(w.expiries, 1);
    CHECK_EQ(w.expired_at_us, last_kick + 100000u);
    /* a late kick does not undo it */
    ops.kick(ops.ctx);
    CHECK_EQ(hal_host_watchdog_poll(&w), 1);
    CHECK_EQ(w.kicks, 50);
    CHECK_EQ(w.expiries, 1); /* latched, counted once */
    /* expiry detected by a kick that comes too late */
    hal_host_watchdog_reset(&w);
    CHECK_EQ(ops.caused_reset(ops.ctx), 1);
    CHECK_EQ(hal_host_watchdog_poll(&w), 0);
    CHECK_EQ(ops.start(ops.ctx, 10u), HAL_OK);
    hal_host_clock_advance(&c, 10001u);
    ops.kick(ops.ctx);
    CHECK_EQ(w.expired, 1);
    CHECK_EQ(w.expiries, 2);
    /* reset without expiry: caused_reset 0 */
    hal_host_watchdog_reset(&w);
    hal_host_watchdog_reset(&w);
    CHECK_EQ(ops.caused_reset(ops.ctx), 0);
}

static void t_watchdog_wrap(void)
{
    hal_host_clock_t c;
    hal_clock_t cops;
    hal_host_watchdog_t w;
    hal_watchdog_t ops;
    hal_host_clock_init(&c, 0xFFFFFFFFu - 50000u, 2000u, &cops);
    hal_host_watchdog_init(&w, &c, &ops);
    CHECK_EQ(ops.start(ops.ctx, 100u), HAL_OK);
    for (int i = 0; i < 10; i++) { /* kicks straddle the wrap */
        hal_host_clock_advance(&c, 20000u);
        ops.kick(ops.ctx);
        CHECK_EQ(hal_host_watchdog_poll(&w), 0);
    }
    CHECK(c.now_us < 1000000u);
    hal_host_clock_advance(&c, 100001u);
    CHECK_EQ(hal_host_watchdog_poll(&w), 1);
}

static hal_can_frame_t frame(uint32_t id, uint8_t len, uint8_t b0)
{
    hal_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.data[0] = b0;
    return f;
}

static void t_can_overflow(void)
{
    hal_host_can_t c;
    hal_can_t ops;
    hal_host_can_init(&c, &ops);
    hal_can_frame_t f, g;
    /* tx: fill, one more is dropped and counted */
    for (uint32_t i = 0; i < HAL_HOST_CAN_QUEUE; i++) {
        f = frame(0x100u + i, 1, (uint8_t)i);
        CHECK_EQ(ops.send(ops.ctx, &f), HAL_OK);
    }
    f = frame(0x7FF, 8, 0xAA);
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_AGAIN);
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_AGAIN);
    hal_can_status_t st;
    CHECK_EQ(ops.status(ops.ctx, &st), HAL_OK);
    CHECK_EQ(st.tx_dropped, 2);
    CHECK_EQ(st.rx_overflows, 0);
    /* FIFO order, then empty */
    for (uint32_t i = 0; i < 5; i++) {
        CHECK_EQ(hal_host_can_take(&c, &g), HAL_OK);
        CHECK_EQ(g.id, 0x100u + i);
        CHECK_EQ(g.data[0], i);
    }
    /* ring wraps: 5 free slots again */
    for (uint32_t i = 0; i < 5; i++) {
        f = frame(0x200u + i, 2, (uint8_t)(100u + i));
        CHECK_EQ(ops.send(ops.ctx, &f), HAL_OK);
    }
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_AGAIN);
    uint32_t n = 0;
    uint32_t last_id = 0;
    while (hal_host_can_take(&c, &g) == HAL_OK) {
        n++;
        last_id = g.id;
    }
    CHECK_EQ(n, HAL_HOST_CAN_QUEUE);
    CHECK_EQ(last_id, 0x204);
    CHECK_EQ(c.sent, HAL_HOST_CAN_QUEUE + 5u);

    /* rx: the test injects 40 frames, 8 are lost and counted */
    for (uint32_t i = 0; i < 40; i++) {
        f = frame((0x1000u + i) | HAL_CAN_EFF, 4, (uint8_t)i);
        hal_status_t s = hal_host_can_inject(&c, &f);
        CHECK_EQ(s, i < HAL_HOST_CAN_QUEUE ? HAL_OK : HAL_E_AGAIN);
    }
    CHECK_EQ(ops.status(ops.ctx, &st), HAL_OK);
    CHECK_EQ(st.rx_overflows, 40u - HAL_HOST_CAN_QUEUE);
    for (uint32_t i = 0; i < HAL_HOST_CAN_QUEUE; i++) {
        CHECK_EQ(ops.recv(ops.ctx, &g), HAL_OK);
        CHECK_EQ(g.id, (0x1000u + i) | HAL_CAN_EFF); /* the oldest kept, newest lost */
        CHECK_EQ(g.len, 4);
    }
    CHECK_EQ(ops.recv(ops.ctx, &g), HAL_E_AGAIN);
    CHECK_EQ(c.received, HAL_HOST_CAN_QUEUE);
}

static void t_can_params(void)
{
    hal_host_can_t c;
    hal_can_t ops;
    hal_host_can_init(&c, &ops);
    hal_can_frame_t f = frame(0x800u, 1, 0); /* 11-bit id out of range */
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_PARAM);
    f = frame(0x7FFu, 9, 0); /* len > 8 */
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_PARAM);
    f = frame(0x3FFFFFFFu | HAL_CAN_EFF, 1, 0); /* 29-bit id out of range */
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_PARAM);
    CHECK_EQ(hal_host_can_inject(&c, &f), HAL_E_PARAM);
    f = frame(0x1FFFFFFFu | HAL_CAN_EFF, 0, 0);
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_OK);
    CHECK_EQ(ops.send(ops.ctx, NULL), HAL_E_PARAM);
    CHECK_EQ(ops.recv(ops.ctx, NULL), HAL_E_PARAM);
    CHECK_EQ(ops.status(ops.ctx, NULL), HAL_E_PARAM);
    c.st.bus_off = 1;
    c.st.tec = 255;
    hal_can_status_t st;
    CHECK_EQ(ops.status(ops.ctx, &st), HAL_OK);
    CHECK_EQ(st.bus_off, 1);
    CHECK_EQ(st.tec, 255);
    CHECK_EQ(st.tx_dropped, 0);
    f = frame(0x123, 2, 0);
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_E_BUS); /* bus-off: nothing goes out */
    CHECK_EQ(ops.status(ops.ctx, &st), HAL_OK);
    CHECK_EQ(st.tx_dropped, 1);
    c.st.bus_off = 0;
    CHECK_EQ(ops.send(ops.ctx, &f), HAL_OK);
}

static void t_motor(void)
{
    hal_host_motor_t m;
    hal_motor_t ops;
    hal_host_motor_init(&m, &ops);
    CHECK_EQ(m.enabled, 0);
    const float d1[2] = {0.25f, -0.5f};
    CHECK_EQ(ops.set(ops.ctx, d1), HAL_OK);
    CHECK(m.duty[0] == 0.25f && m.duty[1] == -0.5f);
    CHECK(hal_host_motor_output(&m, 0) == 0.0f); /* disabled: nothing reaches the wheel */
    CHECK_EQ(ops.enable(ops.ctx, 1), HAL_OK);
    CHECK(hal_host_motor_output(&m, 0) == 0.25f);
    CHECK(hal_host_motor_output(&m, 1) == -0.5f);
    const float d2[2] = {3.0f, -7.0f};
    CHECK_EQ(ops.set(ops.ctx, d2), HAL_OK);
    CHECK(m.duty[0] == 1.0f && m.duty[1] == -1.0f);
    CHECK_EQ(m.clamped, 1);
    const float d3[2] = {NAN, 0.1f};
    CHECK_EQ(ops.set(ops.ctx, d3), HAL_E_RANGE);
    CHECK(m.duty[0] == 0.0f && m.duty[1] == 0.0f);
    const float d4[2] = {0.1f, -INFINITY};
    CHECK_EQ(ops.set(ops.ctx, d4), HAL_E_RANGE);
    CHECK_EQ(m.rejected, 2);
    CHECK_EQ(ops.enable(ops.ctx, 0), HAL_OK);
    CHECK_EQ(ops.enable(ops.ctx, 0), HAL_OK);
    CHECK_EQ(ops.enable(ops.ctx, 5), HAL_OK);
    CHECK_EQ(m.enabled, 1);
    CHECK_EQ(m.enable_on, 2);
    CHECK_EQ(m.enable_off, 1);
    CHECK_EQ(m.enable_calls, 4);
    CHECK_EQ(m.set_calls, 4);
    CHECK(hal_host_motor_output(&m, 2) == 0.0f);
}

static void t_gpio(void)
{
    hal_host_gpio_t g;
    hal_gpio_t ops;
    hal_host_gpio_init(&g, &ops);
    int v = -1;
    CHECK_EQ(ops.read(ops.ctx, HAL_GPIO_MOTOR_FAULT, &v), HAL_OK);
    CHECK_EQ(v, 0);
    CHECK_EQ(ops.write(ops.ctx, HAL_GPIO_MOTOR_ENABLE, 1), HAL_OK);
    CHECK_EQ(hal_host_gpio_get(&g, HAL_GPIO_MOTOR_ENABLE), 1);
    CHECK_EQ(ops.read(ops.ctx, HAL_GPIO_MOTOR_ENABLE, &v), HAL_OK);
    CHECK_EQ(v, 1);
    CHECK_EQ(ops.write(ops.ctx, HAL_GPIO_LED, 7), HAL_OK);
    CHECK_EQ(hal_host_gpio_get(&g, HAL_GPIO_LED), 1);
    /* inputs are not writable by the firmware, outputs not settable by the test */
    CHECK_EQ(ops.write(ops.ctx, HAL_GPIO_MOTOR_FAULT, 1), HAL_E_PARAM);
    CHECK_EQ(ops.write(ops.ctx, HAL_GPIO_NUM_LINES, 1), HAL_E_PARAM);
    CHECK_EQ(hal_host_gpio_set_input(&g, HAL_GPIO_MOTOR_ENABLE, 0), HAL_E_PARAM);
    CHECK_EQ(hal_host_gpio_set_input(&g, HAL_GPIO_STOP_BUTTON, 1), HAL_OK);
    CHECK_EQ(ops.read(ops.ctx, HAL_GPIO_STOP_BUTTON, &v), HAL_OK);
    CHECK_EQ(v, 1);
    CHECK_EQ(ops.read(ops.ctx, (hal_gpio_line_t)9, &v), HAL_E_PARAM);
    CHECK_EQ(ops.read(ops.ctx, HAL_GPIO_LED, NULL), HAL_E_PARAM);
    CHECK_EQ(g.writes[HAL_GPIO_MOTOR_ENABLE], 1);
}

static void t_power(void)
{
    hal_host_power_t p;
    hal_power_t ops;
    hal_host_power_init(&p, 36.0f, &ops);
    float v = 0.0f;
    CHECK_EQ(ops.supply_v(ops.ctx, &v), HAL_OK);
    CHECK(v == 36.0f);
    hal_host_power_set(&p, 29.5f);
    CHECK_EQ(ops.supply_v(ops.ctx, &v), HAL_OK);
    CHECK(v == 29.5f);
    p.status = HAL_E_IO;
    v = -1.0f;
    CHECK_EQ(ops.supply_v(ops.ctx, &v), HAL_E_IO);
    CHECK(v == -1.0f);
    CHECK_EQ(ops.supply_v(ops.ctx, NULL), HAL_E_PARAM);
    CHECK_EQ(p.reads, 3);
}

static void t_board(void)
{
    static hal_host_t h;
    hal_board_t b;
    memset(&b, 0, sizeof b);
    CHECK_EQ(hal_host_board(&h, 0u, 0u, 36.0f, NULL, &b), HAL_E_PARAM);
    CHECK_EQ(hal_host_board(&h, 0u, 2000u, 36.0f, NULL, &b), HAL_OK);
    CHECK(b.clock && b.motor && b.watchdog && b.gpio && b.power && b.can);
    CHECK(b.imu == &h.imu_ops); /* built-in push source */
    hal_imu_sample_t smp, got;
    memset(&smp, 0, sizeof smp);
    smp.acc[2] = 9.81f;
    hal_host_imu_push(&h.imu, &smp);
    CHECK_EQ(b.imu->read(b.imu->ctx, &got), HAL_OK);
    CHECK(got.acc[2] == 9.81f);
    hal_imu_t other = {0, 0};
    hal_board_t b2;
    static hal_host_t h2;
    CHECK_EQ(hal_host_board(&h2, 0u, 2000u, 36.0f, &other, &b2), HAL_OK);
    CHECK(b2.imu == &other);
    /* the parts are wired to each other: the watchdog sees the board clock */
    CHECK_EQ(b.watchdog->start(b.watchdog->ctx, 5u), HAL_OK);
    uint32_t missed;
    for (int i = 0; i < 3; i++) b.clock->wait_tick(b.clock->ctx, &missed);
    CHECK_EQ(hal_host_watchdog_poll(&h.watchdog), 1); /* 6 ms without a kick */
    float v;
    CHECK_EQ(b.power->supply_v(b.power->ctx, &v), HAL_OK);
    CHECK(v == 36.0f);
    const float d[2] = {0.5f, 0.5f};
    CHECK_EQ(b.motor->set(b.motor->ctx, d), HAL_OK);
    CHECK(h.motor.duty[1] == 0.5f);
}

static void t_imu_push(void)
{
    hal_host_imu_t s;
    hal_imu_t ops;
    hal_host_imu_init(&s, &ops);
    hal_imu_sample_t in, out;
    memset(&in, 0, sizeof in);
    CHECK_EQ(ops.read(ops.ctx, &out), HAL_E_AGAIN);
    in.t_us = 2000u;
    in.gyr[1] = 0.25f;
    in.flags = HAL_IMU_MAG_VALID;
    hal_host_imu_push(&s, &in);
    CHECK_EQ(ops.read(ops.ctx, &out), HAL_OK);
    CHECK_EQ(out.t_us, 2000);
    CHECK(out.gyr[1] == 0.25f);
    CHECK_EQ(out.flags, HAL_IMU_MAG_VALID);
    CHECK_EQ(ops.read(ops.ctx, &out), HAL_E_AGAIN); /* handed out once */
    in.t_us = 4000u;
    hal_host_imu_push(&s, &in);
    in.t_us = 6000u;
    hal_host_imu_push(&s, &in); /* the 4000 one was never read */
    CHECK_EQ(s.overwritten, 1);
    CHECK_EQ(ops.read(ops.ctx, &out), HAL_OK);
    CHECK_EQ(out.t_us, 6000);
    s.status = HAL_E_EOF;
    hal_host_imu_push(&s, &in);
    CHECK_EQ(ops.read(ops.ctx, &out), HAL_E_EOF);
    CHECK_EQ(ops.read(ops.ctx, NULL), HAL_E_PARAM);
    CHECK_EQ(s.reads_ok, 2);
    CHECK_EQ(s.reads_again, 2);
}

static const struct tcase k_cases[] = {
    {"clock_ticks", t_clock_ticks},
    {"clock_wrap", t_clock_wrap},
    {"watchdog", t_watchdog},
    {"watchdog_wrap", t_watchdog_wrap},
    {"can_overflow", t_can_overflow},
    {"can_params", t_can_params},
    {"motor", t_motor},
    {"gpio", t_gpio},
    {"power", t_power},
    {"board", t_board},
    {"imu_push", t_imu_push},
};

int main(int argc, char **argv)
{
    return tcase_main(k_cases, sizeof k_cases / sizeof k_cases[0], argc, argv);
}
