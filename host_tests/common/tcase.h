/*
 * tcase.h — the small C test harness of the host tests: CHECK macros that
 * print file:line and count failures, and a runner for a table of named
 * cases (run all, or the one named on the command line; exit 1 on any
 * failure, 2 for an unknown case name).
 */
#ifndef UPRIGHT_HOST_TESTS_TCASE_H
#define UPRIGHT_HOST_TESTS_TCASE_H

#include <stdio.h>
#include <string.h>

static int g_fail;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            g_fail++;                                                                \
        }                                                                            \
    } while (0)

#define CHECK_EQ(a, b)                                                                                     \
    do {                                                                                                   \
        long long _a = (long long)(a), _b = (long long)(b);                                                \
        if (_a != _b) {                                                                                    \
            fprintf(stderr, "%s:%d: %s = %lld, expected %s = %lld\n", __FILE__, __LINE__, #a, _a, #b, _b); \
            g_fail++;                                                                                      \
        }                                                                                                  \
    } while (0)

struct tcase {
    const char *name;
    void (*fn)(void);
};

static inline int tcase_main(const struct tcase *cases, size_t n, int argc, char **argv)
{
    int ran = 0;
    for (size_t i = 0; i < n; i++) {
        if (argc < 2 || strcmp(argv[1], cases[i].name) == 0) {
            int before = g_fail;
            cases[i].fn();
            printf("%s: %s\n", cases[i].name, g_fail == before ? "ok" : "FAILED");
            ran++;
        }
    }
    if (ran == 0) {
        fprintf(stderr, "unknown case %s\n", argc > 1 ? argv[1] : "");
        return 2;
    }
    return g_fail ? 1 : 0;
}

#endif
