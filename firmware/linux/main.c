/* SPDX-License-Identifier: Apache-2.0 */
/*
 * main.c — upright-linux: the Upright firmware on an embedded Linux board.
 *
 * Runs the same fw_app_step() as the MCU, once per tick of the real-time
 * loop (hal/linux: SCHED_FIFO + mlockall when permitted, clock_nanosleep
 * absolute deadlines, or the IMU data-ready GPIO edge), with CAN telemetry
 * and commands (firmware/telemetry) on a SocketCAN interface, the GPIO lines
 * through libgpiod v2 (and, with --hall, the wheels' hall sensors as
 * odometry), the ICM-20948 on i2c-dev and the motors on sysfs PWM
 * — or, with --sim, the IMU and motors from the vehicle simulation
 * (fw_linux_sim.h) while GPIO and CAN stay real.
 *
 * Everything is allocated statically; after start-up the loop makes no heap
 * allocation. A fault, a signal (SIGINT/SIGTERM) or the end of --duration
 * ends with the motors disabled. Exit status: 0 ok, 1 run-time failure
 * (setup of a device), 2 bad command line.
 * Figures at the end on stdout as key=value lines (steps, overruns, CAN...).
 *
 * Parameters: the firmware defaults, then --params FILE (a parameter file,
 * fw_paramfile.h: table names, cal.* and fusion.*), then with --store PATH the parameter
 * store in that file (firmware/app/fw_store.h, hal/host/flash_file.h: both
 * copies in one file, written atomically), loaded and judged as the MCU
 * does at boot: its rate (sys.rate_hz) replaces --rate, a store that fails
 * validation runs on the defaults held in FAULT (stop reason params) until
 * a valid set is stored; the CAN store command (UPR_ParamReq op 3) writes
 * it. Then --param ID=VALUE as over CAN.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <unistd.h>

#include "ctl_supervisor.h"
#include "flash_file.h"
#include "fw_app.h"
#include "fw_params.h"
#include "fw_store.h"
#include "hal_linux.h"
#include "store_params.h"
#include "icm20948.h"
#include "tlm.h"
#include "tlm_fw_app.h"
#ifdef UPRIGHT_LINUX_SIM
#include "fw_linux_sim.h"
#endif

typedef struct fw_linux_opts {
    float rate_hz, duration_s, time_scale;
    const char *can_if;
    uint32_t can_base;
    const char *gpio_chip;
    int lines[HAL_GPIO_NUM_LINES];
    uint8_t active_low[HAL_GPIO_NUM_LINES];
    int drdy;
    uint8_t drdy_falling;
    uint32_t drdy_timeout_ms;
    int hall[6]; /* --hall: H1 H2 H3 left, H1 H2 H3 right, or -1 */
    uint32_t hall_cpr;
    uint8_t hall_reverse[2], hall_pull_up;
    const char *i2c_dev;
    uint16_t i2c_addr;
    const char *pwm_root;
    int pwm_chip, pwm_ch[4];
    uint32_t pwm_period_ns;
    int sim, arm, priority, mlock;
    uint64_t seed;
    const char *log_path;
    uint32_t log_every;
    uint32_t watchdog_ms;
    int quiet;
    const char *store_path;
    const char *params_path;
    int n_params;
    uint16_t param_id[16];
    float param_val[16];
} fw_linux_opts_t;

static fw_app_t app;
static fw_config_t cfg;
static tlm_t tlm;
static hal_linux_can_t can;
static hal_can_t can_if;
static hal_linux_gpio_t gpio;
static hal_gpio_t gpio_if;
static hal_linux_hall_t hall;
static hal_odometry_t hall_if;
static hal_linux_i2c_t i2c;
static hal_bus_t i2c_bus;
static icm20948_t icm;
static hal_imu_t imu_if;
static hal_linux_pwm_t pwm;
static hal_motor_t motor_if;
static hal_linux_rt_t rt;
static hal_clock_t rt_clock;
static hal_linux_wdog_t wdog;
static hal_watchdog_t wdog_if;
static hal_board_t board;
static host_flash_file_t store; /* --store */
static fw_store_status_t store_st;
#define FW_LINUX_STORE_SLOT 4096u /* bytes per copy: the MCU's slot size (upright-store's layouts) */
#ifdef UPRIGHT_LINUX_SIM
static fw_linux_sim_t sim;
#endif
/* --log: the loop puts snapshots in a static ring; a normal-priority
 * writer thread formats them to CSV, so no file I/O happens in the loop. */
#define LOG_RING 16384u
typedef struct log_entry {
    fw_snapshot_t s;
    float true_pitch;
} log_entry_t;
static log_entry_t log_ring[LOG_RING];
static _Atomic uint32_t log_head, log_tail; /* written by loop / writer */
static _Atomic int log_stop;
static uint32_t log_dropped;
static pthread_t log_thread;
static FILE *log_file;
static char log_buf[1 << 16];
static uint32_t log_every = 1, log_rows;
static volatile sig_atomic_t stop_requested;

