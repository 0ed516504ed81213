/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_param.h — what the parameter fuzz targets (fuzz_param_store,
 * fuzz_paramfile) take as "a row reads back the value it was given".
 */
#ifndef UPRIGHT_FUZZ_PARAM_H
#define UPRIGHT_FUZZ_PARAM_H

#include <stdint.h>
#include <string.h>

#include "fw_params.h"

/* 1 when the value a parameter row reads back (fw_config_param_get) is the
 * one it was given as the raw bits `want`: a float row keeps the bits (so
 * -0 stays -0), an integer row the number (a -0 given is stored as the
 * whole number 0, which reads back as +0). */
static inline int fuzz_param_reads_back(const fw_param_info_t *p, float got, uint32_t want)
{
    float w;
    memcpy(&w, &want, sizeof w);
    if (p->type != FW_PARAM_F32) {
        return got == w;
    }
    uint32_t g;
    memcpy(&g, &got, sizeof g);
    return g == want;
}

#endif
