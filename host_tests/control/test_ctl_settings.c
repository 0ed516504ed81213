/* SPDX-License-Identifier: Apache-2.0 */
/* Unit test of the settings of control/ against their schemas
 * (CTL_BALANCE_SETTINGS, CTL_SUP_SETTINGS), expanded here a second time:
 * every field's range check accepts both ends, refuses one ulp beyond each
 * end (an integer: one beyond), NaN and inf; every field is listed once,
 * ids are unique and inside the module's block; the defaults are the listed
 * ones and, bit for bit, the released values; the joint constraints refuse
 * with CTL_E_CONSTRAINT exactly where they end; the stable region of the
 * gains is the one derived in ctl_balance.h; dt is checked; a rejected init
 * or set leaves the object untouched. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "check.h"
#include "ctl_balance.h"
#include "ctl_supervisor.h"

static const float DT = 0.002f;

typedef struct {
    const char *name;
    size_t off;
    float def, lo, hi;
    unsigned id;
    int is_int;
} range_t;

#define IS_INT_F32 0
#define IS_INT_U32 1
#define BAL_(name, kind, unit, def, lo, hi, id, cls, desc) \
    {#name, offsetof(ctl_balance_settings_t, name), (float)(def), lo, hi, id, IS_INT_##kind},
#define SUP_(name, kind, unit, def, lo, hi, id, cls, desc) \
    {#name, offsetof(ctl_sup_settings_t, name), (float)(def), lo, hi, id, IS_INT_##kind},
static const range_t k_bal[] = {CTL_BALANCE_SETTINGS(BAL_)};
static const range_t k_sup[] = {CTL_SUP_SETTINGS(SUP_)};
#define N_BAL (sizeof k_bal / sizeof k_bal[0])
#define N_SUP (sizeof k_sup / sizeof k_sup[0])

static void put(void *s, const range_t *r, float v)
{
    if (r->is_int) {
        uint32_t u = (uint32_t)v;
        memcpy((unsigned char *)s + r->off, &u, sizeof u);
    } else {
        memcpy((unsigned char *)s + r->off, &v, sizeof v);
    }
}

/* in range: the check passes the ranges (a joint constraint may still fail
 * at an end of one range: that is a different verdict, tested below) */
static int bal_ok(const ctl_balance_settings_t *s)
{
    return ctl_balance_settings_check(s, NULL) != CTL_E_SETTINGS;
}

static int sup_ok(const ctl_sup_settings_t *s)
{
    return ctl_sup_settings_check(s, NULL) != CTL_E_SETTINGS;
}

/* lo and hi accepted, one step outside rejected (floats: one ulp; integers: 1) */
#define CHECK_RANGE(T, def, r, ok) \
    do { \
        T x = def; \
        put(&x, r, r->lo); \
        CHECK_MSG(ok(&x), "%s = lo %g rejected", r->name, (double)r->lo); \
        put(&x, r, r->hi); \
        CHECK_MSG(ok(&x), "%s = hi %g rejected", r->name, (double)r->hi); \
        put(&x, r, r->is_int ? r->hi + 1.0f : nextafterf(r->hi, INFINITY)); \
        CHECK_MSG(!ok(&x), "%s above hi accepted", r->name); \
        if (r->is_int ? r->lo >= 1.0f : 1) { \
            put(&x, r, r->is_int ? r->lo - 1.0f : nextafterf(r->lo, -INFINITY)); \
            CHECK_MSG(!ok(&x), "%s below lo accepted", r->name); \
        } \
        if (!r->is_int) { \
            put(&x, r, NAN); \
            CHECK_MSG(!ok(&x), "%s = NaN accepted", r->name); \
            put(&x, r, INFINITY); \
            CHECK_MSG(!ok(&x), "%s = inf accepted", r->name); \
            put(&x, r, -INFINITY); \
            CHECK_MSG(!ok(&x), "%s = -inf accepted", r->name); \
        } \
    } while (0)

/* the rows of one module: every field once (the list covers the struct),
 * names and ids unique, ids in [id0, id0 + 99], defaults listed and in range */
