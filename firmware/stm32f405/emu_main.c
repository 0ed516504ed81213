/* SPDX-License-Identifier: Apache-2.0 */
/*
 * emu_main.c — the QEMU harness: the STM32F405 image's main in the
 * emulation build (UPRIGHT_EMU=1, preset stm32f405-qemu; CMake builds this
 * file instead of main.c). fw_app_step() runs over a recorded trace on
 * QEMU's netduinoplus2, with the IMU source and the motor sink swapped for
 * semihosting file I/O, and the harness measures itself.
 *
 * Arguments come from semihosting SYS_GET_CMDLINE
 * (QEMU -semihosting-config arg=...):
 *     upright IN.upti OUT.upto [--rate HZ | --rate-bits 0xXXXXXXXX] [--6d] [--arm]
 *             [--snap-out FILE] [--store] [--clear]
 *     upright --selftest-fault | --selftest-stack
 * --store loads the parameter store from flash sectors 10/11 as the board
 * image does at boot (fw_store_load over the settings below, then
 * fw_app_set_store) and prints "upright-emu: store RESULT source S seq N
 * entries E copies A B" (fw_store.h names; S is A, B or -); the QEMU test
 * places blocks there with -device loader. --clear sends FW_CMD_CLEAR_FAULT
 * whenever the supervisor is in STOPPED or FAULT (an operator insisting).
 * --arm sends FW_CMD_ARM_REQUEST whenever the supervisor is disarmed, so
 * the balance control runs (and is measured) once the supervisor's own
 * arming conditions hold; --selftest-fault enables the motors and loads
 * from unmapped memory: the HardFault handler must turn them off and exit 3;
 * --selftest-stack enables them and recurses until the thread stack is
 * exhausted: the fault handler runs on its own stack and must do the same.
 * --snap-out writes per step the supervisor state, stop reason, motor
 * enable and commanded duties (16-byte records, see snap_put), to compare
 * the whole step, not only the fusion, with a host run.
 * --rate takes whole Hz; --rate-bits the IEEE-754 bits of the float rate,
 * which tools/run-qemu computes as (float)strtod(R), the conversion
 * upright-replay applies to its --rate R (no strtod here: newlib's needs a
 * heap).
 * IN is a UPTI trace (hal_trace.h, made by upright-trace2bin), OUT receives
 * one UPTO record per step (the step's fused attitude, Euler angles, drift
 * and fusion flags), which upright-bin2csv turns into upright-replay's CSV.
 * The fusion settings are fusion_settings_default() with the rate and 6D
 * switch applied, exactly as upright-replay does, so both give the same bits.
 * At exit it prints on semihosting stderr the instruction counts measured
 * with TIM2 (one count per instruction under -icount shift=0; a known loop
 * checks that): per whole firmware step (fw_app_step, including the
 * semihosting IMU read and the result sink with its CRC), per firmware step
 * without those two (what the board runs: fusion, supervisor, control,
 * motors, watchdog), and per fusion step (the same samples through
 * a second fusion_t, timed around fusion_step alone): min/mean/max.
 * Exit status: 0 done, 1 output error, 2 bad input / arguments, 3 fault
 * (fault handler with the motors off, step error, motors still on at the
 * end), 4 configuration rejected, 5 a fault handler found the motors still
 * enabled after turning them off.
 */
#include <stdint.h>
#include <string.h>
#include "fw_app.h"
#include "fw_store.h"
#include "fusion.h"
#include "hal_stm32f405.h"

static fw_app_t s_app;
static fw_config_t s_cfg;
static hal_board_t s_board;

#define HIST_W 50u /* histogram bucket width [instructions] for the percentiles */
#define HIST_N 200u

typedef struct {
    uint32_t n, min, max;
    uint64_t sum;
    uint32_t hist[HIST_N];
} stat_t;

static void stat_add(stat_t *s, uint32_t v)
{
    if (s->n == 0u || v < s->min) s->min = v;
    if (v > s->max) s->max = v;
    s->sum += v;
    s->n++;
    const uint32_t b = v / HIST_W;
    s->hist[b < HIST_N ? b : HIST_N - 1u]++;
}

