/* check.h — minimal assertions for the control/firmware/sim host tests. */
#ifndef UPRIGHT_TEST_CHECK_H
#define UPRIGHT_TEST_CHECK_H

#include <stdio.h>

static int check_failures = 0;

#define CHECK(cond)                                                                        \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);       \
            check_failures++;                                                              \
        }                                                                                  \
    } while (0)

#define CHECK_MSG(cond, ...)                                                               \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);       \
            fprintf(stderr, __VA_ARGS__);                                                  \
            fputc('\n', stderr);                                                           \
            check_failures++;                                                              \
        }                                                                                  \
    } while (0)

#define CHECK_DONE()                                                                       \
    do {                                                                                   \
        if (check_failures) {                                                              \
            fprintf(stderr, "%d check(s) failed\n", check_failures);                       \
            return 1;                                                                      \
        }                                                                                  \
        printf("all checks passed\n");                                                     \
        return 0;                                                                          \
    } while (0)

#endif
