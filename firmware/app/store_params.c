/* SPDX-License-Identifier: Apache-2.0 */
/* store_params.c — a parameter file bound to fw_config_t. See store_params.h. */
#define _POSIX_C_SOURCE 200809L

#include "store_params.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fw_params.h"

typedef struct {
    store_params_t *sp;
    fw_config_t *c;
} bind_ctx_t;

const fw_param_info_t *store_params_find(const char *name)
{
    return fw_param_find_name(name);
}

static int bind(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t wl)
{
    bind_ctx_t *b = ctx;
    float v = e->value;
    const fw_param_info_t *p = store_params_find(e->name);
    if (!p) {
        snprintf(why, wl, "not in the vehicle's parameter table (upright-params lists it)");
        return FW_PARAMFILE_E_UNKNOWN;
    }
    int r = fw_paramfile_check_unit(e, p->unit, why, wl);
    if (r != 0) {
        return r;
    }
    if (!(v >= p->min && v <= p->max)) {
        snprintf(why, wl, "%g outside %g..%g%s%s", (double)v, (double)p->min, (double)p->max, *p->unit ? " " : "",
                 p->unit);
        return FW_PARAMFILE_E_RANGE;
    }
    if (p->type != FW_PARAM_F32 && v != floorf(v)) {
        snprintf(why, wl, "%g is not a whole number", (double)v);
        return FW_PARAMFILE_E_RANGE;
    }
    if (fw_config_param_set(b->c, p, v) != FW_PARAM_OK) {
        snprintf(why, wl, "%g refused", (double)v);
        return FW_PARAMFILE_E_RANGE;
    }
    store_params_t *sp = b->sp;
    sp->id[sp->n_table] = p->id;
    sp->value[sp->n_table] = v;
    sp->line[sp->n_table] = e->line;
    sp->n_table++;
    return 0;
}

static char s_text[STORE_PARAMS_MAX_BYTES + 1];
static fw_paramfile_t s_pf;

int store_params_file(store_params_t *sp, const char *path, fw_config_t *c, char *err, size_t err_len)
{
    sp->n = sp->n_table = 0;
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, err_len, "%s: %s", path, strerror(errno));
        return -1;
    }
    size_t len = fread(s_text, 1, sizeof s_text, f);
    int rerr = ferror(f);
    (void)fclose(f); /* read only: nothing to lose */
    if (rerr) {
        snprintf(err, err_len, "%s: read error", path);
        return -1;
    }
    if (len > STORE_PARAMS_MAX_BYTES) {
        snprintf(err, err_len, "%s: longer than %d bytes: not a parameter file", path, STORE_PARAMS_MAX_BYTES);
        return -1;
    }
    return store_params_text(sp, path, s_text, len, c, err, err_len);
}

int store_params_text(store_params_t *sp, const char *name, const char *text, size_t len, fw_config_t *c, char *err,
                      size_t err_len)
{
    const char *path = name;
    sp->n = sp->n_table = 0;
    static fw_config_t scratch;
    scratch = *c;
    bind_ctx_t b = {sp, &scratch};
    if (fw_paramfile_parse(&s_pf, path, text, len, bind, &b) != FW_PARAMFILE_OK) {
        snprintf(err, err_len, "%s", s_pf.err);
        sp->n = sp->n_table = 0;
        return -1;
    }
    scratch.fusion.rate_hz = scratch.rate_hz;
    int chk = fw_config_check(&scratch);
    if (chk != FW_PARAM_OK) {
        const char *why = fw_param_status_name((unsigned)chk);
        snprintf(err, err_len, "%s: the parameters are refused together (%s)", path, why ? why : "?");
        sp->n = sp->n_table = 0;
        return -1;
    }
    sp->n = s_pf.entries;
    *c = scratch;
    return 0;
}
