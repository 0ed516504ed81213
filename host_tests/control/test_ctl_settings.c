/* Unit test of the settings tables of control/ (ctl_settings_load): every
 * field of ctl_balance_settings_t and ctl_sup_settings_t accepts exactly the
 * range its header documents (bounds inclusive, one ulp outside rejected,
 * NaN/inf rejected for floats), the defaults are accepted and are exactly
 * the released values, dt is
 * checked, and a rejected init leaves the object untouched. The expected ranges
 * below are copied from the header comments (the specification), not from
 * the tables under test. */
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
    float lo, hi;
    int is_int;
} range_t;

#define BF(f, lo, hi) {#f, offsetof(ctl_balance_settings_t, f), lo, hi, 0}
static const range_t k_bal[] = {
    BF(kp, 0.0f, 1e4f),          BF(kd, 0.0f, 2e3f),          BF(kff, 0.0f, 1e4f),
    BF(speed_kp, 0.0f, 1.0f),    BF(speed_ki, 0.0f, 1.0f),    BF(trim_max, 0.0f, 0.35f),
    BF(lean_max, 0.0f, 0.35f),   BF(yaw_kp, 0.0f, 500.0f),    BF(yaw_ki, 0.0f, 2000.0f),
    BF(yaw_rate_max, 0.0f, 6.0f), BF(torque_per_duty, 0.01f, 1e4f), BF(duty_max, 0.05f, 1.0f),
    BF(slew_per_s, 0.01f, 1e6f), BF(wheel_radius, 0.02f, 1.0f), BF(mass_eff, 0.1f, 1e4f),
    BF(body_j, 0.01f, 1e4f),     BF(body_ml, 0.01f, 1e4f),    BF(speed_leak_s, 0.01f, 1e4f),
    BF(speed_max, 0.1f, 100.0f), BF(blend_s, 0.1f, 100.0f),   BF(slope_gain, 0.0f, 100.0f),
    BF(slope_deadband, 0.0f, 10.0f), BF(wheel_speed_ki, 0.0f, 1.0f), BF(wheel_blend_s, 0.02f, 10.0f),
    {"speed_model", offsetof(ctl_balance_settings_t, speed_model), 0.0f, 3.0f, 1},
};
#define SF(f, lo, hi) {#f, offsetof(ctl_sup_settings_t, f), lo, hi, 0}
static const range_t k_sup[] = {
    SF(tilt_pitch_limit, 0.05f, 1.2f), SF(tilt_roll_limit, 0.05f, 1.2f), SF(tilt_time_s, 0.0f, 2.0f),
    SF(arm_pitch_max, 0.0f, 0.5f),     SF(arm_rate_max, 0.0f, 2.0f),     SF(arm_time_s, 0.0f, 5.0f),
    SF(stale_time_s, 0.001f, 1.0f),    SF(fusion_time_s, 0.0f, 1.0f),    SF(supply_time_s, 0.0f, 2.0f),
    SF(sat_time_s, 0.01f, 10.0f),      SF(lift_acc_th, 0.5f, 20.0f),     SF(lift_time_s, 0.01f, 2.0f),
    SF(lift_lp_s, 0.0f, 1.0f),
    /* supply_min_v, supply_max_v: 0..1000 and max > min, below */
    {"deadline_miss_max", offsetof(ctl_sup_settings_t, deadline_miss_max), 1.0f, 1000.0f, 1},
};

static void put(void *s, const range_t *r, float v)
{
    if (r->is_int) {
        uint32_t u = (uint32_t)v;
        memcpy((unsigned char *)s + r->off, &u, sizeof u);
    } else {
        memcpy((unsigned char *)s + r->off, &v, sizeof v);
    }
}

static int bal_ok(const ctl_balance_settings_t *s)
{
    ctl_balance_t c;
    return ctl_balance_init(&c, s, DT) == CTL_OK;
}

static int sup_ok(const ctl_sup_settings_t *s)
{
    ctl_supervisor_t c;
    return ctl_sup_init(&c, s, DT) == 0;
}