/* GPIO stand-in when --sim runs without a chip: outputs stored, inputs 0. */
static int mem_lines[HAL_GPIO_NUM_LINES];
static hal_status_t mem_gpio_write(void *ctx, hal_gpio_line_t l, int v)
{
    (void)ctx;
    if ((int)l < 0 || l >= HAL_GPIO_NUM_LINES) return HAL_E_PARAM;
    mem_lines[l] = v != 0;
    return HAL_OK;
}
static hal_status_t mem_gpio_read(void *ctx, hal_gpio_line_t l, int *v)
{
    (void)ctx;
    if ((int)l < 0 || l >= HAL_GPIO_NUM_LINES || v == NULL) return HAL_E_PARAM;
    *v = (l == HAL_GPIO_MOTOR_FAULT || l == HAL_GPIO_STOP_BUTTON) ? 0 : mem_lines[l];
    return HAL_OK;
}

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: upright-linux [options]\n"
               "  --rate HZ              step rate (default 500)\n"
               "  --duration S           run S seconds of loop time, then stop (default: until SIGINT/SIGTERM)\n"
               "  --can IFNAME           SocketCAN interface for telemetry and commands (e.g. can0, vcan0)\n"
               "  --can-base ID          telemetry base id (default 0x100, multiple of 0x20)\n"
               "  --gpio-chip PATH       GPIO character device (e.g. /dev/gpiochip0)\n"
               "  --gpio-lines E,L,F,S   line offsets: motor enable, LED, motor fault, stop button ('-' = none)\n"
               "  --gpio-active-low LIST comma list of enable,led,fault,stop that are active low\n"
               "  --drdy OFFSET          IMU data-ready line: its rising edge paces the loop\n"
               "  --drdy-falling         pace on the falling edge instead\n"
               "  --drdy-timeout-ms MS   no edge for this long is a deadline fault (default 3 periods)\n"
               "  --hall L1,L2,L3,R1,R2,R3  wheel hall sensor lines (H1..H3 left, right) on --gpio-chip: odometry\n"
               "  --hall-cpr N           hall edges per wheel revolution (default 90)\n"
               "  --hall-reverse LIST    left,right: wheels whose forward is the sequence 1-5-4-6-2-3\n"
               "  --hall-pull-up         bias the hall lines up (open-collector sensors)\n"
               "  --i2c DEV              i2c-dev bus of the ICM-20948 (e.g. /dev/i2c-1)\n"
               "  --i2c-addr A           its address (default 0x68)\n"
               "  --pwm-root DIR         sysfs PWM root (default /sys/class/pwm)\n"
               "  --pwm-chip N           pwmchipN (default 0)\n"
               "  --pwm-channels A,B,C,D left fwd, left rev, right fwd, right rev (default 0,1,2,3)\n"
               "  --pwm-period NS        PWM period (default 50000)\n"
               "  --sim                  IMU and motors from the vehicle simulation (GPIO, CAN stay real)\n"
               "  --seed N               simulation seed (default 1)\n"
               "  --time-scale K         --sim only: run the paced loop K times faster than real time (default 1);\n"
               "                         0 = unpaced: one simulated period per step as fast as the CPU runs,\n"
               "                         no deadline ever missed (tests independent of the machine's load)\n"
               "  --arm / --no-arm       send an arm request at start (default: --arm with --sim, else --no-arm)\n"
               "  --log FILE             CSV of the firmware's snapshots\n"
               "  --log-every N          one row every N steps (default 1)\n"
               "  --watchdog-ms MS       watchdog timeout (default from the firmware configuration)\n"
               "  --param ID=VALUE       set a firmware parameter (fw_params ids, as over CAN) before the start\n"
               "  --params FILE          parameter file (upright-params 1: name = value unit) over the defaults\n"
               "  --store PATH           parameter store file: loaded at start (its rate replaces --rate), written\n"
               "                         by the CAN store command; created at the first store when missing\n"
               "  --priority P           SCHED_FIFO priority, 0 = normal scheduling (default 80)\n"
               "  --no-mlock             do not lock memory\n"
               "  --quiet                no progress messages\n");
}