static void check_rows(const range_t *r, size_t n, size_t struct_size, const void *def, unsigned id0)
{
    CHECK(n * 4u == struct_size);
    for (size_t i = 0; i < n; i++) {
        CHECK_MSG(r[i].id >= id0 && r[i].id <= id0 + 99u, "%s: id %u", r[i].name, r[i].id);
        CHECK_MSG(r[i].lo <= r[i].def && r[i].def <= r[i].hi, "%s: default outside its range", r[i].name);
        float v;
        uint32_t u;
        memcpy(&v, (const unsigned char *)def + r[i].off, sizeof v);
        memcpy(&u, (const unsigned char *)def + r[i].off, sizeof u);
        CHECK_MSG(r[i].is_int ? (float)u == r[i].def : memcmp(&v, &r[i].def, sizeof v) == 0, "%s: default", r[i].name);
        for (size_t j = i + 1; j < n; j++) {
            CHECK_MSG(r[i].id != r[j].id && strcmp(r[i].name, r[j].name) != 0 && r[i].off != r[j].off, "%s / %s",
                      r[i].name, r[j].name);
        }
    }
}

static ctl_balance_t fresh_c;

static void test_balance(void)
{
    ctl_balance_settings_t d;
    ctl_balance_settings_default(&d);
    CHECK(ctl_balance_settings_check(&d, NULL) == CTL_OK);
    check_rows(k_bal, N_BAL, sizeof d, &d, 100u);
    for (unsigned i = 0; i < N_BAL; i++) {
        const range_t *r = &k_bal[i];
        CHECK_RANGE(ctl_balance_settings_t, d, r, bal_ok);
    }
    /* speed_model: a large value, and one that is a float's bits */
    ctl_balance_settings_t x = d;
    x.speed_model = 0xFFFFFFFFu;
    CHECK(!bal_ok(&x));
    x.speed_model = 0x3F800000u; /* 1.0f */
    CHECK(!bal_ok(&x));
    /* dt: 1/4000 .. 1/20 s */
    ctl_balance_t c;
    CHECK(ctl_balance_init(&c, &d, 1.0f / 4000.0f) == CTL_OK);
    CHECK(ctl_balance_init(&c, &d, 1.0f / 20.0f) == CTL_OK);
    CHECK(ctl_balance_init(&c, &d, nextafterf(1.0f / 4000.0f, 0.0f)) == CTL_E_SETTINGS);
    CHECK(ctl_balance_init(&c, &d, nextafterf(1.0f / 20.0f, 1.0f)) == CTL_E_SETTINGS);
    CHECK(ctl_balance_init(&c, NULL, DT) == CTL_E_SETTINGS);
    CHECK(ctl_balance_init(NULL, &d, DT) == CTL_E_SETTINGS);
    /* a rejected init leaves the object as it was */
    CHECK(ctl_balance_init(&c, &d, DT) == CTL_OK);
    c.vint = 1.5f;
    ctl_balance_t before = c;
    x = d;
    x.duty_max = 2.0f;
    CHECK(ctl_balance_init(&c, &x, DT) == CTL_E_SETTINGS);
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    /* set keeps the state and takes the new settings */
    x = d;
    x.kp = 800.0f;
    CHECK(ctl_balance_set(&c, &x) == CTL_OK && c.s.kp == 800.0f && c.vint == 1.5f && c.dt == DT);
    /* set in place: settings and coefficients as a fresh init with them
     * (for every speed model), the state untouched; its own settings too */
    for (uint32_t m = CTL_SPEED_FORCE; m <= CTL_SPEED_FORCE_SLOPE; m++) {
        ctl_balance_t fresh;
        x.speed_model = m;
        x.kff = m == CTL_SPEED_BODY ? 1000.0f : d.kff; /* kp <= kff: k_ext 0 after a positive one */
        CHECK(ctl_balance_init(&fresh, &x, DT) == CTL_OK && ctl_balance_set(&c, &x) == CTL_OK);
        CHECK(memcmp(&c, &fresh, offsetof(ctl_balance_t, vint)) == 0 && c.vint == 1.5f);
        CHECK(ctl_balance_set(&c, &c.s) == CTL_OK && memcmp(&c, &fresh, offsetof(ctl_balance_t, vint)) == 0);
    }
    /* the joint constraint body_inertia: body_j > body_ml^2 / mass_eff */
    x = d;
    x.body_ml = 50.0f;
    x.mass_eff = 100.0f;
    x.body_j = nextafterf(25.0f, INFINITY);
    unsigned which = 99u;
    CHECK(ctl_balance_settings_check(&x, &which) == CTL_OK);
    x.body_j = 25.0f;
    CHECK(ctl_balance_settings_check(&x, &which) == CTL_E_CONSTRAINT && which == 20u);
    CHECK(ctl_balance_init(&fresh_c, &x, DT) == CTL_E_CONSTRAINT);
    x = d;
    /* a rejected set changes nothing */
    before = c;
    x.wheel_radius = 0.0f;
    CHECK(ctl_balance_set(&c, &x) == CTL_E_SETTINGS && memcmp(&c, &before, sizeof c) == 0);
    CHECK(ctl_balance_set(&c, NULL) == CTL_E_SETTINGS && ctl_balance_set(NULL, &d) == CTL_E_SETTINGS);
}