/* upper edge of the bucket holding the pct-th percentile */
static uint32_t stat_pct(const stat_t *s, uint32_t pct)
{
    const uint64_t want = ((uint64_t)s->n * pct + 99u) / 100u;
    uint64_t acc = 0u;
    for (uint32_t b = 0u; b < HIST_N; b++) {
        acc += s->hist[b];
        if (acc >= want) return (b + 1u) * HIST_W;
    }
    return s->max;
}

static void put_u32(uint32_t v)
{
    char b[12];
    int k = 11;
    b[k] = '\0';
    do {
        b[--k] = (char)('0' + (v % 10u));
        v /= 10u;
    } while (v && k > 0);
    stm32_sh_puts(&b[k]);
}

static void put_stat(const char *name, const stat_t *s)
{
    stm32_sh_puts(name);
    if (s->n == 0u) {
        stm32_sh_puts(" n/a\n");
        return;
    }
    const uint64_t mean10 = (s->sum * 10u + s->n / 2u) / s->n;
    stm32_sh_puts(" min ");
    put_u32(s->min);
    stm32_sh_puts(" mean ");
    put_u32((uint32_t)(mean10 / 10u));
    stm32_sh_puts(".");
    put_u32((uint32_t)(mean10 % 10u));
    stm32_sh_puts(" max ");
    put_u32(s->max);
    stm32_sh_puts(" (p50/p90/p99 <= ");
    put_u32(stat_pct(s, 50u));
    stm32_sh_puts("/");
    put_u32(stat_pct(s, 90u));
    stm32_sh_puts("/");
    put_u32(stat_pct(s, 99u));
    stm32_sh_puts(")\n");
}

/* TIM2 check: 1000 iterations of a 2-instruction loop (subs + bne). */
static uint32_t known_loop_counts(void)
{
    const uint32_t t0 = stm32_cycles();
    __asm volatile("movw r0, #1000\n"
                   "1: subs r0, r0, #1\n"
                   "bne 1b\n" ::
                       : "r0", "cc");
    return stm32_cycles() - t0;
}

/* IMU proxy: keeps the sample the step read and the cost of the read. */
static struct {
    const hal_imu_t *src;
    hal_imu_sample_t last;
    hal_status_t st;
    uint32_t read_cyc;
} s_px;

static hal_status_t proxy_read(void *ctx, hal_imu_sample_t *out)
{
    (void)ctx;
    const uint32_t t0 = stm32_cycles();
    s_px.st = s_px.src->read(s_px.src->ctx, out);
    if (s_px.st == HAL_OK) s_px.last = *out;
    s_px.read_cyc = stm32_cycles() - t0;
    return s_px.st;
}

static const hal_imu_t s_proxy = {proxy_read, 0};
static hal_status_t s_out_st = HAL_OK;
static uint32_t s_hook_calls;

/* One UPTO record per IMU sample the step consumed (not for the final EOF
 * step), read from the step's own fusion as upright-replay reads its own. */
static uint32_t s_hook_cyc;

static void result_hook(void *ctx, const fw_snapshot_t *sn)
{
    (void)ctx;
    if (s_px.st != HAL_OK) return;
    const uint32_t t0 = stm32_cycles();
    s_hook_calls++;
    const fusion_t *f = &s_app.fusion;
    float q[4], b[3];
    fusion_euler_t e;
    fusion_get_quat(f, q);
    fusion_get_euler(f, &e);
    fusion_get_bias(f, b);
    const hal_status_t st = stm32_emu_out_write(s_px.last.t_us, q, e.roll, e.pitch, e.yaw, b, sn->fusion_flags);
    if (st != HAL_OK) s_out_st = st;
    s_hook_cyc = stm32_cycles() - t0;
}

static void fail(const char *msg, uint32_t code)
{
    stm32_motor_kill();
    stm32_sh_puts("upright-emu: ");
    stm32_sh_puts(msg);
    stm32_sh_puts("\n");
    stm32_sh_exit(code);
}

