/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fw_store.h — the parameter store: the firmware's tunable parameters as a
 * block in non-volatile memory (hal_flash.h), two copies written in turn.
 *
 * Block (little-endian, 32-bit words, what fw_store_encode writes):
 *   off  0  magic      FW_STORE_MAGIC ("UPPS")
 *       4  version    FW_STORE_VERSION (layout version)
 *       8  length     bytes of the whole block, CRC included = 24 + 8*count
 *      12  seq        sequence number, +1 per write (serial-number order)
 *      16  count      entries, 0..FW_STORE_MAX_ENTRIES
 *      20  entries    count x { uint16 id, uint8 type, uint8 0, float32 value }
 *                     id and type (fw_param_type_t) as in the parameter
 *                     table (fw_params.h); the value as float32 bits for
 *                     every type, as on the CAN wire (integers are whole
 *                     floats, exact: every integer range is below 2^24)
 *   len-4  crc        IEEE CRC-32 (hal_trace_crc32) of bytes [0, length-4)
 * Entries carry the table's values by parameter id, so the block follows
 * whatever the table holds; an id missing from a block keeps its default.
 * FW_STORE_VERSION changes with this layout, not with the table: rows
 * added later (the calibration's cal.* rows) are new ids in the same
 * layout, and a block written before them loads with their defaults.
 *
 * A copy is valid when: magic, version and length are right, the CRC
 * matches, every id is in the table with its type, no id repeats, every
 * value is accepted by its row (fw_config_param_set: finite, inside
 * [min, max], whole for an integer), and the whole configuration then
 * passes fw_config_check (ranges, stable gains, joint constraints; the
 * calibration's cal.* rows included). Anything else names what is wrong
 * (fw_store_copy_t). Loading takes the valid copy
 * with the newer seq; with none, the caller's defaults stay and
 * FW_STORE_INVALID says the parameters failed validation (both copies
 * erased is FW_STORE_EMPTY instead: a board never written runs on the
 * defaults). fw_app_set_store() turns FW_STORE_INVALID into the stop reason
 * CTL_STOP_PARAMS that CLEAR cannot remove until a valid set is stored.
 *
 * Writing (fw_store_write) goes to the copy that is not the one in use
 * (with none in use: one that could not be read, which might otherwise
 * hold a higher seq and win the next load; none when neither could be
 * read, so the write is refused): erase, program everything but the magic, program the magic, sync, read
 * back and compare byte for byte. A power loss at any point leaves the other copy
 * intact, and the interrupted one is found torn (magic erased, rest not)
 * or with a bad CRC at the next load. Call only while DISARMED: a sector
 * erase blocks for up to seconds on the MCU.
 *
 * No heap: a static block buffer and scratch configuration (fw_store_* is
 * not reentrant). Stack: the store command path (fw_store_save, on the
 * step's stack) needs about 300 B beyond the step's own frames.
 */
#ifndef UPRIGHT_FW_STORE_H
#define UPRIGHT_FW_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "hal_flash.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fw_config fw_config_t; /* fw_app.h (which includes this header) */
typedef struct fw_app fw_app_t;

#define FW_STORE_MAGIC             0x53505055u /* bytes "UPPS" */
#define FW_STORE_VERSION           1u
#define FW_STORE_MAX_ENTRIES       256u
#define FW_STORE_HEADER_BYTES      20u
#define FW_STORE_ENTRY_BYTES       8u
#define FW_STORE_BYTES(n)          (FW_STORE_HEADER_BYTES + FW_STORE_ENTRY_BYTES * (n) + 4u)
#define FW_STORE_MAX_BYTES         FW_STORE_BYTES(FW_STORE_MAX_ENTRIES)
/* Watchdog timeout during fw_store_save [ms]: an STM32F405 128 KB sector
 * erase takes 1-2 s at x32 parallelism (datasheet tERASE128KB), bounded
 * at 4 s by the driver. */
#define FW_STORE_WRITE_WATCHDOG_MS 8000u

/* What one copy holds (fw_store_decode). */
typedef enum fw_store_copy {
    FW_STORE_COPY_VALID = 0,
    FW_STORE_COPY_EMPTY = 1, /* erased: never written */
    FW_STORE_COPY_TORN = 2,  /* magic erased but the rest written: interrupted write */
    FW_STORE_COPY_BAD_MAGIC = 3,
    FW_STORE_COPY_BAD_VERSION = 4, /* a layout this firmware does not know */
    FW_STORE_COPY_BAD_LENGTH = 5,  /* length/count inconsistent or beyond the slot */
    FW_STORE_COPY_BAD_CRC = 6,
    FW_STORE_COPY_BAD_ID = 7,      /* unknown id, wrong type, repeated id, reserved byte set */
    FW_STORE_COPY_BAD_VALUE = 8,   /* non-finite or outside the table's range */
    FW_STORE_COPY_BAD_CONFIG = 9,  /* values in range, but fw_config_check refuses them together */
    FW_STORE_COPY_READ_ERROR = 10, /* the flash read failed */
    FW_STORE_COPY_NUM = 11
} fw_store_copy_t;

/* Where the running parameters came from (fw_snapshot_t.store_status). */
typedef enum fw_store_result {
    FW_STORE_NONE = 0,     /* this board has no store (replay, simulation) */
    FW_STORE_OK = 1,       /* the newer copy is valid (the other valid, empty or torn by its write) */
    FW_STORE_FALLBACK = 2, /* one copy failed validation: running on the other, valid one */
    FW_STORE_EMPTY = 3,    /* both copies erased: defaults */
    FW_STORE_INVALID = 4   /* no valid copy, at least one failed validation: defaults, arming blocked */
} fw_store_result_t;

typedef struct fw_store_status {
    uint8_t result;   /* fw_store_result_t */
    uint8_t source;   /* slot in use: 0 = A, 1 = B, 0xFF = none (defaults) */
    uint8_t copy[2];  /* fw_store_copy_t of A and B at the last load/write */
    uint32_t seq;     /* seq of the copy in use (0 with none) */
    uint32_t entries; /* entries of the copy in use */
} fw_store_status_t;

/* The block of c's table values with sequence number seq, into buf.
 * Returns its length in bytes, or 0 when cap is too small or the table has
 * more than FW_STORE_MAX_ENTRIES rows. */
size_t fw_store_encode(const fw_config_t *c, uint32_t seq, uint8_t *buf, size_t cap);

/* Validates the block buf[0..len) (len: bytes available, e.g. the slot)
 * and applies it over *c (which holds the defaults on entry). On
 * FW_STORE_COPY_VALID, *c is the result and *seq, *entries are set; on
 * anything else *c is unchanged. */
fw_store_copy_t fw_store_decode(const uint8_t *buf, size_t len, fw_config_t *c, uint32_t *seq, uint32_t *entries);

/* Reads both copies and applies the newer valid one over *c (holding the
 * defaults on entry). Fills *st. Returns st->result. fl NULL: FW_STORE_NONE. */
fw_store_result_t fw_store_load(const hal_flash_t *fl, fw_config_t *c, fw_store_status_t *st);

/* Writes c as the next copy (the slot not in use, seq + 1), verifies it,
 * and updates *st (result FW_STORE_OK, source, seq). HAL_E_PARAM for a bad
 * argument or a slot too small, HAL_E_RANGE when c itself fails validation
 * (nothing is written), HAL_E_IO when neither copy could be read at the
 * load (nothing is written), when erase/program/sync fail or the read
 * back differs (then *st keeps the copy in use; the target copy is marked
 * torn, or bad_crc when it reads back different). */
hal_status_t fw_store_write(const hal_flash_t *fl, const fw_config_t *c, fw_store_status_t *st);

/* The store command (CAN, console): app's running parameters written to
 * app->hal->flash with fw_store_write, accepted only while the motors are
 * off and the supervisor is not ARMING/BALANCING (DISARMED, STOPPED or
 * FAULT: a vehicle held in FAULT by invalid parameters must be able to
 * store valid ones). The watchdog runs with FW_STORE_WRITE_WATCHDOG_MS
 * during the write, cfg.watchdog_ms again after; the ticks the write
 * blocked are counted as overruns but not fed to the supervisor as
 * deadline misses (the loop stopped on purpose, motors off). HAL_E_AGAIN while armed, HAL_E_NODEV without a store,
 * else fw_store_write's result. On success the snapshot's store_status is
 * FW_STORE_OK and a CTL_STOP_PARAMS fault may be cleared (CLEAR). */
hal_status_t fw_store_save(fw_app_t *app);

const char *fw_store_copy_name(unsigned code);   /* "valid", "empty", "torn", "bad_crc", ... */
const char *fw_store_result_name(unsigned code); /* "none", "ok", "fallback", "empty", "invalid" */

#ifdef __cplusplus
}
#endif
#endif
