/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_linux.h — the embedded-Linux HAL backend: fills the hal_*_t
 * interfaces of hal.h with real kernel interfaces.
 *
 *   CAN    SocketCAN raw socket (can_socket.c): non-blocking, error frames
 *          received (CAN_RAW_ERR_FILTER) and decoded into bus-off /
 *          error-passive / error counters, receive buffer raised
 *          (SO_RCVBUFFORCE as root, else SO_RCVBUF), kernel drops read from
 *          SO_RXQ_OVFL on every frame -> hal_can_status_t.rx_overflows.
 *   GPIO   libgpiod v2 (gpio_gpiod.c): motor enable + LED outputs, driver
 *          fault + stop button inputs, the IMU data-ready line as an edge
 *          event (monotonic timestamps) that can pace the loop.
 *   I2C    i2c-dev (i2c_dev.c): register reads/writes with I2C_RDWR; SMBus
 *          I2C-block transfers when the adapter has no plain I2C (i2c-stub).
 *   PWM    sysfs PWM class (pwm_sysfs.c): two channels per wheel (H-bridge
 *          IN1/IN2: forward channel, reverse channel); root configurable
 *          (default /sys/class/pwm) so tests point it at a folder.
 *   Loop   real-time loop (rt_loop.c): SCHED_FIFO + mlockall when permitted
 *          (warning and normal scheduling when not), clock_nanosleep
 *          TIMER_ABSTIME deadlines on CLOCK_MONOTONIC, or the data-ready edge;
 *          overrun counting. A software watchdog (POSIX timer) that forces
 *          the motor outputs off and ends the process when not kicked.
 *   Hall   wheel odometry (hall_gpiod.c, hal_odometry.h): 3 hall lines per
 *          wheel on libgpiod v2, both edges, kernel CLOCK_MONOTONIC
 *          timestamps; every read drains the pending events without
 *          blocking and gives speed and ticks from hal/hall/hall_speed.h.
 *
 * Units: time in microseconds (hal clock, wrapping uint32) and nanoseconds
 * (PWM period, edge timestamps); hal_clock_t.cycles counts nanoseconds of
 * CLOCK_MONOTONIC (low 32 bits) on Linux. Duty -1..1 as in hal_motor.h.
 *
 * All storage is in the structs the caller owns (no heap after start-up;
 * libgpiod allocates its request objects once in hal_linux_gpio_open()).
 * Every open function checks its arguments and returns HAL_E_PARAM for bad
 * input, HAL_E_NODEV when the device is missing, HAL_E_IO for other OS
 * errors, with the reason on stderr.
 */
#ifndef UPRIGHT_HAL_LINUX_H
#define UPRIGHT_HAL_LINUX_H

#include <stdint.h>
#include "hal.h"
#include "hall_speed.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- CAN: SocketCAN raw socket ---------------------------------------- */

#define HAL_LINUX_CAN_RCVBUF_DEFAULT (4 * 1024 * 1024) /* bytes requested */
#define HAL_LINUX_CAN_RCVBUF_KERNEL  (-1)              /* rcvbuf_bytes: leave the kernel's default */

typedef struct hal_linux_can {
    int fd;
    int rcvbuf;            /* receive buffer the kernel granted [bytes] */
    uint32_t rx_overflows; /* SO_RXQ_OVFL: frames the kernel dropped for this socket */
    uint32_t tx_dropped;   /* send() refused: queue full (EAGAIN / ENOBUFS) */
    uint32_t error_frames; /* error frames received */
    uint32_t rx_frames;    /* data frames returned by recv() */
    uint8_t bus_off, error_passive, tec, rec;
} hal_linux_can_t;

/* Opens a raw socket bound to ifname (e.g. "can0", "vcan0"), non-blocking,
 * error frames enabled, kernel receive timestamps on, receive buffer
 * rcvbuf_bytes (0 = HAL_LINUX_CAN_RCVBUF_DEFAULT, HAL_LINUX_CAN_RCVBUF_KERNEL
 * = the kernel's own default). recv_own = 1 also receives this socket's own
 * transmissions (tests). */
hal_status_t hal_linux_can_open(hal_linux_can_t *c, const char *ifname, int rcvbuf_bytes, int recv_own);
/* Fills a hal_can_t whose callbacks act on c. */
void hal_linux_can_hal(hal_linux_can_t *c, hal_can_t *out);
void hal_linux_can_close(hal_linux_can_t *c);
/* The callbacks themselves (ctx = hal_linux_can_t *). recv() returns data
 * frames only; error frames update the status and are skipped. */
hal_status_t hal_linux_can_send(void *ctx, const hal_can_frame_t *f);
hal_status_t hal_linux_can_recv(void *ctx, hal_can_frame_t *f);
hal_status_t hal_linux_can_status(void *ctx, hal_can_status_t *st);

