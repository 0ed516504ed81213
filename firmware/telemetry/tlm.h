/* SPDX-License-Identifier: Apache-2.0 */
/*
 * tlm.h — CAN telemetry and commands of the Upright firmware (module tlm_).
 *
 * What it does
 *   Implements the protocol defined in tools/upright.dbc (the single source
 *   of truth; host_tests/telemetry checks the table below against it with
 *   canmatrix, so a change to one without the other fails the tests):
 *   - a scheduler that decides, once per firmware step, which telemetry
 *     frames go out (cycle times from the DBC, staggered so no step sends
 *     more than a few frames), each with its own 4-bit rolling counter;
 *   - packing of those frames from fw_snapshot_t (and, optionally, the raw
 *     IMU sample: the raw-IMU frames are off by default, parameter
 *     TLM_PARAM_IMU_DECIM turns them on);
 *   - decoding of command frames (operator stop, arm/disarm/clear-fault
 *     request, drive set-points, parameter get/set) into calls of tlm_ops_t
 *     (bound to fw_app_command / fw_param_set / fw_param_get /
 *     fw_app_set_drive by tlm_ops_for_fw_app() in tlm_fw_app.h); every refused frame (wrong length, out of range,
 *     malformed, unknown id or parameter) is counted and answered with a
 *     UPR_Error frame;
 *   - the command-stream watchdog: when drive set-points stop arriving for
 *     cmd_timeout_ms, the set-points go to 0 and stay latched at 0 until the
 *     host sends a drive frame with both set-points 0; with
 *     cmd_loss_action = TLM_LOSS_STOP an operator stop is requested as well
 *     (only while the motors are enabled).
 *   Telemetry: supervisor (10 Hz + on change), attitude and control
 *   (100 Hz), fusion status, loop health (10 Hz), heartbeat and the CAN
 *   port's own health (1 Hz), raw IMU (off by default); answers to
 *   parameter requests and error frames on demand.
 *   CAN never arms anything by itself: an arm request is passed to the
 *   application as FW_CMD_ARM_REQUEST, and the supervisor decides; a
 *   command the application refuses (e.g. CLEAR while a cause is present)
 *   is answered with UPR_Error, ErrReason Refused, ErrDetail = its answer
 *   (the stop reason whose cause is present, 255 = not in this state).
 *
 * Command keys and counters
 *   UPR_CmdStop needs StopKey 0xA5 and nothing else: it is accepted at any
 *   time, at any length 1..8, whatever its counter (a repeated stop is
 *   still a stop), and no other frame, valid or garbage, changes that.
 *   Every state-changing command (UPR_CmdArm: arm, disarm, clear;
 *   UPR_CmdDrive; UPR_ParamReq, get and set) carries
 *   - a key byte (ArmKey, DriveKey, ParamKey) = CRC-8/SAE-J1850 (poly 0x1D,
 *     init 0xFF, xor 0xFF) over the 11-bit id (low byte, high byte) and
 *     the other payload bytes, in the style of the AUTOSAR E2E profile 1
 *     data-id CRC (tlm_cmd_key / tlm_cmd_seal compute it); a wrong key is
 *     refused (ErrReason BadKey) and changes nothing;
 *   - its 4-bit Counter, which must advance: with d = (Counter - last
 *     accepted) mod 16, d = 1..TLM_CMD_WINDOW (7) is accepted (up to 6
 *     lost frames), d = 0 (a repeat) and d = 8..15 (up to 8 behind) are
 *     refused (ErrReason Replay, ErrDetail = the last accepted counter).
 *     Each command has its own counter. A new command frame (offsets
 *     0x04..0x07) needs a key byte and its place in key_byte() (tlm.c);
 *     until then every frame of it is refused as BadKey.
 *   Re-synchronising: after a vehicle reset the first well-keyed frame of
 *   each command is accepted whatever its counter and sets the reference;
 *   after a host reset, a host whose frame is refused as Replay continues
 *   from ErrDetail + 1.
 *   What this is: a guard against accidental and naive injection (a frame
 *   built by hand or by a tool that does not know the scheme, a frame sent
 *   to the wrong vehicle's base id, a stuck sender repeating its last
 *   frame, a log played back in a loop). It is NOT cryptography: the key
 *   is public (this header), and anybody who can read the bus can compute
 *   it and continue the counter. What would be: AUTOSAR SecOC-style
 *   authentication, i.e. a per-vehicle 128-bit secret, a 32-bit freshness
 *   counter kept across resets (its low bits on the bus, the host
 *   re-synchronised by an authenticated freshness frame), and a MAC
 *   (CMAC-AES-128 over id, payload and the full freshness value) truncated
 *   to 24-32 bits in each command frame (a command would then need CAN FD
 *   or two frames for ParamReq). It needs key provisioning and storage that
 *   this firmware does not have; the frame layouts leave room for it in
 *   UPR_CmdArm and UPR_CmdDrive (DLC up to 8), not in UPR_ParamReq.
 *
 * Identifiers
 *   11-bit ids = base_id + offset (offsets 0x00..0x1F, TLM_OFF_*). base_id
 *   defaults to 0x100 and must be a multiple of 0x20, at most 0x7E0, so two
 *   vehicles on one bus use e.g. 0x100 and 0x120. Extended (29-bit) frames
 *   and ids outside [base, base+0x20) are ignored.
 *
 * Units and ranges
 *   As in the DBC (SI units, radians). Values outside a telemetry signal's
 *   range are clamped to it, NaN is sent as 0. Command values outside their
 *   range are refused, never clamped.
 *
 * Properties
 *   C11, single precision, no heap, no blocking: tlm_step() reads at most
 *   max_rx_per_step frames and sends with the non-blocking hal_can_t send
 *   (a full queue counts tx_dropped; the counter still advances so the
 *   receiver sees the loss as a counter gap). All state in tlm_t.
 *
 * Host-side use (tools, tests)
 *   tlm_msgs()/tlm_sigs() expose the message and signal table; tlm_sig_put /
 *   tlm_sig_get_raw / tlm_sig_get encode and decode one signal. They are
 *   pure functions and are what upright-canmon decodes with.
 */
