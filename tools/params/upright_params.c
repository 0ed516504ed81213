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

/* rows of one setting: a vector (_x, _y, _z) or a matrix (_00 .. _22) */
static size_t group_len(size_t i)
{
    const fw_param_info_t *p = fw_param_at(i);
    size_t n = strlen(p->name);
    size_t len = n > 2 && strcmp(p->name + n - 2, "_x") == 0    ? 3u
                 : n > 3 && strcmp(p->name + n - 3, "_00") == 0 ? 9u
                                                                : 1u;
    for (size_t k = 1; k < len; k++) {
        const fw_param_info_t *q = fw_param_at(i + k);
        if (!q || q->id != p->id + k || strncmp(q->name, p->name, n - (len == 3u ? 2u : 3u)) != 0) {
            return 1u;
        }
    }
    return len;
}

static void markdown(const fw_config_t *d)
{
    printf("| id | name | unit | default | range | class | what it is |\n");
    printf("|---:|---|---|---:|---|---|---|\n");
    for (size_t i = 0; i < fw_param_count();) {
        const fw_param_info_t *p = fw_param_at(i);
        size_t len = group_len(i);
        const fw_param_info_t *last = fw_param_at(i + len - 1u);
        if (len == 1u) {
            printf("| %u | `%s` |", p->id, p->name);
        } else {
            size_t n = strlen(p->name);
            printf("| %u–%u | `%.*s%s` |", p->id, last->id, (int)(n - (len == 3u ? 1u : 2u)), p->name,
                   len == 3u ? "x/y/z" : "00.._22");
        }
        printf(" ");
        print_cell(p->unit[0] ? p->unit : "–");
        printf(" | ");
        for (size_t k = 0; k < len; k++) {
            const fw_param_info_t *q = fw_param_at(i + k);
            if (k) printf(len == 9u && k % 3u == 0u ? "; " : " ");
            print_value(q, fw_config_param_get(d, q));
            int same = 1; /* a vector with equal elements: one value */
            for (size_t j = 1; len == 3u && j < len; j++) {
                same &= fw_config_param_get(d, fw_param_at(i + j)) == fw_config_param_get(d, p);
            }
            if (len == 3u && same) break;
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