/* --snap-out: per step the step's decisions, 16-byte little-endian records
 * (uint32 t_us, uint8 supervisor state, stop reason, motors enabled, 0,
 * float duty[2] as commanded); no header. */
static struct {
    int32_t h;
    uint8_t on;
    uint32_t n;
    uint8_t buf[64 * 16];
} s_snap;

static int snap_flush(void)
{
    const uint32_t len = s_snap.n * 16u;
    s_snap.n = 0u;
    return len == 0u || stm32_sh_write(s_snap.h, s_snap.buf, len) == 0;
}

static int snap_put(uint32_t t_us, const fw_snapshot_t *sn)
{
    uint8_t *p = s_snap.buf + s_snap.n * 16u;
    memcpy(p, &t_us, 4);
    p[4] = sn->sup_state;
    p[5] = sn->stop_reason;
    p[6] = sn->motors_enabled;
    p[7] = 0u;
    memcpy(p + 8, &sn->cmd[0], 4);
    memcpy(p + 12, &sn->cmd[1], 4);
    return ++s_snap.n < 64u || snap_flush();
}

/* Digits only, base 10 or 16 (optional 0x), no overflow. */
static int parse_u32(const char *p, uint32_t base, uint32_t *out)
{
    if (base == 16u && p[0] == '0' && (p[1] == 'x' || p[1] == 'X')) p += 2;
    uint32_t v = 0u;
    int n = 0;
    for (; *p; p++, n++) {
        uint32_t d;
        if (*p >= '0' && *p <= '9')
            d = (uint32_t)(*p - '0');
        else if (base == 16u && *p >= 'a' && *p <= 'f')
            d = (uint32_t)(*p - 'a' + 10);
        else if (base == 16u && *p >= 'A' && *p <= 'F')
            d = (uint32_t)(*p - 'A' + 10);
        else
            return 0;
        if (v > (0xFFFFFFFFu - d) / base) return 0;
        v = v * base + d;
    }
    *out = v;
    return n > 0 && n <= 10;
}

static fusion_t s_shadow;
static char s_cmd[512];

/* --selftest-stack: a recursion with no bound in practice (the volatile
 * limit keeps it a finite function for the compiler). */
static volatile uint32_t s_depth_limit = 0xFFFFFFFFu;
__attribute__((noinline)) static uint32_t deep(uint32_t n)
{
    volatile uint32_t pad[16];
    pad[0] = n;
    if (n >= s_depth_limit) return pad[0];
    return deep(n + 1u) + pad[0];
}

/* Stack high-water mark: paint the free stack, later find the deepest
 * word that changed (cross-check of budget.py's -fstack-usage bound). */
extern uint32_t _sstack, _estack;
#define STACK_PAINT 0xC0FFEE11u

static void stack_paint(void)
{
    uint32_t here;
    __asm volatile("mov %0, sp" : "=r"(here));
    for (uint32_t *p = &_sstack; (uintptr_t)p < here - 64u; p++) *p = STACK_PAINT;
}

static uint32_t stack_used(void)
{
    const uint32_t *p = &_sstack;
    while (p < &_estack && *p == STACK_PAINT) p++;
    return (uint32_t)((uintptr_t)&_estack - (uintptr_t)p);
}

/* The command line (parse_args). */
typedef struct {
    const char *in, *out;
    float rate; /* 0: the configuration's default */
    int six_d, arm, store, clear;
} emu_args_t;

/* What the run measured (run_steps), for the report. */
typedef struct {
    stat_t step, core, fus, snap;
    uint32_t ph_max[5];
    uint32_t armed_steps, arm_requests;
    uint32_t ovh; /* cost of reading the counter itself */
} emu_run_t;

#define USAGE \
    "usage: upright IN.upti OUT.upto [--rate HZ|--rate-bits X] [--6d] [--arm] [--snap-out F] [--store] [--clear]"

/* --rate HZ (whole Hz: exact) or --rate-bits X (the IEEE-754 binary32
 * pattern of the float rate). */
