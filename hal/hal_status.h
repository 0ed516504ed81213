/*
 * hal_status.h — error codes shared by every HAL interface.
 * Every HAL call returns hal_status_t: HAL_OK (0) or a negative code.
 * No HAL call blocks without a bound: each takes or implies a timeout.
 */
#ifndef UPRIGHT_HAL_STATUS_H
#define UPRIGHT_HAL_STATUS_H

typedef enum hal_status {
    HAL_OK = 0,
    HAL_E_TIMEOUT = -1,   /* the bound ran out */
    HAL_E_NACK = -2,      /* bus device did not acknowledge */
    HAL_E_BUS = -3,       /* bus error, arbitration loss, bus-off */
    HAL_E_PARAM = -4,     /* bad argument */
    HAL_E_RANGE = -5,     /* value outside the interface's range */
    HAL_E_NODEV = -6,     /* device missing or wrong identity */
    HAL_E_AGAIN = -7,     /* nothing available now (non-blocking read) */
    HAL_E_IO = -8,        /* other I/O failure (OS error, file) */
    HAL_E_EOF = -9        /* recorded source exhausted (replay, emulation) */
} hal_status_t;

#endif