static int bad(const char *opt, const char *val, const char *what)
{
    fprintf(stderr, "upright-linux: %s '%s': %s\n", opt, val ? val : "", what);
    return -1;
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *e = NULL;
    errno = 0;
    long v = strtol(s, &e, 0);
    if (errno || e == s || *e != '\0' || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

static int parse_float(const char *s, float lo, float hi, float *out)
{
    char *e = NULL;
    errno = 0;
    float v = strtof(s, &e);
    if (errno || e == s || *e != '\0' || !(v >= lo && v <= hi)) return -1;
    *out = v;
    return 0;
}

static int parse_list(const char *s, int *out, int n, int allow_none)
{
    char buf[128];
    const size_t len = strlen(s);
    if (len >= sizeof buf) return -1;
    memcpy(buf, s, len + 1u);
    char *save = NULL, *tok = strtok_r(buf, ",", &save);
    for (int i = 0; i < n; i++, tok = strtok_r(NULL, ",", &save)) {
        long v;
        if (tok == NULL) return -1;
        if (allow_none && strcmp(tok, "-") == 0) {
            out[i] = HAL_LINUX_GPIO_NONE;
        } else if (parse_long(tok, 0, 511, &v) == 0) {
            out[i] = (int)v;
        } else {
            return -1;
        }
    }
    return tok == NULL ? 0 : -1;
}

/* Long function: one flat branch per option, in the order of usage(); an
 * option parser split into pieces is harder to check against --help. */
static int parse_args(int argc, char **argv, fw_linux_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->rate_hz = 500.0f;
    o->time_scale = 1.0f;
    o->can_base = TLM_BASE_ID_DEFAULT;
    for (int i = 0; i < HAL_GPIO_NUM_LINES; i++) o->lines[i] = HAL_LINUX_GPIO_NONE;
    o->drdy = HAL_LINUX_GPIO_NONE;
    o->hall[0] = HAL_LINUX_GPIO_NONE;
    o->hall_cpr = 90;
    o->i2c_addr = 0x68;
    o->pwm_root = HAL_LINUX_PWM_ROOT_DEFAULT;
    for (int i = 0; i < 4; i++) o->pwm_ch[i] = i;
    o->pwm_period_ns = 50000;
    o->arm = -1;
    o->priority = 80;
    o->mlock = 1;
    o->seed = 1;
    o->log_every = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        long n;
        int takes = 1;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--sim") == 0) {
            o->sim = 1;
            takes = 0;
        } else if (strcmp(a, "--arm") == 0) {
            o->arm = 1;
            takes = 0;
        } else if (strcmp(a, "--no-arm") == 0) {
            o->arm = 0;
            takes = 0;
        } else if (strcmp(a, "--no-mlock") == 0) {
            o->mlock = 0;
            takes = 0;
        } else if (strcmp(a, "--drdy-falling") == 0) {
            o->drdy_falling = 1;
            takes = 0;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
            takes = 0;
        } else if (strcmp(a, "--hall-pull-up") == 0) {
            o->hall_pull_up = 1;
            takes = 0;
        }
        if (!takes) continue;
        if (v == NULL) return bad(a, "", "unknown option, or it needs a value (see --help)");
        i++;
        if (strcmp(a, "--rate") == 0) {
            if (parse_float(v, 50.0f, 2000.0f, &o->rate_hz)) return bad(a, v, "50..2000 Hz");
        } else if (strcmp(a, "--duration") == 0) {
            if (parse_float(v, 0.0f, 1e6f, &o->duration_s)) return bad(a, v, "0..1e6 s");
        } else if (strcmp(a, "--time-scale") == 0) {
            if (parse_float(v, 0.0f, 100.0f, &o->time_scale) || (o->time_scale > 0.0f && o->time_scale < 0.01f))
                return bad(a, v, "0 (unpaced) or 0.01..100");
        } else if (strcmp(a, "--can") == 0)
            o->can_if = v;
        else if (strcmp(a, "--can-base") == 0) {
            if (parse_long(v, 0, 0x7E0, &n) || (n % 0x20) != 0) return bad(a, v, "0..0x7E0, multiple of 0x20");
            o->can_base = (uint32_t)n;
        } else if (strcmp(a, "--gpio-chip") == 0)
            o->gpio_chip = v;
        else if (strcmp(a, "--gpio-lines") == 0) {
            if (parse_list(v, o->lines, 4, 1)) return bad(a, v, "4 offsets E,L,F,S (0..511 or -)");
        } else if (strcmp(a, "--gpio-active-low") == 0) {
            static const char *const names[HAL_GPIO_NUM_LINES] = {"enable", "led", "fault", "stop"};
            char buf[64];
            const size_t len = strlen(v);
            if (len >= sizeof buf) return bad(a, v, "too long");
            memcpy(buf, v, len + 1u);
            char *save = NULL;
            for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
                int k = -1;
                for (int j = 0; j < HAL_GPIO_NUM_LINES; j++)
                    if (strcmp(t, names[j]) == 0) k = j;
                if (k < 0) return bad(a, t, "not one of enable, led, fault, stop");
                o->active_low[k] = 1;
            }
        } else if (strcmp(a, "--drdy") == 0) {
            if (parse_long(v, 0, 511, &n)) return bad(a, v, "0..511");
            o->drdy = (int)n;
        } else if (strcmp(a, "--drdy-timeout-ms") == 0) {
            if (parse_long(v, 1, 10000, &n)) return bad(a, v, "1..10000 ms");
            o->drdy_timeout_ms = (uint32_t)n;
        } else if (strcmp(a, "--hall") == 0) {
            if (parse_list(v, o->hall, 6, 0)) return bad(a, v, "6 offsets L1,L2,L3,R1,R2,R3 (0..511)");
        } else if (strcmp(a, "--hall-cpr") == 0) {
            if (parse_long(v, 1, HALL_SPEED_CPR_MAX, &n)) return bad(a, v, "1..4096");
            o->hall_cpr = (uint32_t)n;
        } else if (strcmp(a, "--hall-reverse") == 0) {
            char buf[64];
            const size_t len = strlen(v);
            if (len >= sizeof buf) return bad(a, v, "too long");
            memcpy(buf, v, len + 1u);
            char *save = NULL;
            for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
                if (strcmp(t, "left") == 0)
                    o->hall_reverse[0] = 1;
                else if (strcmp(t, "right") == 0)
                    o->hall_reverse[1] = 1;
                else
                    return bad(a, t, "not one of left, right");
            }
        } else if (strcmp(a, "--i2c") == 0)
            o->i2c_dev = v;
        else if (strcmp(a, "--i2c-addr") == 0) {
            if (parse_long(v, 3, 0x77, &n)) return bad(a, v, "0x03..0x77");
            o->i2c_addr = (uint16_t)n;
        } else if (strcmp(a, "--pwm-root") == 0)
            o->pwm_root = v;
        else if (strcmp(a, "--pwm-chip") == 0) {
            if (parse_long(v, 0, 9999, &n)) return bad(a, v, "0..9999");
            o->pwm_chip = (int)n;
        } else if (strcmp(a, "--pwm-channels") == 0) {
            if (parse_list(v, o->pwm_ch, 4, 0)) return bad(a, v, "4 channel numbers");
        } else if (strcmp(a, "--pwm-period") == 0) {
            if (parse_long(v, 1000, 100000000, &n)) return bad(a, v, "1000..100000000 ns");
            o->pwm_period_ns = (uint32_t)n;
        } else if (strcmp(a, "--seed") == 0) {
            if (parse_long(v, 0, 0x7fffffff, &n)) return bad(a, v, "0..2^31-1");
            o->seed = (uint64_t)n;
        } else if (strcmp(a, "--log") == 0)
            o->log_path = v;
        else if (strcmp(a, "--log-every") == 0) {
            if (parse_long(v, 1, 1000000, &n)) return bad(a, v, "1..1000000");
            o->log_every = (uint32_t)n;
        } else if (strcmp(a, "--params") == 0) {
            if (!*v) return bad(a, v, "needs a file name");
            o->params_path = v;
        } else if (strcmp(a, "--store") == 0) {
            if (!*v) return bad(a, v, "needs a file name");
            o->store_path = v;
        } else if (strcmp(a, "--watchdog-ms") == 0) {
            if (parse_long(v, 5, 10000, &n)) return bad(a, v, "5..10000 ms");
            o->watchdog_ms = (uint32_t)n;
        } else if (strcmp(a, "--param") == 0) {
            char *e = NULL;
            long id = strtol(v, &e, 0);
            float pv = 0.0f;
            if (o->n_params >= 16 || e == v || *e != '=' || id < 0 || id > 0xFFFF ||
                parse_float(e + 1, -1e30f, 1e30f, &pv)) {
                return bad(a, v, "ID=VALUE (at most 16)");
            }
            o->param_id[o->n_params] = (uint16_t)id;
            o->param_val[o->n_params++] = pv;
        } else if (strcmp(a, "--priority") == 0) {
            if (parse_long(v, 0, 99, &n)) return bad(a, v, "0..99");
            o->priority = (int)n;
        } else
            return bad(a, v, "unknown option (see --help)");
    }
    if (o->arm < 0) o->arm = o->sim;
    if (o->time_scale != 1.0f && !o->sim)
        return bad("--time-scale", "", "only with --sim (a real vehicle runs in real time)");
    if (o->time_scale != 1.0f && o->drdy >= 0)
        return bad("--time-scale", "", "the data-ready edge sets the pace: not with --drdy");
    if (o->drdy >= 0 && o->gpio_chip == NULL) return bad("--drdy", "", "needs --gpio-chip");
    if (o->hall[0] >= 0) {
        if (o->gpio_chip == NULL) return bad("--hall", "", "needs --gpio-chip");
        if (o->sim) return bad("--hall", "", "not with --sim (the simulated vehicle's wheels are not on the lines)");
        for (int i = 0; i < 6; i++) {
            int clash = o->hall[i] == o->drdy;
            for (int j = 0; j < HAL_GPIO_NUM_LINES; j++) clash |= o->hall[i] == o->lines[j];
            for (int j = 0; j < i; j++) clash |= o->hall[i] == o->hall[j];
            if (clash) return bad("--hall", "", "a line given twice (or also in --gpio-lines / --drdy)");
        }
    } else if (o->hall_reverse[0] || o->hall_reverse[1] || o->hall_pull_up || o->hall_cpr != 90) {
        return bad("--hall-cpr/--hall-reverse/--hall-pull-up", "", "only with --hall");
    }
