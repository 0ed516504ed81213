/* SPDX-License-Identifier: Apache-2.0 */
/*
 * store_params.h — a parameter file (fw_paramfile.h) bound to
 * the firmware configuration, for upright-store, upright-linux --params
 * and upright-canmon --upload.
 *
 * Names: every name of the parameter table (fw_params.h: sys., ctl., sup.,
 * fusion., cal., and whatever else the table holds) with its unit, range
 * and integer type; any other name is refused at its line (the store and
 * the CAN parameter protocol carry table ids only).
 * Each entry is checked at its line (unknown name, unit, range, whole
 * number), then the whole set by fw_config_check; every error is
 * "FILE:LINE: what" or "FILE: what". Nothing changes in *c on error.
 * Limits: STORE_PARAMS_MAX_BYTES per file (static buffer: not reentrant).
 */
#ifndef UPRIGHT_STORE_PARAMS_H
#define UPRIGHT_STORE_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#include "fw_app.h"
#include "fw_paramfile.h"
#include "fw_params.h"

#define STORE_PARAMS_MAX_BYTES 65536

typedef struct store_params {
    size_t n;                              /* out: entries bound */
    size_t n_table;                        /* out: of them, table parameters (id[], value[], line[]) */
    uint16_t id[FW_PARAMFILE_MAX_ENTRIES]; /* table ids in file order */
    float value[FW_PARAMFILE_MAX_ENTRIES];
    uint32_t line[FW_PARAMFILE_MAX_ENTRIES];
} store_params_t;

/* Binds PATH over *c (which holds the base, e.g. the defaults). 0, or -1
 * with the message in err. */
int store_params_file(store_params_t *sp, const char *path, fw_config_t *c, char *err, size_t err_len);

/* The same for a text in memory, named NAME in the messages. */
int store_params_text(store_params_t *sp, const char *name, const char *text, size_t len, fw_config_t *c, char *err,
                      size_t err_len);

/* The parameter table row of a name, NULL when it is not in the table. */
const fw_param_info_t *store_params_find(const char *name);

#endif