#ifndef UPRIGHT_TLM_H
#define UPRIGHT_TLM_H

#include <stddef.h>
#include <stdint.h>
#include "fw_snapshot.h"
#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Protocol: message offsets from the base id (see tools/upright.dbc) ---- */
#define TLM_BASE_ID_DEFAULT 0x100u
#define TLM_ID_BLOCK        0x20u /* ids per vehicle */
#define TLM_OFF_CMD_STOP    0x00u
#define TLM_OFF_CMD_ARM     0x01u
#define TLM_OFF_CMD_DRIVE   0x02u
#define TLM_OFF_PARAM_REQ   0x03u
#define TLM_OFF_ERROR       0x08u
#define TLM_OFF_PARAM_RESP  0x09u
#define TLM_OFF_SUPERVISOR  0x10u
#define TLM_OFF_ATTITUDE    0x11u
#define TLM_OFF_CONTROL     0x12u
#define TLM_OFF_FUSION      0x13u
#define TLM_OFF_LOOP        0x14u
#define TLM_OFF_HEARTBEAT   0x15u
#define TLM_OFF_CAN_HEALTH  0x16u
#define TLM_OFF_IMU_TIME    0x18u
#define TLM_OFF_IMU_GYRO    0x19u
#define TLM_OFF_IMU_ACC     0x1Au
#define TLM_OFF_IMU_MAG     0x1Bu

#define TLM_STOP_KEY 0xA5u /* UPR_CmdStop.StopKey */

/* UPR_CmdArm.ArmAction */
#define TLM_ARM_REQUEST 1u
#define TLM_ARM_DISARM  2u
#define TLM_ARM_CLEAR   3u

/* UPR_ParamReq/Resp.ParamOp */
#define TLM_PARAM_OP_GET   1u
#define TLM_PARAM_OP_SET   2u
/* Store the running parameters in the parameter store (fw_store_save):
 * ParamId must be TLM_STORE_KEY (anything else is refused as malformed),
 * ParamValue is ignored. Accepted only while the motors are off and the
 * supervisor is not ARMING/BALANCING (else ParamStatus busy). The answer's
 * ParamValue is the stored copy's sequence number. The key guards against
 * an accidental store (a Set frame with a corrupted op), it is no
 * authentication. */
#define TLM_PARAM_OP_STORE 3u
#define TLM_STORE_KEY      0x5354u /* "ST" */

/* UPR_ParamResp.ParamStatus: the codes of fw_param_status_t (fw_params.h),
 * which also says what each means; the value table in the DBC is checked
 * against fw_param_status_name. */