#ifndef UPRIGHT_LINUX_SIM
    if (o->sim) return bad("--sim", "", "this build has no simulation model (upright_sim_model)");
#endif
    if (!o->sim && (o->gpio_chip == NULL || o->i2c_dev == NULL)) {
        return bad("hardware mode", "", "needs --gpio-chip and --i2c (or use --sim)");
    }
    return 0;
}

static void log_header(int with_sim)
{
    fprintf(log_file,
            "t_us,sample_counter,q_w,q_x,q_y,q_z,roll,pitch,yaw,pitch_rate,yaw_rate,bias_x,bias_y,bias_z,"
            "fusion_flags,cmd_l,cmd_r,pitch_setpoint,speed_est,sup_state,stop_reason,motors_enabled,"
            "overruns,step_cycles,step_cycles_max%s\n",
            with_sim ? ",true_pitch" : "");
}

static int log_with_sim;

static void log_write_row(const log_entry_t *e)
{
    const fw_snapshot_t *s = &e->s;
    fprintf(
        log_file,
        "%u,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%.9g,%.9g,%.9g,%.9g,%u,%u,%u,%u,%u,%u",
        s->t_us, s->sample_counter, (double)s->q[0], (double)s->q[1], (double)s->q[2], (double)s->q[3], (double)s->roll,
        (double)s->pitch, (double)s->yaw, (double)s->pitch_rate, (double)s->yaw_rate, (double)s->bias[0],
        (double)s->bias[1], (double)s->bias[2], s->fusion_flags, (double)s->cmd[0], (double)s->cmd[1],
        (double)s->pitch_setpoint, (double)s->speed_est, s->sup_state, s->stop_reason, s->motors_enabled, s->overruns,
        s->step_cycles, s->step_cycles_max);
    if (log_with_sim) {
        fprintf(log_file, ",%.9g", (double)e->true_pitch);
    }
    fputc('\n', log_file);
    log_rows++;
}

static void *log_writer(void *arg)
{
    (void)arg;
    for (;;) {
        uint32_t tail = atomic_load_explicit(&log_tail, memory_order_relaxed);
        uint32_t head = atomic_load_explicit(&log_head, memory_order_acquire);
        if (tail == head) {
            if (atomic_load(&log_stop)) {
                break;
            }
            struct timespec ts = {0, 5000000L};
            nanosleep(&ts, NULL);
            continue;
        }
        log_write_row(&log_ring[tail % LOG_RING]);
        atomic_store_explicit(&log_tail, tail + 1u, memory_order_release);
    }
    return NULL;
}