/* Acceptance filter (CAN_RAW_FILTER), the one list of ids the STM32's
 * bxCAN list filter takes too (stm32_can_set_filter, from tlm_cmd_ids):
 * after it, recv() and recv_any() see only 11-bit data frames whose id is
 * one of ids[0..n); remote (RTR) frames and 29-bit frames with the same
 * number are dropped by the kernel. Error frames still update the status
 * (CAN_RAW_ERR_FILTER is separate). n = 0 passes no data frame. HAL_E_PARAM
 * (filter unchanged) for n > HAL_LINUX_CAN_FILTER_MAX, ids NULL with n > 0,
 * or an id above 0x7FF; HAL_E_IO when the socket refuses it. Without a call
 * every frame passes (monitors). */
#define HAL_LINUX_CAN_FILTER_MAX 32u
typedef struct hal_linux_can_filter {
    uint32_t can_id, can_mask; /* struct can_filter (linux/can.h), field for field */
} hal_linux_can_filter_t;
hal_status_t hal_linux_can_set_filter(hal_linux_can_t *c, const uint16_t *ids, uint32_t n);
/* The table set_filter programs: out[i] = {ids[i], CAN_SFF_MASK |
 * CAN_EFF_FLAG | CAN_RTR_FLAG} (the id and both flags must match: a
 * standard data frame). Returns n, or -1 for the arguments set_filter
 * refuses (or max < n). */
int hal_linux_can_filter_table(const uint16_t *ids, uint32_t n, hal_linux_can_filter_t *out, uint32_t max);

/* Every frame as the socket delivers it, for monitors (upright-canmon):
 * data, remote and error frames alike (error frames also update the status,
 * as in recv()). can_id keeps the SocketCAN flags of linux/can.h
 * (CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG). */
typedef struct hal_linux_can_rx {
    uint32_t can_id; /* SocketCAN form: id | CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG */
    uint8_t len;     /* 0..8 */
    uint8_t data[8];
    uint8_t not_classic; /* 1: not a classic CAN frame (CAN FD, short read): no id, no data */
    int64_t t_us;        /* kernel receive time (SO_TIMESTAMP, CLOCK_REALTIME) [us], -1 when none */
} hal_linux_can_rx_t;
/* Non-blocking: HAL_OK (one frame in *rx), HAL_E_AGAIN (none waiting),
 * HAL_E_BUS (interface down), HAL_E_IO. */
hal_status_t hal_linux_can_recv_any(hal_linux_can_t *c, hal_linux_can_rx_t *rx);

/* ---- GPIO: libgpiod v2 ------------------------------------------------- */

#define HAL_LINUX_GPIO_NONE (-1)

typedef struct hal_linux_gpio_config {
    const char *chip;                       /* e.g. "/dev/gpiochip0" */
    int offset[HAL_GPIO_NUM_LINES];         /* line offset per hal_gpio_line_t, or HAL_LINUX_GPIO_NONE */
    uint8_t active_low[HAL_GPIO_NUM_LINES]; /* 1 = electrically low means asserted */
    int drdy_offset;                        /* IMU data-ready line, or HAL_LINUX_GPIO_NONE */
    uint8_t drdy_falling;                   /* 1 = falling edge marks a sample, else rising */
    const char *consumer;                   /* label shown by gpioinfo (default "upright") */
} hal_linux_gpio_config_t;

struct gpiod_chip;
struct gpiod_line_request;
struct gpiod_edge_event_buffer;

#define HAL_LINUX_GPIO_EVENT_BUF 16

typedef struct hal_linux_gpio {
    struct gpiod_chip *chip;
    struct gpiod_line_request *req;
    struct gpiod_edge_event_buffer *events;
    int offset[HAL_GPIO_NUM_LINES];
    int drdy_offset;
    int enable_index; /* index of the enable line in the request (signal-safe off), or -1 */
    uint8_t enable_active_low;
    uint32_t edges;        /* data-ready edges seen */
    uint64_t last_edge_ns; /* CLOCK_MONOTONIC timestamp of the last edge */
} hal_linux_gpio_t;

void hal_linux_gpio_config_default(hal_linux_gpio_config_t *cfg);
/* Requests all configured lines at once; outputs start deasserted (motor
 * enable off). */
hal_status_t hal_linux_gpio_open(hal_linux_gpio_t *g, const hal_linux_gpio_config_t *cfg);
void hal_linux_gpio_hal(hal_linux_gpio_t *g, hal_gpio_t *out);
void hal_linux_gpio_close(hal_linux_gpio_t *g);
hal_status_t hal_linux_gpio_write(void *ctx, hal_gpio_line_t line, int value);
hal_status_t hal_linux_gpio_read(void *ctx, hal_gpio_line_t line, int *value);
/* Waits up to timeout_us for data-ready edges; *n = edges read (>= 1 on
 * HAL_OK). HAL_E_TIMEOUT when none came, HAL_E_NODEV without a drdy line. */