static float parse_rate(const char *opt, const char *val)
{
    const int bits = opt[6] == '-';
    uint32_t u = 0u;
    float rate;
    if (!parse_u32(val, bits ? 16u : 10u, &u)) fail("--rate: bad number", 2u);
    if (bits) {
        memcpy(&rate, &u, sizeof rate);
    } else {
        rate = (float)u;
    }
    if (!(rate >= 50.0f && rate <= 2000.0f)) fail("--rate: want 50..2000 Hz", 2u);
    return rate;
}

/* Splits the semihosting command line at spaces into argv (at most max). */
static int split_cmdline(const char **argv, int max)
{
    if (stm32_sh_cmdline(s_cmd, sizeof s_cmd - 1u) != 0) fail("no semihosting command line", 2u);
    s_cmd[sizeof s_cmd - 1u] = '\0';
    int argc = 0;
    for (char *p = s_cmd; *p && argc < max;) {
        while (*p == ' ') *p++ = '\0';
        if (!*p) break;
        argv[argc++] = p;
        while (*p && *p != ' ') p++;
    }
    return argc;
}

/* The self-tests never return: the fault handler turns the motors off and
 * exits 3. */
static void selftest(const char *which)
{
    s_board.motor->enable(s_board.motor->ctx, 1);
    if (strcmp(which, "--selftest-fault") == 0) {
        /* a load from unmapped memory -> HardFault handler */
        (void)*(volatile uint32_t *)0xFFFFFFF0u;
    } else {
        /* a recursion exhausts the thread stack, the push below SRAM
         * faults; the handler runs on its own stack */
        (void)deep(1u);
    }
}

static void parse_args(emu_args_t *a)
{
    const char *argv[12];
    const int argc = split_cmdline(argv, 12);
    memset(a, 0, sizeof *a);
    for (int k = 1; k < argc; k++) {
        if ((strcmp(argv[k], "--rate") == 0 || strcmp(argv[k], "--rate-bits") == 0) && k + 1 < argc) {
            a->rate = parse_rate(argv[k], argv[k + 1]);
            k++;
        } else if (strcmp(argv[k], "--6d") == 0) {
            a->six_d = 1;
        } else if (strcmp(argv[k], "--arm") == 0) {
            a->arm = 1;
        } else if (strcmp(argv[k], "--store") == 0) {
            a->store = 1;
        } else if (strcmp(argv[k], "--clear") == 0) {
            a->clear = 1;
        } else if (strcmp(argv[k], "--snap-out") == 0 && k + 1 < argc) {
            s_snap.h = stm32_sh_open(argv[++k], STM32_SH_OPEN_W);
            if (s_snap.h < 0) fail("--snap-out: cannot create the file", 1u);
            s_snap.on = 1u;
        } else if (strcmp(argv[k], "--selftest-fault") == 0 || strcmp(argv[k], "--selftest-stack") == 0) {
            selftest(argv[k]);
        } else if (!a->in) {
            a->in = argv[k];
        } else if (!a->out) {
            a->out = argv[k];
        } else {
            fail(USAGE, 2u);
        }
    }
    if (!a->in || !a->out) fail(USAGE, 2u);
}

/* --store: the parameter store from flash over s_cfg, as the board image
 * loads it at boot, and its verdict on semihosting stderr. */
static void load_store(fw_store_status_t *sst)
{
    (void)fw_store_load(&stm32_hal_flash, &s_cfg, sst);
    stm32_sh_puts("upright-emu: store ");
    stm32_sh_puts(fw_store_result_name(sst->result));
    stm32_sh_puts(sst->source == 0u ? " source A seq " : sst->source == 1u ? " source B seq " : " source - seq ");
    put_u32(sst->seq);
    stm32_sh_puts(" entries ");
    put_u32(sst->entries);
    stm32_sh_puts(" copies ");
    stm32_sh_puts(fw_store_copy_name(sst->copy[0]));
    stm32_sh_puts(" ");
    stm32_sh_puts(fw_store_copy_name(sst->copy[1]));
    stm32_sh_puts("\n");
}