static void telemetry_hook(void *ctx, const fw_snapshot_t *s)
{
    tlm_fw_hook(ctx, s);
    if (log_file == NULL || (s->sample_counter % log_every) != 0u) {
        return;
    }
    uint32_t head = atomic_load_explicit(&log_head, memory_order_relaxed);
    if (head - atomic_load_explicit(&log_tail, memory_order_acquire) >= LOG_RING) {
        log_dropped++; /* writer behind: counted, reported */
        return;
    }
    log_entry_t *e = &log_ring[head % LOG_RING];
    e->s = *s;
    e->true_pitch = 0.0f;
#ifdef UPRIGHT_LINUX_SIM
    if (log_with_sim) {
        e->true_pitch = fw_linux_sim_pitch(&sim);
    }
#endif
    atomic_store_explicit(&log_head, head + 1u, memory_order_release);
}

/* The tick of --time-scale 0: returns at once and never misses one. */
static hal_status_t unpaced_wait_tick(void *ctx, uint32_t *missed)
{
    hal_linux_rt_t *r = ctx;
    r->ticks++;
    if (missed) *missed = 0;
    return HAL_OK;
}

/* The configuration: the firmware defaults, the command line's rate and
 * watchdog, --params FILE, then --store PATH (its rate replaces --rate).
 * -2 on a bad parameter file (bad input), -1 on a store that cannot open. */
static int setup_parameters(fw_linux_opts_t *o)
{
    fw_config_default(&cfg);
    cfg.rate_hz = o->rate_hz;
    if (o->watchdog_ms) cfg.watchdog_ms = o->watchdog_ms;
    if (o->params_path) {
        static store_params_t sp;
        char err[FW_PARAMFILE_ERR_MAX + 1200];
        if (store_params_file(&sp, o->params_path, &cfg, err, sizeof err) != 0) {
            fprintf(stderr, "upright-linux: --params: %s\n", err);
            return -2;
        }
        if (!o->quiet) fprintf(stderr, "upright-linux: %s: %zu parameters\n", o->params_path, sp.n);
    }
    if (o->store_path) {
        if (host_flash_file_open(&store, o->store_path, FW_LINUX_STORE_SLOT) != HAL_OK) {
            fprintf(stderr, "upright-linux: --store: %s\n", store.err);
            return -1;
        }
        fw_store_result_t r = fw_store_load(&store.hal, &cfg, &store_st);
        if (!o->quiet || r == FW_STORE_INVALID || r == FW_STORE_FALLBACK) {
            fprintf(stderr, "upright-linux: store %s: %s (copy A %s, copy B %s%s)\n", o->store_path,
                    fw_store_result_name(r), fw_store_copy_name(store_st.copy[0]), fw_store_copy_name(store_st.copy[1]),
                    r == FW_STORE_INVALID ? "; running on the defaults, held in FAULT until valid parameters are stored"
                                          : "");
        }
        if (o->watchdog_ms) cfg.watchdog_ms = o->watchdog_ms; /* the command line over the stored value */
        o->rate_hz = cfg.rate_hz;
        board.flash = &store.hal;
    }
    return 0;
}

/* The GPIO lines: libgpiod on --gpio-chip, else the in-memory stand-in. */
static int setup_gpio(const fw_linux_opts_t *o)
{
    if (o->gpio_chip == NULL) {
        gpio_if.write = mem_gpio_write;
        gpio_if.read = mem_gpio_read;
        gpio_if.ctx = NULL;
        return 0;
    }
    hal_linux_gpio_config_t gc;
    hal_linux_gpio_config_default(&gc);
    gc.chip = o->gpio_chip;
    for (int i = 0; i < HAL_GPIO_NUM_LINES; i++) {
        gc.offset[i] = o->lines[i];
        gc.active_low[i] = o->active_low[i];
    }
    gc.drdy_offset = o->drdy;
    gc.drdy_falling = o->drdy_falling;
    if (hal_linux_gpio_open(&gpio, &gc) != HAL_OK) return -1;
    hal_linux_gpio_hal(&gpio, &gpio_if);
    return 0;
}

/* The loop clock: the real-time loop (deadlines or data-ready edges), or
 * with --time-scale 0 (--sim only) no real-time clock, every tick at once. */
static int setup_loop_clock(const fw_linux_opts_t *o)
{
    hal_linux_rt_config_t rc;
    hal_linux_rt_config_default(&rc);
    rc.rate_hz = o->rate_hz * o->time_scale;
    rc.priority = o->priority;
    rc.lock_memory = (uint8_t)o->mlock;
    rc.drdy = o->drdy >= 0 ? &gpio : NULL;
    rc.drdy_timeout_us = o->drdy_timeout_ms * 1000u;
    if (o->time_scale == 0.0f) {
        rt_clock.now_us = hal_linux_now_us;
        rt_clock.wait_tick = unpaced_wait_tick;
        rt_clock.cycles = hal_linux_cycles;
        rt_clock.ctx = &rt;
        return 0;
    }
    return hal_linux_rt_start(&rt, &rc, &rt_clock) == HAL_OK ? 0 : -1;
}

/* SocketCAN on --can; *canp stays NULL without it. */
static int setup_can(const fw_linux_opts_t *o, const hal_can_t **canp)
{
    *canp = NULL;
    if (o->can_if == NULL) return 0;
    if (hal_linux_can_open(&can, o->can_if, 0, 0) != HAL_OK) return -1;
    hal_linux_can_hal(&can, &can_if);
    *canp = &can_if;
    return 0;
}