static void test_supervisor(void)
{
    ctl_sup_settings_t d;
    ctl_sup_settings_default(&d);
    CHECK(ctl_sup_settings_check(&d, NULL) == CTL_OK);
    check_rows(k_sup, N_SUP, sizeof d, &d, 200u);
    for (unsigned i = 0; i < N_SUP; i++) {
        const range_t *r = &k_sup[i];
        CHECK_RANGE(ctl_sup_settings_t, d, r, sup_ok);
    }
    /* joint constraints: supply_window (min < max), arm_inside_tilt (arm_pitch_max < tilt_pitch_limit) */
    ctl_sup_settings_t x = d;
    unsigned which = 99u;
    x.supply_min_v = 999.0f;
    x.supply_max_v = 1000.0f;
    CHECK(ctl_sup_settings_check(&x, NULL) == CTL_OK);
    x.supply_min_v = 1000.0f; /* empty */
    CHECK(ctl_sup_settings_check(&x, &which) == CTL_E_CONSTRAINT && which == 40u);
    x.supply_min_v = 1000.0f;
    x.supply_max_v = 10.0f;
    CHECK(ctl_sup_settings_check(&x, &which) == CTL_E_CONSTRAINT && which == 40u);
    x = d;
    x.tilt_pitch_limit = 0.1f;
    x.arm_pitch_max = nextafterf(0.1f, 0.0f);
    CHECK(ctl_sup_settings_check(&x, NULL) == CTL_OK);
    x.arm_pitch_max = 0.1f;
    which = 99u;
    CHECK(ctl_sup_settings_check(&x, &which) == CTL_E_CONSTRAINT && which == 41u);
    ctl_supervisor_t j;
    CHECK(ctl_sup_init(&j, &x, DT) == CTL_E_CONSTRAINT);
    x.arm_pitch_max = NAN; /* a range error before any constraint */
    CHECK(ctl_sup_settings_check(&x, NULL) == CTL_E_SETTINGS);
    /* dt */
    ctl_supervisor_t c;
    CHECK(ctl_sup_init(&c, &d, 1.0f / 4000.0f) == 0 && ctl_sup_init(&c, &d, 1.0f / 20.0f) == 0);
    CHECK(ctl_sup_init(&c, &d, nextafterf(1.0f / 20.0f, 1.0f)) != 0 && ctl_sup_init(&c, &d, NAN) != 0);
    CHECK(ctl_sup_init(&c, NULL, DT) != 0 && ctl_sup_init(NULL, &d, DT) != 0);
    /* a rejected init leaves the supervisor as it was; set keeps state and counters */
    CHECK(ctl_sup_init(&c, &d, DT) == 0);
    ctl_sup_force_fault(&c, CTL_STOP_WATCHDOG);
    ctl_supervisor_t before = c;
    x = d;
    x.lift_acc_th = 0.0f;
    CHECK(ctl_sup_init(&c, &x, DT) != 0);
    CHECK(memcmp(&c, &before, sizeof c) == 0);
    x = d;
    x.tilt_time_s = 0.2f;
    CHECK(ctl_sup_set(&c, &x) == 0 && c.s.tilt_time_s == 0.2f && ctl_sup_state(&c) == CTL_SUP_FAULT &&
          ctl_sup_reason(&c) == CTL_STOP_WATCHDOG);
    /* the step limits: t / dt rounded, at least 1 step */
    CHECK(c.lim[CTL_SUP_LIM_TILT] == 100u && c.lim[CTL_SUP_LIM_ARM] == 250u && c.lim[CTL_SUP_LIM_FUSION] == 1u);
    /* set with its own settings; a rejected set (also max <= min supply) changes nothing */
    before = c;
    CHECK(ctl_sup_set(&c, &c.s) == 0 && memcmp(&c, &before, sizeof c) == 0);
    x.supply_max_v = x.supply_min_v;
    CHECK(ctl_sup_set(&c, &x) != 0 && memcmp(&c, &before, sizeof c) == 0);
    CHECK(ctl_sup_set(&c, NULL) == CTL_E_SETTINGS && ctl_sup_set(NULL, &d) == CTL_E_SETTINGS);
}

