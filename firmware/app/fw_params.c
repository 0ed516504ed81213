/* SPDX-License-Identifier: Apache-2.0 */
/* fw_params.c — the parameter table, generated from the modules' settings
 * lists, and the change policy (fw_param_set). See fw_params.h. */
#include "fw_params.h"
#include "fw_app.h"
#include "ctl_float.h"

#include <string.h>

#if FW_PARAM_DOC
#define DOC_(text) text
#else
#define DOC_(text) ""
#endif

/* ---- the table ----
 * One adapter per module: a line of its list becomes rows of the table,
 * named "<module>.<field>", the value at <path> in fw_config_t. Adding a
 * module (its list in its header, its struct in fw_config_t) is here: its
 * adapter and its entry in k_params, and, when it has joint constraints,
 * their adapter in k_constraints and their block in joint(). */
#define SYS_(name, kind, unit, def, lo, hi, id, cls, desc) ROW_##kind("sys.", name, name, unit, lo, hi, id, cls, desc)
#define FUSION_(name, kind, unit, def, lo, hi, id, cls, desc) \
    ROW_##kind("fusion.", name, fusion.name, unit, lo, hi, id, cls, desc)
#define CTL_(name, kind, unit, def, lo, hi, id, cls, desc) \
    ROW_##kind("ctl.", name, ctl.name, unit, lo, hi, id, cls, desc)
#define SUP_(name, kind, unit, def, lo, hi, id, cls, desc) \
    ROW_##kind("sup.", name, sup.name, unit, lo, hi, id, cls, desc)
#define CAL_(name, kind, unit, def, lo, hi, id, cls, desc) \
    ROW_##kind("cal.", name, cal.name, unit, lo, hi, id, cls, desc)

/* The rows of one field by kind: a scalar is one row, a 3-vector three
 * (_x, _y, _z), a 3x3 matrix nine (_00 .. _22), with consecutive ids; a
 * matrix given as two lines (fusion_cal.h) has its diagonal in M33_DIAG
 * and the rest in M33_OFF, element (r, c) at id + 3r + c either way. */
/* NOLINTBEGIN(bugprone-macro-parentheses): pre is a string literal that is
 * concatenated and path a member designator for offsetof; parentheses break both */