/* --hall: the wheels' hall sensors as the board's odometry. */
static int setup_hall(const fw_linux_opts_t *o)
{
    hal_linux_hall_config_t hc;
    hal_linux_hall_config_default(&hc);
    hc.chip = o->gpio_chip;
    for (int i = 0; i < 6; i++) hc.offset[i / 3][i % 3] = o->hall[i];
    hc.reverse[0] = o->hall_reverse[0];
    hc.reverse[1] = o->hall_reverse[1];
    hc.pull_up = o->hall_pull_up;
    hc.counts_per_rev = o->hall_cpr;
    if (hal_linux_hall_open(&hall, &hc) != HAL_OK) return -1;
    hal_linux_hall_hal(&hall, &hall_if);
    board.odometry = &hall_if;
    return 0;
}

/* --sim: the simulated vehicle's IMU, motors and clock on the board. */
static int setup_sim(const fw_linux_opts_t *o)
{
#ifdef UPRIGHT_LINUX_SIM
    if (fw_linux_sim_init(&sim, o->rate_hz, o->seed, &rt_clock) != 0) return -1;
    board.imu = &sim.imu_if;
    board.motor = &sim.motor_if;
    board.clock = &sim.clock_if;
    log_with_sim = 1;
#else
    (void)o; /* parse_args refuses --sim in this build */
#endif
    return 0;
}

/* The ICM-20948 on i2c-dev, its output data rate from the step rate. */
static int setup_imu(const fw_linux_opts_t *o)
{
    if (hal_linux_i2c_open(&i2c, o->i2c_dev, o->i2c_addr) != HAL_OK) return -1;
    hal_linux_i2c_hal(&i2c, &i2c_bus);
    icm20948_config_t ic;
    icm20948_config_default(&ic);
    /* Output data rate at least the step rate; paced by its data-ready
     * pin, exactly the step rate (1125/(1+n) Hz). */
    float want = o->rate_hz > 1125.0f ? 1125.0f : o->rate_hz;
    ic.odr_hz = (uint16_t)ceilf(want);
    hal_status_t st = icm20948_init(&icm, &i2c_bus, &ic, &rt_clock);
    if (st != HAL_OK) {
        fprintf(stderr, "upright-linux: ICM-20948 on %s at 0x%02x: init failed (%d)\n", o->i2c_dev, o->i2c_addr, st);
        return -1;
    }
    float odr = icm20948_odr_hz(&icm);
    if (o->drdy >= 0 && fabsf(odr - o->rate_hz) > 0.001f * o->rate_hz) {
        fprintf(stderr,
                "upright-linux: --drdy paces the loop at the IMU's %.2f Hz: use --rate %.2f "
                "(the ICM-20948 runs at 1125/(1+n) Hz)\n",
                (double)odr, (double)odr);
        return -1;
    }
    icm20948_bind_imu(&icm, &imu_if);
    board.imu = &imu_if;
    return 0;
}

/* The motors on sysfs PWM, gated by the enable line. */
static int setup_motors(const fw_linux_opts_t *o)
{
    hal_linux_pwm_config_t pc;
    hal_linux_pwm_config_default(&pc);
    pc.root = o->pwm_root;
    pc.chip = o->pwm_chip;
    for (int i = 0; i < 4; i++) pc.channel[i] = o->pwm_ch[i];
    pc.period_ns = o->pwm_period_ns;
    pc.gate = &gpio_if;
    if (hal_linux_pwm_open(&pwm, &pc) != HAL_OK) return -1;
    hal_linux_pwm_hal(&pwm, &motor_if);
    board.motor = &motor_if;
    board.clock = &rt_clock;
    return 0;
}

/* The board: GPIO, CAN, odometry, then the IMU and motors (simulated or
 * real) and the watchdog. *canp: the CAN interface or NULL. */
static int setup_board(const fw_linux_opts_t *o, const hal_can_t **canp)
{
    if (setup_gpio(o) != 0 || setup_loop_clock(o) != 0 || setup_can(o, canp) != 0) return -1;
    board.gpio = &gpio_if;
    board.can = *canp;
    board.power = NULL;
    board.odometry = NULL; /* no wheel sensors unless --hall: the firmware uses its speed model */
    if (o->hall[0] >= 0 && setup_hall(o) != 0) return -1;
    if (o->sim) {
        if (setup_sim(o) != 0) return -1;
    } else if (setup_imu(o) != 0 || setup_motors(o) != 0) {
        return -1;
    }
    hal_linux_wdog_hal(&wdog, o->sim ? NULL : &pwm, o->gpio_chip ? &gpio : NULL, &wdog_if);
    board.watchdog = &wdog_if;
    return 0;
}

/* CAN telemetry and commands bound to the step. */
static int setup_telemetry(const fw_linux_opts_t *o, const hal_can_t *canp)
{
    tlm_config_t tc;
    tlm_config_default(&tc);
    tc.base_id = o->can_base;
    tc.rate_hz = (uint32_t)(o->rate_hz + 0.5f);
    tc.cycles_per_us = 1000u; /* hal_linux_cycles counts nanoseconds */
    tlm_ops_t ops;
    tlm_ops_for_fw_app(&ops, &app);
    if (tlm_init(&tlm, &tc, &ops, canp) != TLM_OK) {
        fprintf(stderr, "upright-linux: telemetry configuration refused\n");
        return -1;
    }
    /* the socket receives the command ids only, as the STM32's list filter */
    uint16_t cmd_ids[TLM_OFF_ERROR];
    if (canp &&
        hal_linux_can_set_filter(&can, cmd_ids, (uint32_t)tlm_cmd_ids(tc.base_id, cmd_ids, TLM_OFF_ERROR)) != HAL_OK) {
        return -1;
    }
    return 0;
}

