/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_host.h — the host HAL backend: in-memory models of every HAL interface
 * for replay, simulation and tests. No hardware, no OS calls, no heap, no
 * real time: the caller (simulation, replay tool, test) drives time.
 *
 * Each part is a small struct (statically allocated by the caller) plus an
 * init function that fills the matching hal_*_t ops with ctx = the struct.
 * The caller reads the recorded state straight from the struct fields.
 *
 *   Clock     (hal_clock_t)   virtual microsecond clock, wraps at 2^32 us.
 *             now_us() returns now_us. The caller advances it with
 *             hal_host_clock_advance(). wait_tick() moves now to the next
 *             tick deadline (deadlines every period_us from the start time).
 *             If the caller already went past one or more deadlines (the step
 *             overran), wait_tick skips to the first deadline after now and
 *             reports how many were passed in *missed (also summed in
 *             missed_total). cycles() returns the cycles field (set by the
 *             caller; 0 by default).
 *   Motor     (hal_motor_t)   records the last duty per wheel (clamped to
 *             -1..1; a NaN/inf duty is refused with HAL_E_RANGE and both
 *             wheels are set to 0), the enable state, and counters.
 *             hal_host_motor_output() is what reaches the wheel: 0 when
 *             disabled. Starts disabled, duty 0.
 *   GPIO      (hal_gpio_t)    HAL_GPIO_* lines. write() is allowed on the
 *             outputs (MOTOR_ENABLE, LED) only (HAL_E_PARAM otherwise);
 *             read() returns inputs set with hal_host_gpio_set_input() and
 *             the last value written to outputs. Values are 0/1.
 *   Watchdog  (hal_watchdog_t) against a hal_host_clock_t. start(timeout_ms)
 *             1..32000 ms (HAL_E_RANGE otherwise); once started it stays
 *             started (a second start only changes the timeout and kicks).
 *             hal_host_watchdog_poll() (called by the simulation every step,
 *             and by kick()) detects that more than timeout has passed since
 *             the last kick: expired latches to 1 and expiries counts. The
 *             simulation treats that as an MCU reset (motors off) and can
 *             call hal_host_watchdog_reset() after which caused_reset() is 1.
 *   CAN       (hal_can_t)     two ring buffers of HAL_HOST_CAN_QUEUE frames.
 *             tx: the firmware send()s, the test/simulation takes frames out
 *             with hal_host_can_take(); a full queue drops the frame
 *             (HAL_E_AGAIN, tx_dropped++). rx: the test injects frames with
 *             hal_host_can_inject(); a full queue loses the frame
 *             (rx_overflows++); the firmware recv()s them. send() refuses
 *             len > 8, an 11-bit id > 0x7FF or a 29-bit id > 0x1FFFFFFF with
 *             HAL_E_PARAM. status() reports the counters and the bus_off /
 *             error_passive / tec / rec fields the test may set; while
 *             bus_off is set send() refuses every frame (HAL_E_BUS,
 *             tx_dropped++), as a bus-off controller does.
 *   Power     (hal_power_t)   supply_v() returns volts set with
 *             hal_host_power_set(); status (default HAL_OK) lets a test make
 *             the measurement fail (e.g. HAL_E_IO).
 *
 *   IMU       (hal_imu_t)     a push source for the simulation: the caller
 *             hal_host_imu_push()es a scaled sample, read() hands it out once
 *             (HAL_E_AGAIN until the next push). status (default HAL_OK) is
 *             returned instead when set (e.g. HAL_E_TIMEOUT to fake a bus
 *             error, HAL_E_EOF for the end of a recording). A push over a
 *             sample nobody read counts in overwritten. (For raw-register
 *             realism run the ICM-20948 driver on icm20948_model.h instead.)
 *
 * hal_host_board() gathers the parts into a hal_board_t (imu from the
 * caller: a trace reader, the ICM-20948 driver on icm20948_model.h, or, when
 * NULL, the built-in push source).
 */
#ifndef UPRIGHT_HAL_HOST_H
#define UPRIGHT_HAL_HOST_H

#include <stdint.h>
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- clock ---- */
typedef struct hal_host_clock {
    uint32_t now_us;
    uint32_t period_us;    /* tick period, > 0 */
    uint32_t next_tick_us; /* next deadline */
    uint32_t ticks;        /* wait_tick calls */
    uint32_t missed_total; /* deadlines passed without a wait_tick */
    uint32_t cycles;       /* returned by cycles() */
} hal_host_clock_t;

/* HAL_E_PARAM when period_us is 0. First deadline: start_us + period_us. */
hal_status_t hal_host_clock_init(hal_host_clock_t *c, uint32_t start_us, uint32_t period_us, hal_clock_t *ops);
void hal_host_clock_advance(hal_host_clock_t *c, uint32_t us);

