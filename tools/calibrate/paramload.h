/* SPDX-License-Identifier: Apache-2.0 */
/*
 * paramload.h — the host and Linux side of the parameter file
 * (firmware/app/fw_paramfile.h): reads a file, parses it and binds
 *   fusion.* cal.* sys.* ctl.* sup.*  through the firmware's parameter
 *                               table (fw_params.h, generated from the
 *                               modules' settings lists): into a
 *                               fusion_settings_t, a fusion_cal_t and / or
 *                               a fw_config_t
 * each entry checked at its line: known name, the expected unit, the
 * accepted range, a whole number where the field is an integer. After the
 * whole file, the joint constraints (fw_config_check with a fw_config_t
 * target, else fusion_settings_check; the calibration's
 * FUSION_CAL_CONSTRAINTS); a failure there is "FILE: what" naming the
 * constraint. A target left NULL refuses its module with the reason in
 * refuse_why. fusion / cal may point into fw (&fw->fusion, &fw->cal).
 *
 * Nothing is lost on bad input: the entries bind into copies of the
 * targets, which are written back only when the whole file is good.
 *
 * Limits: PARAMLOAD_MAX_BYTES per file (read into a static buffer: not
 * reentrant). Errors: "FILE:LINE: what" (fw_paramfile.h), or "FILE: what"
 * for I/O and the whole-file checks.
 */
#ifndef UPRIGHT_PARAMLOAD_H
#define UPRIGHT_PARAMLOAD_H

#include <stddef.h>

#include "fusion.h"
#include "fusion_cal.h"
#include "fw_app.h"

#define PARAMLOAD_MAX_BYTES 65536

#define PARAMLOAD_SET_FUSION 1u /* at least one fusion.* entry */
#define PARAMLOAD_SET_CAL    2u /* at least one cal.* entry */
#define PARAMLOAD_SET_FW     4u /* at least one sys./ctl./sup. entry */

typedef struct paramload {
    fusion_settings_t *fusion; /* fusion.* (may be &fw->fusion) */
    fusion_cal_t *cal;         /* cal.* (may be &fw->cal) */
    fw_config_t *fw;           /* sys.* ctl.* sup.* */
    const char *refuse_why;    /* reason for a module without target, e.g. "not used by upright-sim" */
    unsigned set;              /* out: PARAMLOAD_SET_* of the last good file (ored over files) */
    unsigned n_entries;        /* out: entries of the last good file */
} paramload_t;

/* Loads PATH into the targets. 0, or -1 with the message in err. */
int paramload_file(paramload_t *pl, const char *path, char *err, size_t err_len);

/* The same for a text in memory, named NAME in messages. */
int paramload_text(paramload_t *pl, const char *name, const char *text, size_t len, char *err, size_t err_len);

/* The unit of a fusion.* / cal.* / sys.* ctl.* sup.* parameter name
 * ("" when dimensionless), NULL when unknown (for writers of files). */
const char *paramload_unit(const char *name);

#endif