/* --log: the CSV file and its writer thread, started before mlockall's
 * real-time loop: the writer runs at normal priority. */
static int setup_log(const fw_linux_opts_t *o)
{
    log_file = fopen(o->log_path, "w");
    if (log_file == NULL) {
        fprintf(stderr, "upright-linux: --log %s: %s\n", o->log_path, strerror(errno));
        return -1;
    }
    (void)setvbuf(log_file, log_buf, _IOFBF, sizeof log_buf); /* only the buffering changes if it fails */
    log_every = o->log_every;
    log_header(o->sim);
    pthread_attr_t at;
    pthread_attr_init(&at);
    pthread_attr_setinheritsched(&at, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&at, SCHED_OTHER);
    struct sched_param sp0 = {.sched_priority = 0};
    pthread_attr_setschedparam(&at, &sp0);
    pthread_attr_setstacksize(&at, (size_t)256u * 1024u);
    int e = pthread_create(&log_thread, &at, log_writer, NULL);
    if (e != 0) {
        fprintf(stderr, "upright-linux: cannot start the log writer: %s\n", strerror(e));
        return -1;
    }
    pthread_attr_destroy(&at);
    return 0;
}

/* --param: into the configuration before the start (any class, BOOT too;
 * not the rate, which programs the tick, the IMU and the telemetry). */
static int apply_param_options(const fw_linux_opts_t *o)
{
    for (int i = 0; i < o->n_params; i++) {
        const fw_param_info_t *p = fw_param_find(o->param_id[i]);
        int ps = p ? fw_config_param_set(&cfg, p, o->param_val[i]) : FW_PARAM_E_UNKNOWN;
        if (p && p->offset == offsetof(fw_config_t, rate_hz)) {
            fprintf(stderr,
                    "upright-linux: --param %u: the rate programs the tick, the IMU and the telemetry: use --rate\n",
                    o->param_id[i]);
            return -1;
        }
        if (ps != FW_PARAM_OK) {
            fprintf(stderr, "upright-linux: --param %u=%g refused (%s)\n", o->param_id[i], (double)o->param_val[i],
                    fw_param_status_name((unsigned)ps));
            return -1;
        }
    }
    return 0;
}

/* The step itself: fw_app_init starts the watchdog, the loop must follow at once. */
static int start_app(const fw_linux_opts_t *o)
{
    int cs = fw_config_check(&cfg);
    if (cs != FW_PARAM_OK) {
        fprintf(stderr, "upright-linux: configuration refused (%s)\n", fw_param_status_name((unsigned)cs));
        return -1;
    }
    if (fw_app_init(&app, &cfg, &board) != 0) {
        fprintf(stderr, "upright-linux: fw_app_init refused the configuration\n");
        return -1;
    }
    if (o->store_path) fw_app_set_store(&app, &store_st);
    fw_app_set_telemetry(&app, telemetry_hook, &tlm);
    return 0;
}

/* 0 ready to run; -2 bad input (parameter file); -1 a device or the
 * configuration failed. The parameters come first: the stored rate paces
 * everything after them; the step starts last. */
static int setup(fw_linux_opts_t *o)
{
    int p = setup_parameters(o);
    if (p != 0) return p;
    const hal_can_t *canp = NULL;
    if (setup_board(o, &canp) != 0 || setup_telemetry(o, canp) != 0) return -1;
    if (o->log_path && setup_log(o) != 0) return -1;
    if (apply_param_options(o) != 0 || start_app(o) != 0) return -1;
    return 0;
}

static void install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* What the run loop measured, for the report. */
typedef struct fw_linux_run {
    uint64_t steps;
    float max_abs_pitch; /* --sim: the true pitch's largest |value| while balancing [rad] */
    hal_status_t st;     /* the last step's status */
    double wall_s;
} fw_linux_run_t;

static void announce(const fw_linux_opts_t *o)
{
    fprintf(stderr, "upright-linux: %s, %.0f Hz%s, SCHED_FIFO %s, mlockall %s, CAN %s, paced by %s\n",
            o->sim ? "simulated vehicle" : "hardware", (double)o->rate_hz,
            o->time_scale != 1.0f ? " (time-scaled)" : "", rt.fifo_active ? "on" : "off",
            rt.memory_locked ? "on" : "off", o->can_if ? o->can_if : "off",
            o->drdy >= 0 ? "data-ready edges" : "absolute deadlines");
}

/* One fw_app_step per tick until a signal, --duration or a failed step;
 * the arm request goes in once the tick source works (the first data-ready
 * edge may come later than the start). */