/* ---- motor ---- */
typedef struct hal_host_motor {
    float duty[2]; /* last accepted command, -1..1 */
    int enabled;
    uint32_t set_calls;
    uint32_t clamped;  /* set() calls that had to clamp */
    uint32_t rejected; /* set() calls with NaN/inf (duty forced to 0) */
    uint32_t enable_calls;
    uint32_t enable_on, enable_off; /* transitions */
} hal_host_motor_t;

void hal_host_motor_init(hal_host_motor_t *m, hal_motor_t *ops);
/* Duty that reaches wheel i (0 left, 1 right): 0 when disabled. */
float hal_host_motor_output(const hal_host_motor_t *m, int wheel);

/* ---- GPIO ---- */
typedef struct hal_host_gpio {
    int value[HAL_GPIO_NUM_LINES];
    uint32_t writes[HAL_GPIO_NUM_LINES];
} hal_host_gpio_t;

void hal_host_gpio_init(hal_host_gpio_t *g, hal_gpio_t *ops);
/* HAL_E_PARAM for an output line or a bad line. */
hal_status_t hal_host_gpio_set_input(hal_host_gpio_t *g, hal_gpio_line_t line, int value);
int hal_host_gpio_get(const hal_host_gpio_t *g, hal_gpio_line_t line);

/* ---- watchdog ---- */
typedef struct hal_host_watchdog {
    const hal_host_clock_t *clock;
    int started;
    uint32_t timeout_us;
    uint32_t last_kick_us;
    uint32_t kicks;
    int expired; /* latched until hal_host_watchdog_reset() */
    uint32_t expiries;
    uint32_t expired_at_us;
    int caused_reset_flag; /* what caused_reset() returns */
} hal_host_watchdog_t;

void hal_host_watchdog_init(hal_host_watchdog_t *w, const hal_host_clock_t *clock, hal_watchdog_t *ops);
/* 1 when expired (now, or earlier and not reset since). */
int hal_host_watchdog_poll(hal_host_watchdog_t *w);
/* Emulated MCU reset: stopped, expired cleared; caused_reset() reports
 * whether the watchdog had expired. */
void hal_host_watchdog_reset(hal_host_watchdog_t *w);

/* ---- CAN ---- */
#define HAL_HOST_CAN_QUEUE 32u

typedef struct hal_host_can_ring {
    hal_can_frame_t f[HAL_HOST_CAN_QUEUE];
    uint32_t head, count;
} hal_host_can_ring_t;

typedef struct hal_host_can {
    hal_host_can_ring_t tx, rx;
    hal_can_status_t st; /* counters; bus_off etc. settable by the test */
    uint32_t sent, received;
} hal_host_can_t;

void hal_host_can_init(hal_host_can_t *c, hal_can_t *ops);
/* Test side: put a frame in the receive queue (HAL_E_AGAIN + rx_overflows++ when full). */
hal_status_t hal_host_can_inject(hal_host_can_t *c, const hal_can_frame_t *f);
/* Test side: take the oldest sent frame (HAL_E_AGAIN when none). */
hal_status_t hal_host_can_take(hal_host_can_t *c, hal_can_frame_t *f);

/* ---- power ---- */
typedef struct hal_host_power {
    float volts;
    hal_status_t status;
    uint32_t reads;
} hal_host_power_t;

void hal_host_power_init(hal_host_power_t *p, float volts, hal_power_t *ops);
void hal_host_power_set(hal_host_power_t *p, float volts);

/* ---- IMU push source ---- */
typedef struct hal_host_imu {
    hal_imu_sample_t sample;
    int pending;
    hal_status_t status;
    uint32_t pushes, reads_ok, reads_again, overwritten;
} hal_host_imu_t;

void hal_host_imu_init(hal_host_imu_t *s, hal_imu_t *ops);
void hal_host_imu_push(hal_host_imu_t *s, const hal_imu_sample_t *sample);

/* ---- all together ---- */
typedef struct hal_host {
    hal_host_clock_t clock;
    hal_host_motor_t motor;
    hal_host_gpio_t gpio;
    hal_host_watchdog_t watchdog;
    hal_host_can_t can;
    hal_host_power_t power;
    hal_host_imu_t imu;
    hal_clock_t clock_ops;
    hal_motor_t motor_ops;
    hal_gpio_t gpio_ops;
    hal_watchdog_t watchdog_ops;
    hal_can_t can_ops;
    hal_power_t power_ops;
    hal_imu_t imu_ops;
} hal_host_t;

/* Initialise every part (clock from start_us with period_us, supply volts)
 * and fill board. imu NULL: the board uses the built-in push source h->imu
 * (feed it with hal_host_imu_push(&h->imu, ...)). HAL_E_PARAM on bad args. */
hal_status_t hal_host_board(hal_host_t *h, uint32_t start_us, uint32_t period_us, float supply_v, const hal_imu_t *imu,
                            hal_board_t *board);

#ifdef __cplusplus
}
#endif
#endif