#define TLM_PST_OK        0u
#define TLM_PST_UNKNOWN   1u
#define TLM_PST_RANGE     2u
#define TLM_PST_MALFORMED 3u
#define TLM_PST_FAILED    4u
#define TLM_PST_BUSY      5u  /* not while ARMING/BALANCING (class DISARMED) */
#define TLM_PST_BOOT_ONLY 6u  /* class BOOT: start-up only, never over CAN */
#define TLM_PST_UNSTABLE  7u  /* kp, kd outside the stable region */
#define TLM_PST_JOINT     16u /* + k: joint constraint k (fw_param_constraint_name) */

/* UPR_Error.ErrReason */
#define TLM_ERR_WRONG_LENGTH  1u
#define TLM_ERR_OUT_OF_RANGE  2u
#define TLM_ERR_UNKNOWN_PARAM 3u
#define TLM_ERR_MALFORMED     4u
#define TLM_ERR_UNKNOWN_ID    5u
#define TLM_ERR_PARAM_FAILED  6u
#define TLM_ERR_BAD_KEY       7u  /* wrong key (StopKey, ArmKey, DriveKey, ParamKey) */
#define TLM_ERR_REPLAY        8u  /* counter repeated or behind; ErrDetail = last accepted counter */
#define TLM_ERR_REFUSED       9u  /* the application refused; ErrDetail = why (fw_app_command) */
#define TLM_ERR_REASONS       10u /* size of tlm_stats_t.refused_by_reason */

#define TLM_CMD_WINDOW 7u  /* counter steps ahead accepted (see "Command keys and counters") */
#define TLM_CMD_E_NONE 255 /* tlm_ops_t.command is NULL: refused, ErrDetail 255 */

/* Parameters handled by the telemetry itself (all other ids are passed to
 * tlm_ops_t.param_set/get, i.e. fw_param_set/get). Keep application
 * parameter ids below 0xF000. */
#define TLM_PARAM_IMU_DECIM       0xF000u /* 0 = raw-IMU frames off (default), N = one sample every N steps, 0..1000 */
#define TLM_PARAM_CMD_TIMEOUT_MS  0xF001u /* command-stream timeout, 20..10000 ms (default 500) */
#define TLM_PARAM_CMD_LOSS_ACTION 0xF002u /* 0 = keep balancing, set-points 0 (default); 1 = also operator stop */

#define TLM_LOSS_KEEP_BALANCING 0u
#define TLM_LOSS_STOP           1u

/* Frames read per step by default: more than a saturated 500 kbit/s bus
 * delivers in one 500 Hz step (shortest frame 47 bits: 21.3 frames per 2
 * ms), so a flood of garbage cannot queue up ahead of a stop. Slower step
 * rates or faster buses need max_rx_per_step >= bitrate / (47 * rate_hz). */
#define TLM_RX_PER_STEP_DEFAULT 24u

/* Error codes of tlm_init() */
#define TLM_OK       HAL_OK      /* (hal_status.h) */
#define TLM_E_CONFIG HAL_E_RANGE /* a configuration value outside its range */

/* ---- Message / signal table (mirrors tools/upright.dbc) ---- */
#define TLM_SEND_EVENT            0u /* sent on request only (commands, answers, errors) */
#define TLM_SEND_CYCLIC           1u
#define TLM_SEND_CYCLIC_ON_CHANGE 2u

#define TLM_DIR_TO_VEHICLE   0u /* sent by the host (commands) */
#define TLM_DIR_FROM_VEHICLE 1u /* sent by the vehicle (telemetry) */

typedef struct tlm_sig_desc {
    const char *name;
    uint8_t start;     /* Intel (little-endian) start bit = LSB position, 0..63 */
    uint8_t len;       /* bits, 1..32 */
    uint8_t is_signed; /* two's complement */
    uint8_t is_float;  /* IEEE-754 binary32 (len 32, factor 1, offset 0) */
    float factor, offset;
    float min, max; /* physical range */
    const char *unit;
} tlm_sig_desc_t;

typedef struct tlm_msg_desc {
    const char *name;
    uint8_t offset; /* id = base + offset */
    uint8_t dlc;
    uint8_t dir;               /* TLM_DIR_* */
    uint8_t send_type;         /* TLM_SEND_* */
    uint8_t default_on;        /* 0 for the raw-IMU frames */
    uint16_t cycle_ms;         /* 0 for event messages */
    uint8_t first_sig, n_sigs; /* slice of tlm_sigs() */
    uint8_t counter_sig;       /* index (within the message) of its Counter */
} tlm_msg_desc_t;

