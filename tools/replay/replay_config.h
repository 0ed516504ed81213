/* SPDX-License-Identifier: Apache-2.0 */
/*
 * replay_config.h — reads a fusion settings file for the host tools.
 *
 * Format: one "name = value" per line; '#' starts a comment; blank lines
 * ignored. Names are the field names of fusion_settings_t (fusion.h), values
 * in the units stated there. Array fields (drift_c1, drift_c2, drift_tau_s)
 * take three space-separated values "a b c" (one value = the same for all
 * three axes). use_mag and gyr_hold take 0 or 1, other uint8_t fields an
 * integer 0..255. Every value must be a finite number.
 * The file only changes the fields it names; fusion_init() later checks the
 * ranges. Errors: "FILE:LINE: what is wrong" (unknown name, bad value,
 * wrong number of values, missing '=').
 */
#ifndef UPRIGHT_REPLAY_CONFIG_H
#define UPRIGHT_REPLAY_CONFIG_H

#include <stddef.h>

#include "fusion.h"

#define REPLAY_CONFIG_SET_RATE 1u /* the file set rate_hz */

/* Applies PATH to *s. 0 on success (*set_mask gets REPLAY_CONFIG_SET_*),
 * -1 with a message in err. */
int replay_config_load(const char *path, fusion_settings_t *s, unsigned *set_mask, char *err, size_t err_len);

/* Writes every field as "name = value" lines (a template config; rate_hz
 * commented out so that a replay still derives the rate from the trace). */
void replay_config_print(const fusion_settings_t *s, void *fp /* FILE * */);

#endif
