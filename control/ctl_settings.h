/* SPDX-License-Identifier: Apache-2.0 */
/*
 * ctl_settings.h — how control/'s settings are declared, and their range
 * check.
 *
 * Each module's settings are one declarative list in its own header
 * (CTL_BALANCE_SETTINGS in ctl_balance.h, CTL_SUP_SETTINGS in
 * ctl_supervisor.h), one line per setting:
 *
 *   X(name, kind, unit, default, lo, hi, id, class, "description")
 *
 *   kind   F32 (float) or U32 (uint32_t; lo, hi and default are whole numbers)
 *   unit   SI unit as a string, "" when dimensionless
 *   lo, hi the accepted range, both ends included; NaN and inf never pass
 *   id     the parameter id of the firmware's table (fw_params.h): stable,
 *          it is what the CAN parameter protocol and the stored parameters use
 *   class  LIVE, DISARMED or BOOT: when the firmware may change it
 *          (fw_params.h says what each class allows)
 *
 * From that one list come the struct fields, the defaults, the range check
 * below (CTL_SETTINGS_RANGE_ROW), the firmware's parameter table and its
 * README reference, and the tests' expectations. Joint constraints (a
 * relation between settings) sit beside each list, one named check with the
 * reason it exists.
 *
 * C11, single precision, no heap, no libm.
 */
#ifndef UPRIGHT_CTL_SETTINGS_H
#define UPRIGHT_CTL_SETTINGS_H

#include <stddef.h>
#include <stdint.h>
#include "hal_status.h" /* the error convention */

#ifdef __cplusplus
extern "C" {
#endif

/* What a setting's kind means in the struct. */
#define CTL_SETTING_TYPE_F32                                              float
#define CTL_SETTING_TYPE_U32                                              uint32_t
#define CTL_SETTING_FIELD(name, kind, unit, def, lo, hi, id, cls, desc)   CTL_SETTING_TYPE_##kind name;
/* NOLINTNEXTLINE(bugprone-macro-parentheses): def may be a braced list, name is a member designator */
#define CTL_SETTING_DEFAULT(name, kind, unit, def, lo, hi, id, cls, desc) .name = def,

/* The step period both modules accept [s]: 4000 Hz .. 20 Hz. */
#define CTL_DT_MIN (1.0f / 4000.0f)
#define CTL_DT_MAX (1.0f / 20.0f)

/* A module's range table, one row per line of its list, in field order:
 * the settings struct is those fields, 4 bytes each, nothing else (each
 * module asserts it). */
typedef struct ctl_setting_range {
    float lo, hi; /* accepted range, ends included */
} ctl_setting_range_t;
#define CTL_SETTING_RANGE(name, kind, unit, def, lo, hi, id, cls, desc)   {lo, hi},
/* Which fields are uint32_t rather than float: a bit mask, bit i for the
 * i-th line of the list (CTL_SETTING_INDEX numbers the lines, in a
 * module's own enum: CTL_FIELD_<name>). */
#define CTL_SETTING_INDEX(name, kind, unit, def, lo, hi, id, cls, desc)   CTL_FIELD_##name,
#define CTL_SETTING_U32_BIT_F32(name)                                     0u
#define CTL_SETTING_U32_BIT_U32(name)                                     (1u << CTL_FIELD_##name)
#define CTL_SETTING_U32_BIT(name, kind, unit, def, lo, hi, id, cls, desc) | CTL_SETTING_U32_BIT_##kind(name)

/* 1 when each of the n 4-byte fields of the settings at s (n <= 32) is
 * inside its range r[i] (so a float is also finite; a uint32_t field when
 * bit i of u32_fields is set), else 0. */
int ctl_settings_in_range(const void *s, const ctl_setting_range_t *r, uint32_t u32_fields, size_t n);

/* The first steps of a module's init or set, for an object that starts
 * with its settings struct (settings_size bytes) followed by float dt:
 * copies the settings at src (which may be obj's own) and dt into obj and
 * zeroes the rest of its first zero bytes (an init zeroes the whole
 * object, a set only the coefficients before the state). CTL_OK, or
 * CTL_E_SETTINGS when dt is outside [CTL_DT_MIN, CTL_DT_MAX] or NaN (then
 * obj is untouched). The settings are checked before. */
hal_status_t ctl_settings_load(void *obj, size_t zero, const void *src, size_t settings_size, float dt);

#ifdef __cplusplus
}
#endif
#endif