/* The whole table. */
const tlm_msg_desc_t *tlm_msgs(size_t *n);
const tlm_sig_desc_t *tlm_sigs(size_t *n);
/* Message by offset from the base id, NULL when no message has that offset. */
const tlm_msg_desc_t *tlm_msg_by_offset(uint32_t offset);
const tlm_sig_desc_t *tlm_msg_sig(const tlm_msg_desc_t *m, size_t i);

/* Encode one signal into data[8]: physical value -> raw (rounded, clamped
 * to the signal's range; NaN -> 0). Returns 1 if the value was clamped or
 * NaN, 0 otherwise. */
int tlm_sig_put(const tlm_sig_desc_t *s, float phys, uint8_t data[8]);
/* Encode a raw value (the low len bits are used). */
void tlm_sig_put_raw(const tlm_sig_desc_t *s, uint32_t raw, uint8_t data[8]);
/* Raw bits of a signal (not sign-extended). */
uint32_t tlm_sig_get_raw(const tlm_sig_desc_t *s, const uint8_t data[8]);
/* Raw value sign-extended when the signal is signed. */
int64_t tlm_sig_get_int(const tlm_sig_desc_t *s, const uint8_t data[8]);
/* Physical value (single precision; use tlm_sig_get_int for exact counts). */
float tlm_sig_get(const tlm_sig_desc_t *s, const uint8_t data[8]);

/* ---- Runtime ---- */
typedef struct tlm_config {
    uint32_t base_id;        /* 11-bit base, multiple of 0x20, <= 0x7E0 */
    uint32_t rate_hz;        /* firmware step rate, 10..10000 */
    uint32_t cycles_per_us;  /* hal clock cycles per microsecond for StepTime, >= 1 */
    uint32_t cmd_timeout_ms; /* 20..10000 */
    uint8_t cmd_loss_action; /* TLM_LOSS_* */
    uint16_t imu_decim;      /* 0..1000, 0 = raw-IMU frames off */
    uint8_t max_rx_per_step; /* frames read per step, 1..64, default TLM_RX_PER_STEP_DEFAULT */
} tlm_config_t;

/* What commands act on. NULL members are allowed (the command is then
 * refused as TLM_ERR_REFUSED / TLM_ERR_PARAM_FAILED / ignored for
 * setpoint). command returns 0 when done, else why not (sent as ErrDetail,
 * 1..254, anything else as 255). */
typedef struct tlm_ops {
    int (*command)(void *ctx, fw_command_t cmd);
    /* returns the ParamStatus of the answer: TLM_PST_OK or why it refused */
    int (*param_set)(void *ctx, uint16_t id, float value);
    hal_status_t (*param_get)(void *ctx, uint16_t id, float *value);
    /* Called every step with the drive set-points in force (0 when none or
     * when the command stream is lost): lean [rad], yaw rate [rad/s]. */
    void (*setpoint)(void *ctx, float lean_rad, float yaw_rate_rps);
    void *ctx;
    /* (last: positional initialisers keep working; NULL = refused)
     * TLM_PARAM_OP_STORE: HAL_OK and the stored sequence number in *seq,
     * HAL_E_AGAIN while armed, another code on failure. */
    hal_status_t (*param_store)(void *ctx, uint32_t *seq);
} tlm_ops_t;

typedef struct tlm_stats {
    uint32_t steps;
    uint32_t tx_frames;   /* accepted by hal send */
    uint32_t tx_dropped;  /* refused by hal send (queue full, bus off) */
    uint32_t rx_frames;   /* frames read from the port */
    uint32_t rx_ignored;  /* not ours (other ids, extended) */
    uint32_t rx_conflict; /* a vehicle-side id of our block received: another node uses our base */
    uint32_t rx_errors;   /* hal recv returned an error */
    uint32_t cmds_accepted;
    uint32_t refused; /* all refused command frames (= UPR_Error.ErrorCount) */
    uint32_t refused_by_reason[TLM_ERR_REASONS];
    uint32_t errors_sent;            /* UPR_Error frames sent (at most one per step) */
    uint32_t stream_losses;          /* command-stream timeouts */
    uint32_t msg_sent[TLM_ID_BLOCK]; /* frames sent per offset */
} tlm_stats_t;