static void run_loop(const fw_linux_opts_t *o, fw_linux_run_t *run)
{
    int arm_pending = o->arm;
    uint64_t steps_max = o->duration_s > 0.0f ? (uint64_t)(o->duration_s * o->rate_hz + 0.5f) : UINT64_MAX;
    uint8_t last_state = 0xFF, last_reason = 0xFF;
    run->steps = 0;
    run->max_abs_pitch = 0.0f;
    run->st = HAL_OK;
    while (!stop_requested && run->steps < steps_max) {
        run->st = fw_app_step(&app);
        run->steps++;
        if (arm_pending && rt.ticks > 0) {
            (void)fw_app_command(&app, FW_CMD_ARM_REQUEST); /* a refusal shows in the state printed below */
            arm_pending = 0;
        }
        const fw_snapshot_t *s = fw_app_snapshot(&app);
#ifdef UPRIGHT_LINUX_SIM
        if (o->sim) {
            fw_linux_sim_after_step(&sim, s->sup_state);
            float p = fabsf(fw_linux_sim_pitch(&sim));
            if (s->sup_state == CTL_SUP_BALANCING && p > run->max_abs_pitch) run->max_abs_pitch = p;
        }
#endif
        if (!o->quiet && (s->sup_state != last_state || s->stop_reason != last_reason)) {
            fprintf(stderr, "upright-linux: step %u: %s%s%s\n", s->sample_counter, ctl_sup_state_name(s->sup_state),
                    s->stop_reason ? ", " : "", s->stop_reason ? ctl_sup_reason_name(s->stop_reason) : "");
            last_state = s->sup_state;
            last_reason = s->stop_reason;
        }
        if (run->st != HAL_OK) {
            break;
        }
    }
}

/* Motors off whatever ended the loop, then the log writer drains. */
static void stop_outputs(void)
{
    board.motor->enable(board.motor->ctx, 0);
    board.gpio->write(board.gpio->ctx, HAL_GPIO_MOTOR_ENABLE, 0);
    hal_linux_wdog_shutdown(&wdog);
}

/* 0, or -1 when a write of the log failed (disk full, I/O error): such an
 * error is sticky in the stream, so ferror and fclose see every lost row. */
static int stop_log(const fw_linux_opts_t *o)
{
    if (!log_file) return 0;
    atomic_store(&log_stop, 1);
    pthread_join(log_thread, NULL);
    const int log_bad = ferror(log_file);
    if ((fclose(log_file) != 0) || (log_bad != 0)) {
        fprintf(stderr, "upright-linux: --log %s: write failed: the log is incomplete\n", o->log_path);
        return -1;
    }
    return 0;
}

/* The figures on stdout, one key=value per line. */
static void report(const fw_linux_opts_t *o, const fw_linux_run_t *run)
{
    const fw_snapshot_t *s = fw_app_snapshot(&app);
    const tlm_stats_t *ts = tlm_stats(&tlm);
    hal_can_status_t cs;
    memset(&cs, 0, sizeof cs);
    if (o->can_if) hal_linux_can_status(&can, &cs);
    printf("steps=%llu\nloop_s=%.3f\nwall_s=%.3f\n", (unsigned long long)run->steps,
           (double)run->steps / (double)o->rate_hz, run->wall_s);
    printf("overruns=%u\nrt_ticks=%u\nsched_fifo=%u\nmlockall=%u\n", s->overruns, rt.ticks, rt.fifo_active,
           rt.memory_locked);
    printf("step_ns_last=%u\nstep_ns_max=%u\n", s->step_cycles, s->step_cycles_max);
    printf("watchdog_max_kick_gap_ms=%.3f\n", (double)wdog.max_gap_ns * 1e-6);
    printf("state=%s\nstop_reason=%s\nmotors_enabled=%u\n", ctl_sup_state_name(s->sup_state),
           ctl_sup_reason_name(s->stop_reason), s->motors_enabled);
    printf("store=%s\n", fw_store_result_name(s->store_status));
    printf("tlm_rx_errors=%u\ntlm_rx_ignored=%u\n", ts->rx_errors, ts->rx_ignored);
    printf("tlm_tx_frames=%u\ntlm_tx_dropped=%u\ntlm_rx_frames=%u\ntlm_cmds_accepted=%u\ntlm_refused=%u\ntlm_errors_"
           "sent=%u\n",
           ts->tx_frames, ts->tx_dropped, ts->rx_frames, ts->cmds_accepted, ts->refused, ts->errors_sent);
    printf("can_rx_overflows=%u\ncan_error_frames=%u\ncan_bus_off=%u\n", cs.rx_overflows, cs.error_frames, cs.bus_off);
    printf("log_rows=%u\nlog_dropped=%u\n", log_rows, log_dropped);
#ifdef UPRIGHT_LINUX_SIM
    if (o->sim) {
        printf("sim_max_abs_pitch_deg=%.3f\nsim_fallen=%d\n", (double)run->max_abs_pitch * 57.29578,
               fw_linux_sim_fallen(&sim));
    }
#endif
}

int main(int argc, char **argv)
{
    fw_linux_opts_t o;
    if (parse_args(argc, argv, &o) != 0) {
        return 2;
    }
    install_signals();
    int su = setup(&o);
    if (su == -2) return 2; /* a bad parameter file is bad input */
    if (su != 0) {
        if (o.gpio_chip) hal_linux_gpio_close(&gpio);
        hal_linux_hall_close(&hall);
        return 1;
    }
    if (!o.quiet) announce(&o);
    fw_linux_run_t run;
    int64_t t0 = hal_linux_monotonic_ns();
    run_loop(&o, &run);
    stop_outputs();
    run.wall_s = (double)(hal_linux_monotonic_ns() - t0) * 1e-9;
    const int log_failed = stop_log(&o) != 0;
    report(&o, &run);
    if (o.gpio_chip) hal_linux_gpio_close(&gpio);
    hal_linux_hall_close(&hall);
    if (o.can_if) hal_linux_can_close(&can);
    return (run.st == HAL_OK || run.st == HAL_E_EOF) && !log_failed ? 0 : 1;
}