/* Opens the trace and the result file, configures the step exactly as
 * upright-replay does and the shadow fusion with the same settings.
 * Returns the trace's sample count. */
static uint32_t setup(const emu_args_t *a)
{
    uint32_t count = 0u;
    if (stm32_emu_imu_open(a->in, &s_px.src, &count) != HAL_OK) stm32_sh_exit(2u);
    s_board.imu = &s_proxy;
    if (stm32_emu_out_open(a->out) != HAL_OK) stm32_sh_exit(1u);

    fw_config_default(&s_cfg);
    fusion_settings_default(&s_cfg.fusion);
    if (a->rate > 0.0f) s_cfg.rate_hz = a->rate;
    s_cfg.fusion.rate_hz = s_cfg.rate_hz;
    if (a->six_d) s_cfg.fusion.use_mag = 0u;
    fw_store_status_t sst;
    if (a->store) load_store(&sst);
    if (fw_app_init(&s_app, &s_cfg, &s_board) != 0) fail("fw_app_init rejected the configuration", 4u);
    if (a->store) fw_app_set_store(&s_app, &sst);
    fw_app_set_telemetry(&s_app, result_hook, 0);
    fusion_settings_t fs = s_cfg.fusion;
    if (fusion_init(&s_shadow, &fs) != FUSION_OK) fail("fusion_init rejected the settings", 4u);
    return count;
}

/* The cost of reading the counter itself (two back-to-back reads). */
static uint32_t counter_overhead(void)
{
    uint32_t ovh = 0xFFFFFFFFu;
    for (int k = 0; k < 8; k++) {
        const uint32_t a = stm32_cycles();
        const uint32_t b = stm32_cycles();
        if (b - a < ovh) ovh = b - a;
    }
    return ovh;
}

/* The sample the step just read, through the shadow fusion, timed around
 * fusion_step alone (and its maximum per Kalman phase). */
static void time_shadow_fusion(emu_run_t *r)
{
    fusion_sample_t x;
    x.t_us = s_px.last.t_us;
    memcpy(x.gyr, s_px.last.gyr, sizeof x.gyr);
    memcpy(x.acc, s_px.last.acc, sizeof x.acc);
    memcpy(x.mag, s_px.last.mag, sizeof x.mag);
    x.mag_valid = (s_px.last.flags & HAL_IMU_MAG_VALID) ? 1u : 0u;
    x.wheel_v = 0.0f; /* the emulated board has no wheel sensors */
    x.wheel_v_valid = 0u;
    const uint32_t ph = s_shadow.initialised ? s_shadow.kf_count : 4u;
    const uint32_t f0 = stm32_cycles();
    (void)fusion_step(&s_shadow, &x);
    const uint32_t df = stm32_cycles() - f0 - r->ovh;
    stat_add(&r->fus, df);
    if (ph < 5u && df > r->ph_max[ph]) r->ph_max[ph] = df;
}

/* fw_app_step until the trace ends, each step timed whole and without the
 * semihosting I/O. */
static void run_steps(const emu_args_t *a, emu_run_t *r)
{
    for (;;) {
        s_hook_cyc = 0u;
        s_px.read_cyc = 0u;
        const uint32_t t0 = stm32_cycles();
        const hal_status_t st = fw_app_step(&s_app);
        const uint32_t d = stm32_cycles() - t0 - r->ovh;
        if (st == HAL_E_EOF) break;
        if (st != HAL_OK) fail("fw_app_step failed", 3u);
        stat_add(&r->step, d);
        stat_add(&r->core, d - s_px.read_cyc - s_hook_cyc);
        stat_add(&r->snap, fw_app_snapshot(&s_app)->step_cycles);
        if (s_px.st == HAL_OK) time_shadow_fusion(r);
        if (s_out_st != HAL_OK) break;
        const fw_snapshot_t *sn = fw_app_snapshot(&s_app);
        if (sn->motors_enabled) r->armed_steps++;
        if (s_snap.on && !snap_put(s_px.last.t_us, sn)) fail("--snap-out: write failed", 1u);
        /* --arm: an operator asking to arm whenever the supervisor is disarmed;
         * it arms only when its own conditions hold, so control runs too */
        if (a->arm && sn->sup_state == CTL_SUP_DISARMED) {
            (void)fw_app_command(&s_app, FW_CMD_ARM_REQUEST); /* refused while its conditions fail: asked again */
            r->arm_requests++;
        }
        /* --clear: an operator insisting on CLEAR while stopped or faulted */
        if (a->clear && (sn->sup_state == CTL_SUP_STOPPED || sn->sup_state == CTL_SUP_FAULT)) {
            (void)fw_app_command(&s_app, FW_CMD_CLEAR_FAULT); /* refused while a cause persists */
        }
    }
}