#define ROW_(full_name, path, type, unit, lo, hi, id, cls, desc) \
    {(uint16_t)(id), (uint16_t)offsetof(fw_config_t, path), type, FW_PARAM_##cls, lo, hi, full_name, unit, DOC_(desc)},
#define ROW_F32(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name, path, FW_PARAM_F32, unit, lo, hi, id, cls, desc)
#define ROW_U32(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name, path, FW_PARAM_U32, unit, lo, hi, id, cls, desc)
#define ROW_U8(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name, path, FW_PARAM_U8, unit, lo, hi, id, cls, desc)
#define ROW_V3(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name "_x", path[0], FW_PARAM_F32, unit, lo, hi, (id) + 0, cls, desc) \
    ROW_(pre #name "_y", path[1], FW_PARAM_F32, unit, lo, hi, (id) + 1, cls, desc) \
    ROW_(pre #name "_z", path[2], FW_PARAM_F32, unit, lo, hi, (id) + 2, cls, desc)
#define ROW_M33(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name "_00", path[0], FW_PARAM_F32, unit, lo, hi, (id) + 0, cls, desc) \
    ROW_(pre #name "_01", path[1], FW_PARAM_F32, unit, lo, hi, (id) + 1, cls, desc) \
    ROW_(pre #name "_02", path[2], FW_PARAM_F32, unit, lo, hi, (id) + 2, cls, desc) \
    ROW_(pre #name "_10", path[3], FW_PARAM_F32, unit, lo, hi, (id) + 3, cls, desc) \
    ROW_(pre #name "_11", path[4], FW_PARAM_F32, unit, lo, hi, (id) + 4, cls, desc) \
    ROW_(pre #name "_12", path[5], FW_PARAM_F32, unit, lo, hi, (id) + 5, cls, desc) \
    ROW_(pre #name "_20", path[6], FW_PARAM_F32, unit, lo, hi, (id) + 6, cls, desc) \
    ROW_(pre #name "_21", path[7], FW_PARAM_F32, unit, lo, hi, (id) + 7, cls, desc) \
    ROW_(pre #name "_22", path[8], FW_PARAM_F32, unit, lo, hi, (id) + 8, cls, desc)
#define ROW_M33_DIAG(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name "_00", path[0], FW_PARAM_F32, unit, lo, hi, (id) + 0, cls, desc) \
    ROW_(pre #name "_11", path[4], FW_PARAM_F32, unit, lo, hi, (id) + 4, cls, desc) \
    ROW_(pre #name "_22", path[8], FW_PARAM_F32, unit, lo, hi, (id) + 8, cls, desc)
#define ROW_M33_OFF(pre, name, path, unit, lo, hi, id, cls, desc) \
    ROW_(pre #name "_01", path[1], FW_PARAM_F32, unit, lo, hi, (id) + 1, cls, desc) \
    ROW_(pre #name "_02", path[2], FW_PARAM_F32, unit, lo, hi, (id) + 2, cls, desc) \
    ROW_(pre #name "_10", path[3], FW_PARAM_F32, unit, lo, hi, (id) + 3, cls, desc) \
    ROW_(pre #name "_12", path[5], FW_PARAM_F32, unit, lo, hi, (id) + 5, cls, desc) \
    ROW_(pre #name "_20", path[6], FW_PARAM_F32, unit, lo, hi, (id) + 6, cls, desc) \
    ROW_(pre #name "_21", path[7], FW_PARAM_F32, unit, lo, hi, (id) + 7, cls, desc)
/* NOLINTEND(bugprone-macro-parentheses) */

static const fw_param_info_t k_params[] = {FW_SYS_SETTINGS(SYS_) CTL_BALANCE_SETTINGS(CTL_) CTL_SUP_SETTINGS(SUP_)
                                               FUSION_SETTINGS(FUSION_) FUSION_CAL_SETTINGS(CAL_)};

#define N_PARAMS (sizeof k_params / sizeof k_params[0])

size_t fw_param_count(void)
{
    return N_PARAMS;
}

const fw_param_info_t *fw_param_at(size_t i)
{
    return i < N_PARAMS ? &k_params[i] : NULL;
}

const fw_param_info_t *fw_param_find(uint16_t id)
{
    for (size_t i = 0; i < N_PARAMS; i++) {
        if (k_params[i].id == id) {
            return &k_params[i];
        }
    }
    return NULL;
}

const fw_param_info_t *fw_param_find_name(const char *name)
{
    for (size_t i = 0; name && i < N_PARAMS; i++) {
        if (strcmp(k_params[i].name, name) == 0) {
            return &k_params[i];
        }
    }
    return NULL;
}

const char *fw_param_class_name(unsigned cls)
{
    return cls == FW_PARAM_LIVE ? "LIVE" : cls == FW_PARAM_DISARMED ? "DISARMED" : cls == FW_PARAM_BOOT ? "BOOT" : NULL;
}

/* ---- values ---- */

float fw_config_param_get(const fw_config_t *c, const fw_param_info_t *p)
{
    const unsigned char *base = (const unsigned char *)c + p->offset;
    if (p->type == FW_PARAM_U32) {
        uint32_t u;
        memcpy(&u, base, sizeof u);
        return (float)u;
    }
    if (p->type == FW_PARAM_U8) {
        return (float)*base;
    }
    float f;
    memcpy(&f, base, sizeof f);
    return f;
}

int fw_config_param_set(fw_config_t *c, const fw_param_info_t *p, float v)
{
    /* NaN fails the comparisons; the ranges are finite */
    if (!c || !p || !(v >= p->min && v <= p->max)) {
        return FW_PARAM_E_RANGE;
    }
    unsigned char *base = (unsigned char *)c + p->offset;
    if (p->type == FW_PARAM_F32) {
        memcpy(base, &v, sizeof v);
        return FW_PARAM_OK;
    }
    uint32_t u = (uint32_t)v; /* 0 <= v <= max < 2^24: exact */
    if ((float)u != v) {
        return FW_PARAM_E_RANGE; /* an integer parameter takes whole numbers only */
    }
    if (p->type == FW_PARAM_U8) {
        *base = (uint8_t)u;
    } else {
        memcpy(base, &u, sizeof u);
    }
    return FW_PARAM_OK;
}

int fw_is_rotation(const float m[9])
{
    for (int i = 0; i < 9; i++) {
        if (!ctl_finite(m[i])) {
            return 0;
        }
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            float d = m[3 * i] * m[3 * j] + m[3 * i + 1] * m[3 * j + 1] + m[3 * i + 2] * m[3 * j + 2];
            if (ctl_absf(d - (i == j ? 1.0f : 0.0f)) > 1e-3f) {
                return 0;
            }
        }
    }
    float det =
        m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
    return det > 0.0f;
}

/* ---- joint constraints ----
 * All of them in one table: FW_CONSTRAINTS, then each module's own
 * (evaluated here on the module's part of the configuration, as the
 * module's check does). A code is stable (the wire): 0..99, checked here,
 * in the module's block (test_fw_app). */
#define INFO_(module, name, code, why) \
    {(uint8_t)(FW_PARAM_E_JOINT + (code)), module "." #name, "Joint." module "." #name, DOC_(why)},
#define FUSION_INFO_(name, code, holds, why) INFO_("fusion", name, code, why)
#define CTL_INFO_(name, code, holds, why)    INFO_("ctl", name, code, why)
#define SUP_INFO_(name, code, holds, why)    INFO_("sup", name, code, why)
#define FW_INFO_(name, code, holds, why)     INFO_("fw", name, code, why)
#define CAL_INFO_(name, code, holds, why)    INFO_("cal", name, code, why)
static const fw_param_constraint_t k_constraints[] = {FW_CONSTRAINTS(FW_INFO_) CTL_BALANCE_CONSTRAINTS(
    CTL_INFO_) CTL_SUP_CONSTRAINTS(SUP_INFO_) FUSION_CONSTRAINTS(FUSION_INFO_) FUSION_CAL_CONSTRAINTS(CAL_INFO_)};
#define N_CONSTRAINTS                      (sizeof k_constraints / sizeof k_constraints[0])
#define CODE_FITS_(name, code, holds, why) _Static_assert((code) >= 0 && (code) <= 99, #name ": code 0..99");
FW_CONSTRAINTS(CODE_FITS_)
CTL_BALANCE_CONSTRAINTS(CODE_FITS_)
CTL_SUP_CONSTRAINTS(CODE_FITS_)
FUSION_CONSTRAINTS(CODE_FITS_)
FUSION_CAL_CONSTRAINTS(CODE_FITS_)

size_t fw_param_constraint_count(void)
{
    return N_CONSTRAINTS;
}
const fw_param_constraint_t *fw_param_constraint_at(size_t i)
{
    return i < N_CONSTRAINTS ? &k_constraints[i] : NULL;
}

const char *fw_param_status_name(unsigned code)
{
    for (size_t i = 0; i < N_CONSTRAINTS; i++) {
        if (k_constraints[i].status == code) {
            return k_constraints[i].label;
        }
    }
    switch (code) {
#define STATUS_CASE_(name, code, label) \
    case code: \
        return label;
        FW_PARAM_STATUSES(STATUS_CASE_)
#undef STATUS_CASE_
    default:
        return NULL;
    }
}

/* The first joint constraint c breaks: its code, or FW_PARAM_OK. The
 * ranges hold (checked first), so every value is finite. */
static int joint(const fw_config_t *c)
{
#define HOLDS_(name, code, holds, why) \
    if (!(holds)) { \
        return (int)(FW_PARAM_E_JOINT + (code)); \
    }
    FW_CONSTRAINTS(HOLDS_)
    {
        const ctl_balance_settings_t *s = &c->ctl;
        CTL_BALANCE_CONSTRAINTS(HOLDS_)
    }
    {
        const ctl_sup_settings_t *s = &c->sup;
        CTL_SUP_CONSTRAINTS(HOLDS_)
    }
    {
        const fusion_settings_t *s = &c->fusion;
        FUSION_CONSTRAINTS(HOLDS_)
    }
    {
        const fusion_cal_t *s = &c->cal;
        FUSION_CAL_CONSTRAINTS(HOLDS_)
    }
#undef HOLDS_
    return FW_PARAM_OK;
}

int fw_config_check(const fw_config_t *c)
{
    if (!c) {
        return FW_PARAM_E_RANGE;
    }
    for (size_t i = 0; i < N_PARAMS; i++) {
        float v = fw_config_param_get(c, &k_params[i]);
        if (!(v >= k_params[i].min && v <= k_params[i].max)) {
            return FW_PARAM_E_RANGE; /* NaN too */
        }
    }
    int j = joint(c);
    if (j != FW_PARAM_OK) {
        return j;
    }
    return ctl_balance_gains_stable(&c->ctl) ? FW_PARAM_OK : FW_PARAM_E_UNSTABLE;
}

/* ---- the policy ---- */

static int within(const fw_param_info_t *p, size_t base, size_t size)
{
    return p->offset >= base && p->offset < base + size;
}

int fw_param_set(fw_app_t *app, uint16_t id, float value)
{
    const fw_param_info_t *p = fw_param_find(id);
    if (!p) {
        return FW_PARAM_E_UNKNOWN;
    }
    if (!app) {
        return FW_PARAM_E_FAILED;
    }
    if (p->cls == FW_PARAM_BOOT) {
        return FW_PARAM_E_BOOT;
    }
    const uint32_t st = app->sup.state;
    if (p->cls == FW_PARAM_DISARMED && (st == CTL_SUP_ARMING || st == CTL_SUP_BALANCING)) {
        return FW_PARAM_E_RUNNING;
    }
    fw_config_t c = app->cfg;
    int r = fw_config_param_set(&c, p, value);
    if (r == FW_PARAM_OK) {
        r = fw_config_check(&c);
    }
    if (r != FW_PARAM_OK) {
        return r; /* nothing changed */
    }
    /* Apply to the module that owns it. The supervisor keeps its state,
     * reason and counters (ctl_sup_set), the controller its state; the
     * fusion (DISARMED only) starts again from a still period, also after
     * a calibration change (what it learned came through the old one). */
    if (within(p, offsetof(fw_config_t, ctl), sizeof c.ctl)) {
        if (ctl_balance_set(&app->ctl, &c.ctl) != CTL_OK) {
            return FW_PARAM_E_FAILED;
        }
    } else if (within(p, offsetof(fw_config_t, sup), sizeof c.sup)) {
        if (ctl_sup_set(&app->sup, &c.sup) != 0) {
            return FW_PARAM_E_FAILED;
        }
    } else if (within(p, offsetof(fw_config_t, fusion), sizeof c.fusion) ||
               within(p, offsetof(fw_config_t, cal), sizeof c.cal)) {
        if (fusion_init(&app->fusion, &c.fusion) != FUSION_OK) {
            return FW_PARAM_E_FAILED; /* checked above: does not happen */
        }
        app->cal_identity = (uint8_t)fusion_cal_is_identity(&c.cal);
        app->raw_identity = (uint8_t)(app->cal_identity & app->mount_identity);
    }
    app->odo_tick_lim = 0u; /* the odometry tick limit depends on odo_rate_max */
    app->cfg = c;
    return FW_PARAM_OK;
}

hal_status_t fw_param_get(const fw_app_t *app, uint16_t id, float *value)
{
    const fw_param_info_t *p = fw_param_find(id);
    if (!app || !p || !value) {
        return HAL_E_PARAM;
    }
    *value = fw_config_param_get(&app->cfg, p);
    return HAL_OK;
}
