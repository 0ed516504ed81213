/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upright-params — the firmware's parameter table (firmware/app/fw_params.h)
 * as text: the README's parameter reference (Markdown, the default), one
 * line per parameter (--tsv: id, name, unit, default, min, max, class), or
 * the DBC's value table of UPR_ParamResp.ParamStatus (--dbc-values: the
 * VAL_ line of tools/upright.dbc, which telemetry_dbc_match checks).
 *
 * Everything comes from the table, which is generated from the modules'
 * settings lists, and from fw_config_default (the firmware's defaults).
 * The vector and matrix rows of one setting (_x/_y/_z, _00.._22) print as
 * one line. Exit status: 0, 2 on a usage error.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_app.h"
#include "fw_params.h"

/* the shortest decimal that reads back as the same float */
static void print_value(const fw_param_info_t *p, float v)
{
    if (p->type != FW_PARAM_F32) {
        printf("%.0f", (double)v);
        return;
    }
    if (v == (float)(long)v && v > -1e7f && v < 1e7f) {
        printf("%.0f", (double)v); /* a whole number as one */
        return;
    }
    char buf[32];
    for (int digits = 1; digits <= 9; digits++) {
        snprintf(buf, sizeof buf, "%.*g", digits, (double)v);
        if (strtof(buf, NULL) == v) break;
    }
    printf("%s", buf);
}

/* text in a Markdown table cell: | * _ would end the cell or format it */
static void print_cell(const char *s)
{
    for (; *s; s++) {
        if (*s == '|' || *s == '*' || *s == '_') putchar('\\');
        putchar(*s);
    }
}

/* The stem of a row's name: "cal.acc_m" of "cal.acc_m_01", the whole
 * name for a scalar; its length. */
static size_t stem_len(const char *name)
{
    size_t n = strlen(name);
    if (n > 2 && name[n - 2] == '_' && strchr("xyz", name[n - 1]) != NULL) return n - 2u;
    if (n > 3 && name[n - 3] == '_' && strchr("012", name[n - 2]) != NULL && strchr("012", name[n - 1]) != NULL)
        return n - 3u;
    return n;
}

/* Rows of one line of a settings list: a vector (_x, _y, _z), a matrix
 * (_00 .. _22) or a part of one (fusion_cal.h's M33_DIAG / M33_OFF): the
 * rows that follow with the same stem, range, class and description. */
static size_t group_len(size_t i)
{
    const fw_param_info_t *p = fw_param_at(i);
    size_t n = stem_len(p->name), len = 1;
    if (n == strlen(p->name)) return 1u;
    for (const fw_param_info_t *q; (q = fw_param_at(i + len)) != NULL; len++) {
        if (stem_len(q->name) != n || strncmp(q->name, p->name, n) != 0 || q->min != p->min || q->max != p->max ||
            q->cls != p->cls || strcmp(q->desc, p->desc) != 0)
            break;
    }
    return len;
}

/* The id and name cells of rows i .. i+len-1: "301–303 | `fusion.drift_c1_x/y/z`" for consecutive ids
 * and a whole vector or matrix, else the ids and suffixes listed ("406, 410, 414 | `cal.acc_m_00/11/22`";
 * "407–409, 411–413 | `cal.acc_m_01/02/10/12/20/21`"). */
static void print_ids_names(size_t i, size_t len)
{
    const fw_param_info_t *p = fw_param_at(i), *last = fw_param_at(i + len - 1u);
    size_t n = stem_len(p->name);
    if (len == 1u) {
        printf("| %u | `%s` |", p->id, p->name);
        return;
    }
    int whole = (len == 3u || len == 9u) && last->id == p->id + len - 1u;
    if (whole) {
        printf("| %u–%u | `%.*s%s` |", p->id, last->id, (int)(n + 1u), p->name, len == 3u ? "x/y/z" : "00.._22");
        return;
    }
    printf("| "); /* runs of consecutive ids as a–b */
    for (size_t k = 0; k < len;) {
        size_t e = k;
        while (e + 1u < len && fw_param_at(i + e + 1u)->id == fw_param_at(i + e)->id + 1u) e++;
        printf("%s%u", k ? ", " : "", fw_param_at(i + k)->id);
        if (e > k) printf("–%u", fw_param_at(i + e)->id);
        k = e + 1u;
    }
    printf(" | `%.*s", (int)(n + 1u), p->name);
    for (size_t k = 0; k < len; k++) printf("%s%s", k ? "/" : "", fw_param_at(i + k)->name + n + 1u);
    printf("` |");
}

static void markdown(const fw_config_t *d)
{
    printf("| id | name | unit | default | range | class | what it is |\n");
    printf("|---:|---|---|---:|---|---|---|\n");
    for (size_t i = 0; i < fw_param_count();) {
        const fw_param_info_t *p = fw_param_at(i);
        size_t len = group_len(i);
        print_ids_names(i, len);
        printf(" ");
        print_cell(p->unit[0] ? p->unit : "–");
        printf(" | ");
        int same = 1; /* equal elements: one value (not for a whole matrix, which prints as rows) */
        for (size_t j = 1; j < len; j++) {
            same &= fw_config_param_get(d, fw_param_at(i + j)) == fw_config_param_get(d, p);
        }
        for (size_t k = 0; k < len; k++) {
            const fw_param_info_t *q = fw_param_at(i + k);
            if (k) printf(len == 9u && k % 3u == 0u ? "; " : " ");
            print_value(q, fw_config_param_get(d, q));
            if (len != 9u && same) break;
        }
        printf(" | ");
        print_value(p, p->min);
        printf(" .. ");
        print_value(p, p->max);
        printf(" | %s | ", fw_param_class_name(p->cls));
        print_cell(p->desc);
        printf(" |\n");
        i += len;
    }
    printf(
        "\nJoint constraints (checked at start-up and on every change; a failure answers ParamStatus 16 + code):\n\n");
    printf("| status | constraint | why |\n|---:|---|---|\n");
    for (size_t k = 0; k < fw_param_constraint_count(); k++) {
        const fw_param_constraint_t *c = fw_param_constraint_at(k);
        printf("| %u | `%s` | ", c->status, c->name);
        print_cell(c->why);
        printf(" |\n");
    }
    printf("\nOther ParamStatus values:");
    for (unsigned s = 0; s < FW_PARAM_E_JOINT; s++) {
        const char *n = fw_param_status_name(s);
        if (n) printf("%s %u %s", s ? "," : "", s, n);
    }
    printf(".\n");
}

static void tsv(const fw_config_t *d)
{
    printf("id\tname\tunit\tdefault\tmin\tmax\tclass\n");
    for (size_t i = 0; i < fw_param_count(); i++) {
        const fw_param_info_t *p = fw_param_at(i);
        printf("%u\t%s\t%s\t", p->id, p->name, p->unit);
        print_value(p, fw_config_param_get(d, p));
        printf("\t");
        print_value(p, p->min);
        printf("\t");
        print_value(p, p->max);
        printf("\t%s\n", fw_param_class_name(p->cls));
    }
}

static void dbc_values(void)
{
    printf("VAL_ 265 ParamStatus");
    for (unsigned c = 0; c < 256u; c++) {
        const char *n = fw_param_status_name(c);
        if (n) printf(" %u \"%s\"", c, n);
    }
    printf(" ;\n");
}

int main(int argc, char **argv)
{
    fw_config_t d;
    fw_config_default(&d);
    if (argc == 1 || (argc == 2 && strcmp(argv[1], "--markdown") == 0)) {
        markdown(&d);
    } else if (argc == 2 && strcmp(argv[1], "--tsv") == 0) {
        tsv(&d);
    } else if (argc == 2 && strcmp(argv[1], "--dbc-values") == 0) {
        dbc_values();
    } else {
        fprintf(stderr, "usage: upright-params [--markdown | --tsv | --dbc-values]\n");
        return 2;
    }
    return ferror(stdout) ? 1 : 0;
}