hal_status_t hal_linux_gpio_wait_edge(hal_linux_gpio_t *g, uint32_t timeout_us, uint32_t *n);
/* Async-signal-safe: drives the motor enable line deasserted with one ioctl. */
void hal_linux_gpio_force_enable_off(const hal_linux_gpio_t *g);

/* ---- Wheel odometry: hall sensors on libgpiod v2 edge events ----------
 * Lines are requested as inputs with edge detection on both edges and the
 * CLOCK_MONOTONIC event clock (the hal clock's time base: t_us =
 * timestamp_ns / 1000, as hal_linux_now_us). The state of each wheel
 * starts from the line values read at open and follows the edge events
 * (a rising edge sets its bit, a falling edge clears it), each fed to
 * hall_speed_edge with its kernel timestamp. A gap in the events' sequence
 * numbers (the kernel's buffer overflowed) re-reads the lines and
 * re-synchronises (an error: HAL_E_RANGE once). read() never blocks: it
 * drains what is pending (at most HAL_LINUX_HALL_DRAIN_MAX events; the rest
 * waits for the next read), then evaluates both wheels at the current time.
 * Polarity needs no setting (inverting all three lines keeps the forward
 * sequence); the lines may share a chip with hal_linux_gpio (other offsets). */

#define HAL_LINUX_HALL_EVENT_BUF 64
#define HAL_LINUX_HALL_DRAIN_MAX 1024

typedef struct hal_linux_hall_config {
    const char *chip;               /* e.g. "/dev/gpiochip0" */
    int offset[2][3];               /* per wheel (0 left, 1 right) the lines of H1 H2 H3 (state bits 0..2) */
    uint8_t reverse[2];             /* 1: that wheel's forward is the sequence 1-5-4-6-2-3 */
    uint8_t pull_up;                /* 1: bias pull-up (open-collector sensors without external pull-ups) */
    uint32_t counts_per_rev;        /* edges per wheel revolution, 1..HALL_SPEED_CPR_MAX (default 90) */
    uint32_t window_us, timeout_us; /* hall_speed_config_t (defaults 20 ms, 250 ms) */
    uint32_t min_edge_us;           /* glitch threshold, 0 = from counts_per_rev (hall_speed_config_t) */
    const char *consumer;           /* default "upright-hall" */
} hal_linux_hall_config_t;

typedef struct hal_linux_hall {
    struct gpiod_chip *chip;
    struct gpiod_line_request *req;
    struct gpiod_edge_event_buffer *events;
    unsigned int offset[6]; /* wheel w line k at [3 w + k] */
    hall_speed_t est[2];
    uint8_t state[2];         /* 3-bit state per wheel, as the events left it */
    uint32_t seen[2];         /* errors reported per wheel */
    unsigned long next_seqno; /* expected sequence number of the next event */
    uint64_t t_open_ns;       /* events before this are in the state read at open */
    uint32_t last_read_us;
    uint8_t read_once;
    uint32_t n_events;     /* edge events applied */
    uint32_t lost;         /* events the kernel dropped (sequence gaps) */
    uint32_t drain_capped; /* reads that left events pending (drain bound reached) */
    uint32_t counts_per_rev;
} hal_linux_hall_t;

void hal_linux_hall_config_default(hal_linux_hall_config_t *cfg);
/* Requests the six lines (HAL_E_PARAM for bad or repeated offsets and
 * settings, HAL_E_NODEV for a missing chip or lines in use, HAL_E_IO). */
hal_status_t hal_linux_hall_open(hal_linux_hall_t *h, const hal_linux_hall_config_t *cfg);
/* Fills a hal_odometry_t (read, counts_per_rev, ctx = h). */
void hal_linux_hall_hal(hal_linux_hall_t *h, hal_odometry_t *out);
hal_status_t hal_linux_hall_read(void *ctx, hal_odometry_sample_t *out);
void hal_linux_hall_close(hal_linux_hall_t *h);

/* ---- I2C: i2c-dev ---------------------------------------------------- */

typedef struct hal_linux_i2c {
    int fd;
    uint16_t addr;       /* 7-bit device address */
    uint8_t smbus_only;  /* adapter lacks I2C_FUNC_I2C: SMBus I2C-block transfers */
    uint32_t timeout_us; /* timeout currently set with I2C_TIMEOUT */
    uint32_t errors;     /* failed transfers */
} hal_linux_i2c_t;

/* dev e.g. "/dev/i2c-1"; addr 0x03..0x77. */
hal_status_t hal_linux_i2c_open(hal_linux_i2c_t *b, const char *dev, uint16_t addr);
void hal_linux_i2c_hal(hal_linux_i2c_t *b, hal_bus_t *out);
void hal_linux_i2c_close(hal_linux_i2c_t *b);

