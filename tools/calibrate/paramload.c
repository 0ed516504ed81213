/* SPDX-License-Identifier: Apache-2.0 */
/*
 * paramload.c — parameter file binding for the host tools (paramload.h).
 */
#include "paramload.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "fw_paramfile.h"
#include "fw_params.h"

typedef struct bindctx {
    paramload_t *pl;
    fw_config_t fw;          /* the copy sys./ctl./sup. (and fusion.*, cal.* with a fw target) bind into */
    fw_config_t fusion_only; /* fusion.* without a fw target: its .fusion is the copy */
    fw_config_t cal_only;    /* cal.* without a fw target: its .cal is the copy */
    fw_config_t *fusion_cfg; /* the fw_config_t whose .fusion takes fusion.* (NULL: refused) */
    fw_config_t *cal_cfg;    /* the fw_config_t whose .cal takes cal.* (NULL: refused) */
    unsigned set;
} bindctx_t;

static int refuse(const bindctx_t *b, const char *module, char *why, size_t n)
{
    snprintf(why, n, "%s.* parameters: %s", module,
             b->pl->refuse_why != NULL ? b->pl->refuse_why : "not accepted here");
    return FW_PARAMFILE_E_UNKNOWN;
}

/* One row of the firmware's table (fw_params.h) into cfg: unit, range, integer. */
static int bind_row(fw_config_t *cfg, const fw_param_info_t *p, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    int rc = fw_paramfile_check_unit(e, p->unit, why, n);
    if (rc != 0) {
        return rc;
    }
    if (fw_config_param_set(cfg, p, e->value) != FW_PARAM_OK) {
        if (e->value >= p->min && e->value <= p->max) {
            snprintf(why, n, "must be a whole number (%.7g .. %.7g)", (double)p->min, (double)p->max);
        } else {
            snprintf(why, n, "%.7g is outside the accepted range %.7g .. %.7g", (double)e->value, (double)p->min,
                     (double)p->max);
        }
        return FW_PARAMFILE_E_RANGE;
    }
    return 0;
}

/* The module of a name ("cal" of "cal.acc_m_00"): where it binds and the
 * PARAMLOAD_SET_* bit; NULL cfg when this tool takes no such module. -1
 * for a module the firmware does not know. */
static int module_of(bindctx_t *b, const char *module, fw_config_t **cfg, unsigned *bit)
{
    if (strcmp(module, "fusion") == 0) {
        *cfg = b->fusion_cfg;
        *bit = PARAMLOAD_SET_FUSION;
    } else if (strcmp(module, "cal") == 0) {
        *cfg = b->cal_cfg;
        *bit = PARAMLOAD_SET_CAL;
    } else if (strcmp(module, "sys") == 0 || strcmp(module, "ctl") == 0 || strcmp(module, "sup") == 0) {
        *cfg = b->pl->fw != NULL ? &b->fw : NULL;
        *bit = PARAMLOAD_SET_FW;
    } else {
        return -1;
    }
    return 0;
}

static int bind(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    bindctx_t *b = ctx;
    const char *dot = strchr(e->name, '.');
    char module[FW_PARAMFILE_NAME_MAX];
    size_t mlen = dot != NULL ? (size_t)(dot - e->name) : 0u;
    memcpy(module, e->name, mlen);
    module[mlen] = '\0';
    fw_config_t *cfg = NULL;
    unsigned bit = 0;
    if (module_of(b, module, &cfg, &bit) != 0) {
        snprintf(why, n, "unknown module '%s' (known: fusion, cal, sys, ctl, sup)", module);
        return FW_PARAMFILE_E_UNKNOWN;
    }
    if (cfg == NULL) {
        return refuse(b, module, why, n);
    }
    const fw_param_info_t *p = fw_param_find_name(e->name);
    if (p == NULL) {
        if (strcmp(e->name, "fusion.rate_hz") == 0) {
            snprintf(why, n,
                     "not a parameter: the fusion runs at the firmware's sys.rate_hz (the replay: the "
                     "trace's rate or --rate)");
        } else {
            snprintf(why, n,
                     "unknown parameter (the names are the rows of the firmware's table: "
                     "upright-params lists them)");
        }
        return FW_PARAMFILE_E_UNKNOWN;
    }
    int rc = bind_row(cfg, p, e, why, n);
    if (rc == 0) {
        b->set |= bit;
    }
    return rc;
}