/* lo and hi accepted, one step outside rejected (floats: one ulp; integers: 1) */
#define CHECK_RANGE(T, def, r, ok)                                                             \
    do {                                                                                       \
        T x = def;                                                                             \
        put(&x, r, r->lo);                                                                     \
        CHECK_MSG(ok(&x), "%s = lo %g rejected", r->name, (double)r->lo);                      \
        put(&x, r, r->hi);                                                                     \
        CHECK_MSG(ok(&x), "%s = hi %g rejected", r->name, (double)r->hi);                      \
        put(&x, r, r->is_int ? r->hi + 1.0f : nextafterf(r->hi, INFINITY));                    \
        CHECK_MSG(!ok(&x), "%s above hi accepted", r->name);                                   \
        if (r->is_int ? r->lo >= 1.0f : 1) {                                                   \
            put(&x, r, r->is_int ? r->lo - 1.0f : nextafterf(r->lo, -INFINITY));               \
            CHECK_MSG(!ok(&x), "%s below lo accepted", r->name);                               \
        }                                                                                      \
        if (!r->is_int) {                                                                      \
            put(&x, r, NAN);                                                                   \
            CHECK_MSG(!ok(&x), "%s = NaN accepted", r->name);                                  \
            put(&x, r, INFINITY);                                                              \
            CHECK_MSG(!ok(&x), "%s = inf accepted", r->name);                                  \
            put(&x, r, -INFINITY);                                                             \
            CHECK_MSG(!ok(&x), "%s = -inf accepted", r->name);                                 \
        }                                                                                      \
    } while (0)

static void test_balance(void)
{
    ctl_balance_settings_t d;
    ctl_balance_settings_default(&d);
    CHECK(bal_ok(&d));
    CHECK(sizeof k_bal / sizeof k_bal[0] * 4u == sizeof d); /* every field listed */
    for (unsigned i = 0; i < sizeof k_bal / sizeof k_bal[0]; i++) {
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
    CHECK(sup_ok(&d));
    for (unsigned i = 0; i < sizeof k_sup / sizeof k_sup[0]; i++) {
        const range_t *r = &k_sup[i];
        CHECK_RANGE(ctl_sup_settings_t, d, r, sup_ok);
    }
    /* supply range: 0 <= min < max <= 1000 */
    ctl_sup_settings_t x = d;
    x.supply_min_v = 0.0f;
    x.supply_max_v = 1000.0f;
    CHECK(sup_ok(&x));
    x.supply_min_v = -1e-3f;
    CHECK(!sup_ok(&x));
    x.supply_min_v = 0.0f;
    x.supply_max_v = nextafterf(1000.0f, INFINITY);
    CHECK(!sup_ok(&x));
    x.supply_max_v = 1000.0f;
    x.supply_min_v = NAN;
    CHECK(!sup_ok(&x));
    x.supply_min_v = 999.0f;
    CHECK(sup_ok(&x));
    x.supply_min_v = 1000.0f; /* empty */
    CHECK(!sup_ok(&x));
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
    CHECK(ctl_sup_set(&c, NULL) != 0 && ctl_sup_set(NULL, &d) != 0);
}

/* The defaults, bit for bit the float literals of the released values
 * (copied here, not read from the tables). */
static void test_defaults(void)
{
    static const ctl_balance_settings_t b = {
        .kp = 900.0f, .kd = 115.0f, .kff = 172.0f, .speed_kp = 0.04f, .speed_ki = 0.004f,
        .trim_max = 0.12f, .lean_max = 0.20f, .yaw_kp = 20.0f, .yaw_ki = 40.0f, .yaw_rate_max = 2.0f,
        .torque_per_duty = 60.0f, .duty_max = 0.95f, .slew_per_s = 40.0f, .wheel_radius = 0.24f,
        .mass_eff = 94.0f, .body_j = 95.9f, .body_ml = 78.0f, .speed_leak_s = 10.0f, .speed_max = 12.0f,
        .speed_model = CTL_SPEED_FORCE, .blend_s = 3.0f, .slope_gain = 1.8f, .slope_deadband = 0.15f,
        .wheel_speed_ki = 0.02f, .wheel_blend_s = 0.3f,
    };
    static const ctl_sup_settings_t s = {
        .tilt_pitch_limit = 0.35f, .tilt_roll_limit = 0.52f, .tilt_time_s = 0.10f, .arm_pitch_max = 0.087f,
        .arm_rate_max = 0.20f, .arm_time_s = 0.50f, .stale_time_s = 0.020f, .fusion_time_s = 0.0f,
        .deadline_miss_max = 3u, .supply_min_v = 30.0f, .supply_max_v = 60.0f, .supply_time_s = 0.050f,
        .sat_time_s = 0.50f, .lift_acc_th = 2.0f, .lift_time_s = 0.15f, .lift_lp_s = 0.05f,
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
    CHECK_DONE();
}