typedef struct tlm {
    tlm_config_t cfg;
    tlm_ops_t ops;
    const hal_can_t *can;
    const hal_imu_sample_t *imu_src; /* optional raw sample for the IMU frames */
    uint32_t acc[TLM_ID_BLOCK];      /* scheduler accumulators per offset */
    uint8_t counter[TLM_ID_BLOCK];   /* rolling counters per offset */
    uint32_t imu_step, imu_seq;
    const uint32_t *imu_reads; /* set by tlm_set_imu_source with a tap */
    uint32_t imu_reads_seen;
    uint8_t sup_sent_valid, sup_state, sup_reason, sup_motors, sup_lost;
    /* command stream */
    uint8_t stream_active, stream_lost, latched;
    uint32_t last_drive_step;
    float sp_lean, sp_yaw;
    /* last accepted counter per command offset, and whether there is one */
    uint8_t cmd_last[TLM_OFF_ERROR], cmd_have[TLM_OFF_ERROR];
    /* pending error frame */
    uint8_t err_pending, err_reason, err_dlc, err_detail;
    uint16_t err_id;
    tlm_stats_t st;
} tlm_t;

void tlm_config_default(tlm_config_t *c);
/* TLM_OK, or TLM_E_CONFIG for a bad configuration (then nothing is sent).
 * can may be NULL (nothing is sent or received; tlm_step still counts). */
hal_status_t tlm_init(tlm_t *t, const tlm_config_t *c, const tlm_ops_t *ops, const hal_can_t *can);
/* One firmware step: read and act on command frames, run the command-stream
 * watchdog, send the frames due. snap must not be NULL; imu may be NULL (no
 * raw-IMU frames then). */
void tlm_step(tlm_t *t, const fw_snapshot_t *snap, const hal_imu_sample_t *imu);
/* fw_telemetry_hook_t adapter: ctx is a tlm_t*; uses t->imu_src (set with
 * tlm_set_imu_source) for the raw-IMU frames. */
void tlm_fw_hook(void *ctx, const fw_snapshot_t *snap);
void tlm_set_imu_source(tlm_t *t, const hal_imu_sample_t *imu);
const tlm_stats_t *tlm_stats(const tlm_t *t);
/* The key of a keyed command frame (id in base_id's block, its DLC): 0, or
 * -1 for a frame that has no key (telemetry, UPR_CmdStop, wrong length).
 * tlm_cmd_seal writes it into the frame (host tools). */
int tlm_cmd_key(const hal_can_frame_t *f, uint32_t base_id, uint8_t *key);
int tlm_cmd_seal(hal_can_frame_t *f, uint32_t base_id);
/* The ids of the command frames the vehicle receives (UPR_CmdStop first,
 * then the others in table order), at most max: what a CAN controller's
 * acceptance filter should pass. Returns how many were written. */
size_t tlm_cmd_ids(uint32_t base_id, uint16_t *ids, size_t max);
/* Set-points currently in force. */
void tlm_setpoint(const tlm_t *t, float *lean_rad, float *yaw_rate_rps);
/* Pack one telemetry message (offset TLM_OFF_*) from a snapshot, without
 * sending it and without touching the counters: counter is put in its
 * Counter signal. Returns HAL_OK, or HAL_E_PARAM for an offset that is
 * not vehicle telemetry (or a raw-IMU frame without a sample). Used by
 * tests and host tools; tlm_step uses the same code. */
hal_status_t tlm_pack(const tlm_t *t, uint32_t offset, const fw_snapshot_t *snap, const hal_imu_sample_t *imu,
                      uint8_t counter, hal_can_frame_t *f);

/* IMU tap: a hal_imu_t that forwards to another one and keeps a copy of
 * the last sample read, so the raw-IMU frames can carry exactly what the
 * step read (IMU frame, before the mounting rotation):
 *   tlm_imu_tap_init(&tap, board.imu); board.imu = &tap.imu;
 *   tlm_set_imu_tap(&tlm, &tap);
 * The copy is only made on HAL_OK; tlm_fw_hook then sends raw-IMU frames
 * only for steps with a new sample (the decimation counts samples). */
typedef struct tlm_imu_tap {
    hal_imu_t imu; /* give this to the firmware */
    const hal_imu_t *inner;
    hal_imu_sample_t last;
    uint32_t reads; /* successful reads */
} tlm_imu_tap_t;
void tlm_imu_tap_init(tlm_imu_tap_t *tap, const hal_imu_t *inner);
const hal_imu_sample_t *tlm_imu_tap_sample(const tlm_imu_tap_t *tap);
void tlm_set_imu_tap(tlm_t *t, const tlm_imu_tap_t *tap);

#ifdef __cplusplus
}
#endif
#endif
