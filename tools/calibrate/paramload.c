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
    fw_config_t fw;          /* the copy sys./ctl./sup. (and fusion.* with a fw target) bind into */
    fw_config_t fusion_only; /* fusion.* without a fw target: its .fusion is the copy */
    fusion_cal_t cal;
    fw_config_t *fusion_cfg; /* the fw_config_t whose .fusion takes fusion.* (NULL: refused) */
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

static int bind_cal(bindctx_t *b, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    const fusion_cal_param_t *p = fusion_cal_param_find(e->name);
    if (p == NULL) {
        snprintf(why, n,
                 "unknown parameter (cal.gyr_bias_*, cal.acc_offset_*, cal.acc_m_00..22, "
                 "cal.mag_hard_*, cal.mag_soft_00..22)");
        return FW_PARAMFILE_E_UNKNOWN;
    }
    int rc = fw_paramfile_check_unit(e, p->unit, why, n);
    if (rc != 0) {
        return rc;
    }
    if (!(e->value >= p->lo && e->value <= p->hi)) {
        snprintf(why, n, "%.7g is outside the accepted range %.7g .. %.7g", (double)e->value, (double)p->lo,
                 (double)p->hi);
        return FW_PARAMFILE_E_RANGE;
    }
    *fusion_cal_field(&b->cal, p) = e->value;
    b->set |= PARAMLOAD_SET_CAL;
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
    if (strcmp(module, "cal") == 0) {
        return b->pl->cal != NULL ? bind_cal(b, e, why, n) : refuse(b, module, why, n);
    }
    int is_fusion = strcmp(module, "fusion") == 0;
    if (!is_fusion && strcmp(module, "sys") != 0 && strcmp(module, "ctl") != 0 && strcmp(module, "sup") != 0) {
        snprintf(why, n, "unknown module '%s' (known: fusion, cal, sys, ctl, sup)", module);
        return FW_PARAMFILE_E_UNKNOWN;
    }
    if (is_fusion ? b->fusion_cfg == NULL : b->pl->fw == NULL) {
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
    int rc = bind_row(is_fusion ? b->fusion_cfg : &b->fw, p, e, why, n);
    if (rc == 0) {
        b->set |= is_fusion ? PARAMLOAD_SET_FUSION : PARAMLOAD_SET_FW;
    }
    return rc;
}

int paramload_text(paramload_t *pl, const char *name, const char *text, size_t len, char *err, size_t err_len)
{
    static bindctx_t b; /* fw_config_t is large: not on the stack */
    static fw_paramfile_t pf;
    memset(&b, 0, sizeof b);
    b.pl = pl;
    if (pl->fw != NULL) {
        b.fw = *pl->fw;
    }
    if (pl->cal != NULL) {
        b.cal = *pl->cal;
    }
    if (pl->fusion != NULL) {
        if (pl->fw != NULL && pl->fusion == &pl->fw->fusion) {
            b.fusion_cfg = &b.fw;
        } else {
            fw_config_default(&b.fusion_only);
            b.fusion_only.fusion = *pl->fusion;
            b.fusion_cfg = &b.fusion_only;
        }
    }
    if (fw_paramfile_parse(&pf, name, text, len, bind, &b) != FW_PARAMFILE_OK) {
        snprintf(err, err_len, "%s", pf.err);
        return -1;
    }
    /* the joint constraints of the whole result (one line cannot be blamed) */
    if (pl->fw != NULL) {
        int st = fw_config_check(&b.fw);
        if (st != FW_PARAM_OK) {
            const char *label = fw_param_status_name((unsigned)st);
            const char *why = "";
            for (size_t i = 0; i < fw_param_constraint_count(); i++) {
                if (fw_param_constraint_at(i)->status == st) {
                    why = fw_param_constraint_at(i)->why;
                }
            }
            snprintf(err, err_len, "%s: the configuration after this file fails %s%s%s", name,
                     label != NULL ? label : "its check", why[0] ? ": " : "", why);
            return -1;
        }
    }
    if (b.fusion_cfg == &b.fusion_only && fusion_settings_check(&b.fusion_only.fusion) != FUSION_OK) {
        snprintf(err, err_len,
                 "%s: the fusion settings after this file fail a joint constraint of fusion.h "
                 "(FUSION_CONSTRAINTS)",
                 name);
        return -1;
    }
    if (pl->cal != NULL && (b.set & PARAMLOAD_SET_CAL) && fusion_cal_check(&b.cal) != FUSION_OK) {
        snprintf(err, err_len,
                 "%s: the cal.* calibration after this file is outside fusion_cal.h's ranges "
                 "(a matrix determinant)",
                 name);
        return -1;
    }
    if (pl->fw != NULL) {
        *pl->fw = b.fw;
    }
    if (pl->cal != NULL) {
        *pl->cal = b.cal;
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
    if (name == NULL) {
        return NULL;
    }
    if (strncmp(name, "cal.", 4) == 0) {
        const fusion_cal_param_t *p = fusion_cal_param_find(name);
        return p != NULL ? p->unit : NULL;
    }
    const fw_param_info_t *p = fw_param_find_name(name);
    return p != NULL ? p->unit : NULL;
}
