/* SPDX-License-Identifier: Apache-2.0 */
/*
 * tlm_fw_app.h — binds the telemetry's command callbacks (tlm_ops_t, tlm.h)
 * to the firmware step (fw_app.h): the glue a target's main uses.
 * Header-only so that tlm.c depends on the step's snapshot only
 * (fw_snapshot.h), not on the step's library.
 */
#ifndef UPRIGHT_TLM_FW_APP_H
#define UPRIGHT_TLM_FW_APP_H

#include "fw_app.h"
#include "tlm.h"

#ifdef __cplusplus
extern "C" {
#endif

static inline int tlm_fw_cmd_(void *ctx, fw_command_t c)
{
    return fw_app_command((fw_app_t *)ctx, c);
}
static inline int tlm_fw_pset_(void *ctx, uint16_t id, float v)
{
    return fw_param_set((fw_app_t *)ctx, id, v);
}
static inline hal_status_t tlm_fw_pget_(void *ctx, uint16_t id, float *v)
{
    return fw_param_get((const fw_app_t *)ctx, id, v);
}
static inline void tlm_fw_drive_(void *ctx, float lean, float yaw)
{
    fw_app_set_drive((fw_app_t *)ctx, lean, yaw);
}
static inline hal_status_t tlm_fw_store_(void *ctx, uint32_t *seq)
{
    hal_status_t r = fw_store_save((fw_app_t *)ctx);
    *seq = ((fw_app_t *)ctx)->store.seq;
    return r;
}
static inline void tlm_ops_for_fw_app(tlm_ops_t *o, fw_app_t *app)
{
    o->command = tlm_fw_cmd_;
    o->param_set = tlm_fw_pset_;
    o->param_get = tlm_fw_pget_;
    o->setpoint = tlm_fw_drive_;
    o->param_store = tlm_fw_store_;
    o->ctx = app;
}

#ifdef __cplusplus
}
#endif
#endif