/* The reason of a joint constraint's status ("" when none). */
static const char *why_of(int st)
{
    for (size_t i = 0; i < fw_param_constraint_count(); i++) {
        if (fw_param_constraint_at(i)->status == st) {
            return fw_param_constraint_at(i)->why;
        }
    }
    return "";
}

/* Where fusion.* and cal.* bind: into the fw copy when the target is the
 * fw target's own, else into a default configuration holding the target. */
static void targets(bindctx_t *b, paramload_t *pl)
{
    if (pl->fw != NULL) {
        b->fw = *pl->fw;
    }
    if (pl->fusion != NULL) {
        if (pl->fw != NULL && pl->fusion == &pl->fw->fusion) {
            b->fusion_cfg = &b->fw;
        } else {
            fw_config_default(&b->fusion_only);
            b->fusion_only.fusion = *pl->fusion;
            b->fusion_cfg = &b->fusion_only;
        }
    }
    if (pl->cal != NULL) {
        if (pl->fw != NULL && pl->cal == &pl->fw->cal) {
            b->cal_cfg = &b->fw;
        } else {
            fw_config_default(&b->cal_only);
            b->cal_only.cal = *pl->cal;
            b->cal_cfg = &b->cal_only;
        }
    }
}

/* The joint constraints of the whole result (one line cannot be blamed):
 * 0, or -1 with the message. */
static int check_whole(const bindctx_t *b, const paramload_t *pl, const char *name, char *err, size_t err_len)
{
    if (pl->fw != NULL) {
        int st = fw_config_check(&b->fw);
        if (st != FW_PARAM_OK) {
            const char *label = fw_param_status_name((unsigned)st), *why = why_of(st);
            snprintf(err, err_len, "%s: the configuration after this file fails %s%s%s", name,
                     label != NULL ? label : "its check", why[0] ? ": " : "", why);
            return -1;
        }
    }
    if (b->fusion_cfg == &b->fusion_only && fusion_settings_check(&b->fusion_only.fusion) != FUSION_OK) {
        snprintf(err, err_len,
                 "%s: the fusion settings after this file fail a joint constraint of fusion.h "
                 "(FUSION_CONSTRAINTS)",
                 name);
        return -1;
    }
    if (b->cal_cfg == &b->cal_only && (b->set & PARAMLOAD_SET_CAL)) {
        int st = fw_config_check(&b->cal_only); /* the defaults hold: a failure is the calibration's */
        if (st != FW_PARAM_OK) {
            const char *label = fw_param_status_name((unsigned)st), *why = why_of(st);
            snprintf(err, err_len, "%s: the cal.* calibration after this file fails %s%s%s", name,
                     label != NULL ? label : "its check", why[0] ? ": " : "", why);
            return -1;
        }
    }
    return 0;
}

int paramload_text(paramload_t *pl, const char *name, const char *text, size_t len, char *err, size_t err_len)
{
    static bindctx_t b; /* fw_config_t is large: not on the stack */
    static fw_paramfile_t pf;
    memset(&b, 0, sizeof b);
    b.pl = pl;
    targets(&b, pl);
    if (fw_paramfile_parse(&pf, name, text, len, bind, &b) != FW_PARAMFILE_OK) {
        snprintf(err, err_len, "%s", pf.err);
        return -1;
    }
    if (check_whole(&b, pl, name, err, err_len) != 0) {
        return -1;
    }
    if (pl->fw != NULL) {
        *pl->fw = b.fw;
    }
    if (b.cal_cfg == &b.cal_only) {
        *pl->cal = b.cal_only.cal;
    }
    if (b.fusion_cfg == &b.fusion_only) {
        *pl->fusion = b.fusion_only.fusion;
    }
    pl->set |= b.set;
    pl->n_entries = pf.entries;
    return 0;
}

int paramload_file(paramload_t *pl, const char *path, char *err, size_t err_len)
{
    static char buf[PARAMLOAD_MAX_BYTES + 1];
    FILE *fp = fopen(path, "rb");
    if (fp == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    size_t n = fread(buf, 1, sizeof buf, fp);
    int bad = ferror(fp);
    fclose(fp);
    if (bad) {
        snprintf(err, err_len, "%s: read error", path);
        return -1;
    }
    if (n > PARAMLOAD_MAX_BYTES) {
        snprintf(err, err_len, "%s: larger than %d bytes: not a parameter file", path, PARAMLOAD_MAX_BYTES);
        return -1;
    }
    return paramload_text(pl, path, buf, n, err, err_len);
}

const char *paramload_unit(const char *name)
{
    const fw_param_info_t *p = fw_param_find_name(name);
    return p != NULL ? p->unit : NULL;
}
