/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_status.h — the one error convention of the firmware: fusion/,
 * control/, hal/ and firmware/.
 *
 * Every function that can fail returns hal_status_t: HAL_OK (0), or one
 * of the negative codes below; nothing else (no bare -1, no module's own
 * numbering). Callers test "!= HAL_OK". A module may give a code a local
 * name for its documentation, but the value is always one of these:
 *   FUSION_OK, CTL_OK, TLM_OK                      = HAL_OK
 *   FUSION_E_SETTINGS, CTL_E_SETTINGS, TLM_E_CONFIG = HAL_E_RANGE
 *   FUSION_E_CONSTRAINT, CTL_E_CONSTRAINT          = HAL_E_CONSTRAINT
 * Not errors, and so plain integers: boolean answers (1/0), counts, and
 * the CAN parameter protocol's answers (fw_param_status_t, fw_params.h:
 * ParamStatus on the wire, which fw_param_set returns for the frame).
 * This header includes nothing: every layer may include it (tools/layers).
 * No HAL call blocks without a bound: each takes or implies a timeout.
 */
#ifndef UPRIGHT_HAL_STATUS_H
#define UPRIGHT_HAL_STATUS_H

typedef enum hal_status {
    HAL_OK = 0,
    HAL_E_TIMEOUT = -1,    /* the bound ran out */
    HAL_E_NACK = -2,       /* bus device did not acknowledge */
    HAL_E_BUS = -3,        /* bus error, arbitration loss, bus-off */
    HAL_E_PARAM = -4,      /* bad argument */
    HAL_E_RANGE = -5,      /* value outside the interface's range */
    HAL_E_NODEV = -6,      /* device missing or wrong identity */
    HAL_E_AGAIN = -7,      /* nothing available now (non-blocking read) */
    HAL_E_IO = -8,         /* other I/O failure (OS error, file) */
    HAL_E_EOF = -9,        /* recorded source exhausted (replay, emulation) */
    HAL_E_CONSTRAINT = -10 /* each value in its range, together refused by a named joint constraint */
} hal_status_t;

#endif
