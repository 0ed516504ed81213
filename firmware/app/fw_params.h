/*
 * fw_params.h — the table of tunable parameters of the firmware.
 *
 * One row per tunable: numeric id (stable: the CAN parameter protocol and
 * the parameter block use it), name, SI unit, allowed range and where it
 * lives in fw_config_t. fw_param_set()/fw_param_get() (declared in fw_app.h)
 * go through this table: an unknown id gives HAL_E_PARAM, a value outside
 * [min, max] or not finite gives HAL_E_RANGE, a value the module rejects in
 * combination with the others gives HAL_E_RANGE (nothing changes), and a
 * non-live parameter set while the vehicle is ARMING/BALANCING gives
 * HAL_E_AGAIN. Values are float on the wire; integer parameters are rounded.
 *
 * Id ranges: 1..99 system, 100..199 balance control, 200..299 supervisor.
 */
#ifndef UPRIGHT_FW_PARAMS_H
#define UPRIGHT_FW_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum fw_param_type {
    FW_PARAM_F32 = 0,
    FW_PARAM_U32 = 1
} fw_param_type_t;

typedef struct fw_param_info {
    uint16_t id;
    const char *name;  /* e.g. "ctl.kp" */
    const char *unit;  /* SI unit, "" when dimensionless */
    float min, max;
    uint16_t offset;   /* byte offset of the value in fw_config_t */
    uint8_t type;      /* fw_param_type_t */
    uint8_t live;      /* 1: may change at any time; 0: only when not ARMING/BALANCING */
} fw_param_info_t;

size_t fw_param_count(void);
/* Row i (0..count-1), NULL beyond. */
const fw_param_info_t *fw_param_at(size_t i);
/* Row for an id, NULL when unknown. */
const fw_param_info_t *fw_param_find(uint16_t id);

#ifdef __cplusplus
}
#endif
#endif
