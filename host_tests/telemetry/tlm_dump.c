/* SPDX-License-Identifier: Apache-2.0 */
/* tlm_dump — prints the C telemetry table of upright_telemetry as JSON, and
 * one test frame per message packed by the C code (every signal set to a
 * pseudo-random value inside its range), for check_dbc.py to compare with
 * tools/upright.dbc decoded by canmatrix. */
#include <stdio.h>
#include <string.h>
#include "tlm.h"
#include "fw_params.h"
#include "ctl_supervisor.h"

static uint32_t rng = 12345u;
static uint32_t next(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

int main(void)
{
    size_t nm;
    const tlm_msg_desc_t *m = tlm_msgs(&nm);
    printf("{\n \"base_id\": %u,\n \"block\": %u,\n \"messages\": [\n", TLM_BASE_ID_DEFAULT, TLM_ID_BLOCK);
    for (size_t i = 0; i < nm; i++) {
        printf("  {\"name\": \"%s\", \"id\": %u, \"offset\": %u, \"dlc\": %u, \"dir\": %u, \"send_type\": %u,"
               " \"default_on\": %u, \"cycle_ms\": %u, \"counter\": \"%s\",\n   \"signals\": [\n",
               m[i].name, TLM_BASE_ID_DEFAULT + m[i].offset, m[i].offset, m[i].dlc, m[i].dir, m[i].send_type,
               m[i].default_on, m[i].cycle_ms, tlm_msg_sig(&m[i], m[i].counter_sig)->name);
        uint8_t data[8] = {0};
        double val[64];
        for (size_t k = 0; k < m[i].n_sigs; k++) {
            const tlm_sig_desc_t *s = tlm_msg_sig(&m[i], k);
            printf("    {\"name\": \"%s\", \"start\": %u, \"len\": %u, \"little_endian\": 1, \"signed\": %u,"
                   " \"float\": %u, \"factor\": %.9g, \"offset\": %.9g, \"min\": %.9g, \"max\": %.9g, \"unit\": "
                   "\"%s\"}%s\n",
                   s->name, s->start, s->len, s->is_signed, s->is_float, (double)s->factor, (double)s->offset,
                   (double)s->min, (double)s->max, s->unit, k + 1 < m[i].n_sigs ? "," : "");
            /* test value: random fraction of the range */
            float frac = (float)(next() % 10001u) / 10000.0f;
            float v = s->is_float ? ((float)(next() % 20001u) - 10000.0f) * 0.125f : s->min + (s->max - s->min) * frac;
            (void)tlm_sig_put(s, v, data);
        }
        for (size_t k = 0; k < m[i].n_sigs; k++) {
            const tlm_sig_desc_t *s = tlm_msg_sig(&m[i], k);
            val[k] = s->is_float ? (double)tlm_sig_get(s, data)
                                 : (double)tlm_sig_get_int(s, data) * (double)s->factor + (double)s->offset;
        }
        printf("   ],\n   \"test_frame\": \"");
        for (size_t b = 0; b < m[i].dlc; b++) printf("%02X", data[b]);
        printf("\",\n   \"test_values\": [");
        for (size_t k = 0; k < m[i].n_sigs; k++) printf("%.12g%s", val[k], k + 1 < m[i].n_sigs ? ", " : "");
        printf("]}%s\n", i + 1 < nm ? "," : "");
    }
    printf(" ],\n \"value_tables\": {\n");
    /* supervisor codes: from the control module itself */
    printf("  \"UPR_Supervisor.SupState\": {");
    for (unsigned c = 0; c < 256u && ctl_sup_state_name(c)[0] != '?'; c++)
        printf("%s\"%u\": \"%s\"", c ? ", " : "", c, ctl_sup_state_name(c));
    printf("},\n  \"UPR_Supervisor.StopReason\": {");
    for (unsigned c = 0; c < (unsigned)CTL_STOP_NUM_REASONS; c++)
        printf("%s\"%u\": \"%s\"", c ? ", " : "", c, ctl_sup_reason_name(c));
    /* telemetry codes (tlm.h) */
    printf("},\n  \"UPR_CmdArm.ArmAction\": {\"%u\": \"ArmRequest\", \"%u\": \"Disarm\", \"%u\": \"ClearFault\"},\n",
           TLM_ARM_REQUEST, TLM_ARM_DISARM, TLM_ARM_CLEAR);
    printf("  \"UPR_ParamReq.ParamOp\": {\"%u\": \"Get\", \"%u\": \"Set\", \"%u\": \"Store\"},\n", TLM_PARAM_OP_GET,
           TLM_PARAM_OP_SET, TLM_PARAM_OP_STORE);
    printf("  \"UPR_ParamResp.ParamOp\": {\"%u\": \"Get\", \"%u\": \"Set\", \"%u\": \"Store\"},\n", TLM_PARAM_OP_GET,
           TLM_PARAM_OP_SET, TLM_PARAM_OP_STORE);
    /* parameter answers: the firmware's statuses and joint constraints (fw_params.h) */
    printf("  \"UPR_ParamResp.ParamStatus\": {");
    for (unsigned c = 0, first = 1; c < 256u; c++) {
        const char *name = fw_param_status_name(c);
        if (!name) continue;
        printf("%s\"%u\": \"%s\"", first ? "" : ", ", c, name);
        first = 0;
    }
    printf("},\n");
    printf("  \"UPR_Error.ErrReason\": {\"%u\": \"WrongLength\", \"%u\": \"OutOfRange\", \"%u\": \"UnknownParam\","
           " \"%u\": \"Malformed\", \"%u\": \"UnknownId\", \"%u\": \"ParamFailed\", \"%u\": \"BadKey\","
           " \"%u\": \"Replay\", \"%u\": \"Refused\"}\n",
           TLM_ERR_WRONG_LENGTH, TLM_ERR_OUT_OF_RANGE, TLM_ERR_UNKNOWN_PARAM, TLM_ERR_MALFORMED, TLM_ERR_UNKNOWN_ID,
           TLM_ERR_PARAM_FAILED, TLM_ERR_BAD_KEY, TLM_ERR_REPLAY, TLM_ERR_REFUSED);
    printf(" }\n}\n");
    return 0;
}
