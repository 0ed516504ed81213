/*
 * paramload.c — parameter file binding for the host tools (paramload.h).
 */
#include "paramload.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "fw_paramfile.h"
#include "fw_params.h"
#include "replay_config.h"

/* The accepted ranges of the float settings, from fusion.h's one list. */
typedef struct frange {
    const char *name;
    float lo, hi;
} frange_t;

#define FR_(name, def, lo, hi) {#name, lo, hi},
static const frange_t k_franges[] = {FUSION_SETTINGS_FLOATS(FR_, FR_)};
#define N_FRANGES (sizeof k_franges / sizeof k_franges[0])

typedef struct bindctx {
    paramload_t *pl;
    fusion_settings_t fusion;
    fusion_cal_t cal;
    fw_config_t fw;
    fusion_settings_t *fusion_t; /* where fusion.* goes in the copies (NULL: refused) */
    unsigned set;
} bindctx_t;

static const char *module_of(const char *name, size_t *len)
{
    const char *dot = strchr(name, '.');
    *len = dot != NULL ? (size_t)(dot - name) : 0u;
    return dot != NULL ? dot + 1 : name;
}

static int refuse(const bindctx_t *b, const char *module, char *why, size_t n)
{
    snprintf(why, n, "%s.* parameters: %s", module,
             b->pl->refuse_why != NULL ? b->pl->refuse_why : "not accepted here");
    return FW_PARAMFILE_E_UNKNOWN;
}

static int bind_fusion(bindctx_t *b, const fw_paramfile_entry_t *e, const char *field, char *why, size_t n)
{
    const char *unit = replay_config_param_unit(field);
    if (unit == NULL) {
        snprintf(why, n, "unknown parameter (fusion.* names are the fusion_settings_t fields of fusion.h, "
                         "arrays per axis as _x/_y/_z)");
        return FW_PARAMFILE_E_UNKNOWN;
    }
    if (b->pl->fw != NULL && b->fusion_t == &b->fw.fusion && strcmp(field, "rate_hz") == 0) {
        snprintf(why, n, "the firmware sets the fusion's rate from sys.rate_hz: set that instead");
        return FW_PARAMFILE_E_BIND;
    }
    int rc = fw_paramfile_check_unit(e, unit, why, n);
    if (rc != 0) {
        return rc;
    }
    fusion_settings_t t = *b->fusion_t;
    if (replay_config_set_param(&t, field, e->value) != 0) {
        snprintf(why, n, "%s", strcmp(field, "kf_decimation") == 0 ? "must be an integer 1..16" : "must be 0 or 1");
        return FW_PARAMFILE_E_RANGE;
    }
    if (fusion_settings_check(&t) != FUSION_OK) {
        for (size_t i = 0; i < N_FRANGES; i++) {
            size_t k = strlen(k_franges[i].name);
            if (strncmp(field, k_franges[i].name, k) == 0 && (field[k] == '\0' || field[k] == '_')) {
                snprintf(why, n, "%.7g is outside the accepted range %.7g .. %.7g", (double)e->value,
                         (double)k_franges[i].lo, (double)k_franges[i].hi);
                return FW_PARAMFILE_E_RANGE;
            }
        }
        snprintf(why, n, "%.7g is outside the accepted range (fusion.h)", (double)e->value);
        return FW_PARAMFILE_E_RANGE;
    }
    *b->fusion_t = t;
    b->set |= PARAMLOAD_SET_FUSION | (strcmp(field, "rate_hz") == 0 ? PARAMLOAD_SET_RATE : 0u);
    return 0;
}

static int bind_cal(bindctx_t *b, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    const fusion_cal_param_t *p = fusion_cal_param_find(e->name);
    if (p == NULL) {
        snprintf(why, n, "unknown parameter (cal.gyr_bias_*, cal.acc_offset_*, cal.acc_m_00..22, "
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

static const fw_param_info_t *fw_find(const char *name)
{
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        if (strcmp(p->name, name) == 0) {
            return p;
        }
    }
    return NULL;
}

static int bind_fw(bindctx_t *b, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    const fw_param_info_t *p = fw_find(e->name);
    if (p == NULL) {
        snprintf(why, n, "unknown parameter (sys.*, ctl.*, sup.* are the rows of firmware/app/fw_params.c)");
        return FW_PARAMFILE_E_UNKNOWN;
    }
    int rc = fw_paramfile_check_unit(e, p->unit, why, n);
    if (rc != 0) {
        return rc;
    }
    if (!(e->value >= p->min && e->value <= p->max)) {
        snprintf(why, n, "%.7g is outside the accepted range %.7g .. %.7g", (double)e->value, (double)p->min,
                 (double)p->max);
        return FW_PARAMFILE_E_RANGE;
    }
    unsigned char *base = (unsigned char *)&b->fw + p->offset;
    if (p->type == FW_PARAM_U32) {
        uint32_t u = (uint32_t)e->value;
        if ((float)u != e->value) {
            snprintf(why, n, "must be an integer");
            return FW_PARAMFILE_E_RANGE;
        }
        memcpy(base, &u, sizeof u);
    } else {
        memcpy(base, &e->value, sizeof e->value);
    }
    b->set |= PARAMLOAD_SET_FW;
    return 0;
}

static int bind(void *ctx, const fw_paramfile_entry_t *e, char *why, size_t n)
{
    bindctx_t *b = ctx;
    size_t mlen;
    const char *field = module_of(e->name, &mlen);
    char module[FW_PARAMFILE_NAME_MAX];
    memcpy(module, e->name, mlen);
    module[mlen] = '\0';
    if (strcmp(module, "fusion") == 0) {
        return b->fusion_t != NULL ? bind_fusion(b, e, field, why, n) : refuse(b, module, why, n);
    }
    if (strcmp(module, "cal") == 0) {
        return b->pl->cal != NULL ? bind_cal(b, e, why, n) : refuse(b, module, why, n);
    }
    if (strcmp(module, "sys") == 0 || strcmp(module, "ctl") == 0 || strcmp(module, "sup") == 0) {
        return b->pl->fw != NULL ? bind_fw(b, e, why, n) : refuse(b, module, why, n);
    }
    snprintf(why, n, "unknown module '%s' (known: fusion, cal, sys, ctl, sup)", module);
    return FW_PARAMFILE_E_UNKNOWN;
}

int paramload_text(paramload_t *pl, const char *name, const char *text, size_t len, char *err,
                   size_t err_len)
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
            b.fusion_t = &b.fw.fusion;
        } else {
            b.fusion = *pl->fusion;
            b.fusion_t = &b.fusion;
        }
    }
    if (fw_paramfile_parse(&pf, name, text, len, bind, &b) != FW_PARAMFILE_OK) {
        snprintf(err, err_len, "%s", pf.err);
        return -1;
    }
    if (pl->fw != NULL) {
        *pl->fw = b.fw;
    }
    if (pl->cal != NULL) {
        *pl->cal = b.cal;
    }
    if (b.fusion_t == &b.fusion) {
        *pl->fusion = b.fusion;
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
    size_t mlen;
    const char *field = module_of(name, &mlen);
    if (mlen == 6 && strncmp(name, "fusion", 6) == 0) {
        return replay_config_param_unit(field);
    }
    if (mlen == 3 && strncmp(name, "cal", 3) == 0) {
        const fusion_cal_param_t *p = fusion_cal_param_find(name);
        return p != NULL ? p->unit : NULL;
    }
    const fw_param_info_t *p = fw_find(name);
    return p != NULL ? p->unit : NULL;
}