/* After the run: motors off, the output files closed. */
static void finish_outputs(void)
{
    float duty[2];
    int en;
    stm32_emu_motor_state(duty, &en, 0);
    if (en || duty[0] != 0.0f || duty[1] != 0.0f) fail("motors still enabled after the end of the trace", 3u);
    if (stm32_emu_out_close() != HAL_OK || s_out_st != HAL_OK) stm32_sh_exit(1u);
    if (s_snap.on && (!snap_flush() || stm32_sh_close(s_snap.h) != 0)) fail("--snap-out: write failed", 1u);
}

static void report_counts(const emu_args_t *a, const emu_run_t *r, uint32_t count)
{
    stm32_sh_puts("upright-emu: samples ");
    put_u32(count);
    stm32_sh_puts(", results ");
    put_u32(s_hook_calls);
    stm32_sh_puts(", steps with motors enabled ");
    put_u32(r->armed_steps);
    if (a->arm) {
        stm32_sh_puts(" (arm requests ");
        put_u32(r->arm_requests);
        stm32_sh_puts(", final supervisor state ");
        put_u32(fw_app_snapshot(&s_app)->sup_state);
        stm32_sh_puts(" reason ");
        put_u32(fw_app_snapshot(&s_app)->stop_reason);
        stm32_sh_puts(")");
    }
}

static void report_figures(const emu_run_t *r, uint32_t loop)
{
    stm32_sh_puts("\nupright-emu: TIM2 check: a 2000-instruction loop counted ");
    put_u32(loop);
    stm32_sh_puts(" (counter read overhead ");
    put_u32(r->ovh);
    stm32_sh_puts(" subtracted below)\n");
    put_stat("upright-emu: instructions per fusion step           ", &r->fus);
    stm32_sh_puts("upright-emu: fusion step max by Kalman phase 0/1/2/3, not initialised:");
    for (unsigned k = 0u; k < 5u; k++) {
        stm32_sh_puts(" ");
        put_u32(r->ph_max[k]);
    }
    stm32_sh_puts("\n");
    put_stat("upright-emu: instructions per firmware step (all)   ", &r->step);
    put_stat("upright-emu: instructions per firmware step, no I/O ", &r->core);
    put_stat("upright-emu: step_cycles reported by fw_app_step    ", &r->snap);
    stm32_sh_puts("upright-emu: stack high-water mark ");
    put_u32(stack_used());
    stm32_sh_puts(" bytes of ");
    put_u32((uint32_t)((uintptr_t)&_estack - (uintptr_t)&_sstack));
    stm32_sh_puts(" (whole run incl. main and semihosting)\n");
}

int main(void)
{
    static emu_run_t run; /* the histograms: static, not on the stack */
    emu_args_t args;
    stack_paint();
    stm32_board_info_t info;
    if (stm32_board_init(&s_board, 0, 500u, &info) != HAL_OK) fail("board init failed", 3u);
    s_board.motor = stm32_emu_motor();
    parse_args(&args);
    const uint32_t count = setup(&args);
    run.ovh = counter_overhead();
    const uint32_t loop = known_loop_counts();
    run_steps(&args, &run);
    finish_outputs();
    report_counts(&args, &run, count);
    report_figures(&run, loop);
    stm32_sh_exit(0u);
}
