/* SPDX-License-Identifier: Apache-2.0 */
/*
 * upload.h — upright-canmon --upload: a parameter file sent to the vehicle
 * over the CAN parameter protocol (tools/upright.dbc, UPR_ParamReq/Resp),
 * then stored in its parameter store.
 *
 * The file (fw_paramfile.h) is read and checked first, as upright-store
 * does (names of the parameter table only, unit, range, whole numbers, the
 * set against the defaults with fw_config_check): nothing is sent from a
 * bad file. Then, in file order, one ParamReq Set per parameter, and its
 * ParamResp must come within UPLOAD_TIMEOUT_MS with status ok and the value
 * sent (the value in force). A parameter refused by a joint constraint
 * (ParamStatus 16 + k: e.g. a calibration matrix's determinant, out of range
 * until its other elements are set) is sent again after the others, pass
 * after pass while a pass sets one. Any other refusal, a joint refusal that
 * no order resolves, or a missing answer stops the upload before the store
 * command, with the vehicle's reason (the DBC's ParamStatus label): the vehicle keeps running with what was
 * already set, and the store is unchanged (a restart drops it). Last, the
 * store command (ParamOp 3, key TLM_STORE_KEY), whose answer must come
 * within UPLOAD_STORE_TIMEOUT_MS (a flash sector erase takes 1-2 s) with
 * status ok; it carries the stored copy's sequence number.
 * Every request has its own rolling counter value. Frames other than the
 * answers are ignored. Exit codes as upright-canmon: 0 done, 1 refused /
 * no answer / I/O, 2 bad file.
 */
#ifndef UPRIGHT_CANMON_UPLOAD_H
#define UPRIGHT_CANMON_UPLOAD_H

#include <stdint.h>
#include <stdio.h>

#include "hal_can.h"

#define UPLOAD_TIMEOUT_MS       500
#define UPLOAD_STORE_TIMEOUT_MS 8000

typedef struct canmon_link {
    int (*send)(void *ctx, const hal_can_frame_t *f);           /* 0 sent, -1 error */
    int (*recv)(void *ctx, hal_can_frame_t *f, int timeout_ms); /* 1 a frame, 0 none in time, -1 error */
    uint32_t (*now_ms)(void *ctx);                              /* the link's clock (timeouts) */
    void *ctx;
} canmon_link_t;

/* Uploads PATH through link to the vehicle at telemetry base id base,
 * then stores it (store = 0: set only). Progress on out. */
int canmon_upload(const canmon_link_t *link, uint32_t base, const char *path, int store, FILE *out);

/* The same on a bound SocketCAN raw socket. */
int canmon_upload_fd(int fd, uint32_t base, const char *path, int store, FILE *out);

#endif