/* The stable region of ctl_balance.h: th'' = a th - b tau with a, b from
 * the settings, computed here in double from the header's formulas; the
 * region ends at wn^2 = b kp - a >= a and zeta = b kd / (2 wn) >= 0.3.
 * The defaults' model is the header's (a = 24.5, b = 0.143: kp > 172 for
 * bare stability) and they are inside. */
static void test_stable_region(void)
{
    ctl_balance_settings_t d;
    ctl_balance_settings_default(&d);
    const double ml = d.body_ml, M = d.mass_eff, J = d.body_j, r = d.wheel_radius;
    const double je = J - ml * ml / M, a = ml * 9.80665 / je, b = (1.0 + ml / (M * r)) / je;
    CHECK_MSG(fabs(a - 24.5) < 0.1 && fabs(b - 0.143) < 0.001, "a %g b %g", a, b);
    CHECK_MSG(fabs(a / b - 172.0) < 1.0, "bare stability needs kp > %g", a / b);
    CHECK(ctl_balance_gains_stable(&d));
    ctl_balance_settings_t x = d;
    const double kp_min = 2.0 * a / b; /* wn^2 >= a */
    x.kp = (float)(kp_min * 1.001);
    CHECK(ctl_balance_gains_stable(&x));
    x.kp = (float)(kp_min * 0.999);
    CHECK(!ctl_balance_gains_stable(&x));
    x.kp = 172.5f; /* stable, no margin */
    CHECK(!ctl_balance_gains_stable(&x));
    x.kp = 0.0f; /* issue 11: accepted live before */
    CHECK(!ctl_balance_gains_stable(&x));
    x = d;
    const double wn = sqrt(b * d.kp - a), kd_min = 2.0 * 0.3 * wn / b;
    x.kd = (float)(kd_min * 1.001);
    CHECK(ctl_balance_gains_stable(&x));
    x.kd = (float)(kd_min * 0.999);
    CHECK(!ctl_balance_gains_stable(&x));
    x.kd = 0.0f;
    CHECK(!ctl_balance_gains_stable(&x));
    x = d;
    x.kp = NAN;
    CHECK(!ctl_balance_gains_stable(&x));
}

/* The defaults, bit for bit the float literals of the released values
 * (copied here, not read from the tables). */
static void test_defaults(void)
{
    static const ctl_balance_settings_t b = {
        .kp = 900.0f,
        .kd = 115.0f,
        .kff = 172.0f,
        .speed_kp = 0.04f,
        .speed_ki = 0.004f,
        .trim_max = 0.12f,
        .lean_max = 0.20f,
        .yaw_kp = 20.0f,
        .yaw_ki = 40.0f,
        .yaw_rate_max = 2.0f,
        .torque_per_duty = 60.0f,
        .duty_max = 0.95f,
        .slew_per_s = 40.0f,
        .wheel_radius = 0.24f,
        .mass_eff = 94.0f,
        .body_j = 95.9f,
        .body_ml = 78.0f,
        .speed_leak_s = 10.0f,
        .speed_max = 12.0f,
        .speed_model = CTL_SPEED_FORCE,
        .blend_s = 3.0f,
        .slope_gain = 1.8f,
        .slope_deadband = 0.15f,
        .wheel_speed_ki = 0.02f,
        .wheel_blend_s = 0.3f,
    };
    static const ctl_sup_settings_t s = {
        .tilt_pitch_limit = 0.35f,
        .tilt_roll_limit = 0.52f,
        .tilt_time_s = 0.10f,
        .arm_pitch_max = 0.087f,
        .arm_rate_max = 0.20f,
        .arm_time_s = 0.50f,
        .stale_time_s = 0.020f,
        .fusion_time_s = 0.0f,
        .deadline_miss_max = 3u,
        .supply_min_v = 30.0f,
        .supply_max_v = 60.0f,
        .supply_time_s = 0.050f,
        .sat_time_s = 0.50f,
        .lift_acc_th = 2.0f,
        .lift_time_s = 0.15f,
        .lift_lp_s = 0.05f,
        .arm_timeout_s = 5.0f,
    };
    ctl_balance_settings_t bd;
    ctl_sup_settings_t sd;
    memset(&bd, 0xA5, sizeof bd);
    memset(&sd, 0xA5, sizeof sd);
    ctl_balance_settings_default(&bd);
    ctl_sup_settings_default(&sd);
    CHECK(memcmp(&bd, &b, sizeof b) == 0);
    CHECK(memcmp(&sd, &s, sizeof s) == 0);
}

int main(void)
{
    test_defaults();
    test_balance();
    test_supervisor();
    test_stable_region();
    CHECK_DONE();
}
