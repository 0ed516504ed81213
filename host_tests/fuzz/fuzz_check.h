/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fuzz_check.h — the invariant check of the fuzz targets: a broken
 * invariant prints what and where, then abort()s, which libFuzzer records
 * as a crash with the input that caused it.
 */
#ifndef UPRIGHT_FUZZ_CHECK_H
#define UPRIGHT_FUZZ_CHECK_H

#include <stdio.h>
#include <stdlib.h>

#define FUZZ_CHECK(c) \
    do { \
        if (!(c)) { \
            fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #c); \
            abort(); \
        } \
    } while (0)

#endif