/* ---- PWM: sysfs class + gate enable ---------------------------------- */

#define HAL_LINUX_PWM_ROOT_DEFAULT "/sys/class/pwm"

typedef struct hal_linux_pwm_config {
    const char *root;       /* folder holding pwmchipN/ (default HAL_LINUX_PWM_ROOT_DEFAULT) */
    int chip;               /* N of pwmchipN */
    int channel[4];         /* left fwd, left rev, right fwd, right rev */
    uint32_t period_ns;     /* PWM period, 1000..100000000 ns */
    uint8_t inverted;       /* 1 = polarity "inversed" */
    const hal_gpio_t *gate; /* gate-driver enable via HAL_GPIO_MOTOR_ENABLE (may be NULL) */
} hal_linux_pwm_config_t;

typedef struct hal_linux_pwm {
    int duty_fd[4], enable_fd[4];
    uint32_t period_ns;
    uint32_t duty_ns[4]; /* last written */
    uint8_t enabled;
    const hal_gpio_t *gate;
    uint32_t write_errors;
} hal_linux_pwm_t;

void hal_linux_pwm_config_default(hal_linux_pwm_config_t *cfg);
/* Exports the channels if needed (waits up to 1 s for the kernel to create
 * pwmM/), sets period, duty 0, polarity, enable 0; the gate stays off. */
hal_status_t hal_linux_pwm_open(hal_linux_pwm_t *p, const hal_linux_pwm_config_t *cfg);
void hal_linux_pwm_hal(hal_linux_pwm_t *p, hal_motor_t *out);
void hal_linux_pwm_close(hal_linux_pwm_t *p);
hal_status_t hal_linux_pwm_set(void *ctx, const float duty[2]);
hal_status_t hal_linux_pwm_enable(void *ctx, int on);
/* Async-signal-safe: duty 0 and PWM disabled with plain write() calls. */
void hal_linux_pwm_force_off(const hal_linux_pwm_t *p);

/* ---- Real-time loop ---------------------------------------------------- */

typedef struct hal_linux_rt_config {
    float rate_hz;            /* loop rate, 1..10000 Hz */
    int priority;             /* SCHED_FIFO priority 1..99; 0 = normal scheduling */
    uint8_t lock_memory;      /* 1 = mlockall(MCL_CURRENT | MCL_FUTURE) */
    hal_linux_gpio_t *drdy;   /* pace on its data-ready edges (NULL = deadlines) */
    uint32_t drdy_timeout_us; /* no edge for this long => HAL_E_TIMEOUT (0 = 3 periods) */
} hal_linux_rt_config_t;

typedef struct hal_linux_rt {
    int64_t period_ns;
    int64_t next_ns; /* next absolute deadline, CLOCK_MONOTONIC */
    hal_linux_gpio_t *drdy;
    uint32_t drdy_timeout_us;
    uint32_t ticks;    /* ticks returned */
    uint32_t overruns; /* ticks missed (deadline passed, or several edges at once) */
    uint8_t fifo_active, memory_locked, started;
} hal_linux_rt_t;

void hal_linux_rt_config_default(hal_linux_rt_config_t *cfg);
/* Applies SCHED_FIFO / mlockall where permitted (warning on stderr when
 * not: the loop then runs with normal scheduling) and fills a hal_clock_t. */
hal_status_t hal_linux_rt_start(hal_linux_rt_t *rt, const hal_linux_rt_config_t *cfg, hal_clock_t *out);
uint32_t hal_linux_now_us(void *ctx);
hal_status_t hal_linux_rt_wait_tick(void *ctx, uint32_t *missed);
uint32_t hal_linux_cycles(void *ctx);
int64_t hal_linux_monotonic_ns(void);

/* Software watchdog: if not kicked within timeout_ms, the signal handler
 * forces the PWM and the gate enable off (async-signal-safe calls only),
 * writes a message to stderr and ends the process with status 3. */
typedef struct hal_linux_wdog {
    const hal_linux_pwm_t *pwm;   /* may be NULL */
    const hal_linux_gpio_t *gpio; /* may be NULL */
    uint32_t timeout_ms;
    uint8_t started;
    int64_t last_kick_ns; /* CLOCK_MONOTONIC of the last kick (or start) */
    int64_t max_gap_ns;   /* longest time between kicks seen */
} hal_linux_wdog_t;

void hal_linux_wdog_hal(hal_linux_wdog_t *w, const hal_linux_pwm_t *pwm, const hal_linux_gpio_t *gpio,
                        hal_watchdog_t *out);
/* Orderly process exit only, after the motors were disabled: disarms it. */
void hal_linux_wdog_shutdown(hal_linux_wdog_t *w);

#ifdef __cplusplus
}
#endif
#endif
