/* SPDX-License-Identifier: Apache-2.0 */
/*
 * tcase.h — the one test harness of the C and C++ host tests.
 *
 * Checks (each counts in g_checks; a failed one prints file:line and what
 * failed on stderr and counts in g_fail, and the test goes on):
 *   CHECK(cond)                   cond is true
 *   CHECK_MSG(cond, fmt, ...)     the same, with a printf-style explanation
 *   CHECK_EQ(a, b)                integers, both values printed
 *   CHECK_NEAR(a, b, tol)         |a - b| <= tol (as double; NaN fails)
 * Ends of a test main:
 *   return check_report("name");  prints "name: N checks, M failed", exit
 *                                 status 1 when any failed, else 0
 *   CHECK_DONE();                 the same for an unnamed test
 *   return tcase_main(cases, n, argc, argv);
 *                                 runs a table of named cases (all, or the
 *                                 one named by argv[1]; 2 for an unknown
 *                                 name), then as check_report.
 * Log mode, for tests whose output is the record (the VM tests' guest
 * logs): #define TCASE_LOG before including, and CHECK takes a printf-style
 * description, CHECK(cond, fmt, ...), printed for every check after "ok   "
 * or "FAIL " on stdout (flushed).
 * Every test folder includes this header (the folders' check.h only
 * forward here).
 */
#ifndef UPRIGHT_HOST_TESTS_TCASE_H
#define UPRIGHT_HOST_TESTS_TCASE_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int g_fail;    /* failed checks */
static long g_checks; /* checks run */

#ifdef TCASE_LOG
#define CHECK(cond, ...) \
    do { \
        const int ok_ = (cond) ? 1 : 0; \
        g_checks++; \
        g_fail += !ok_; \
        printf(ok_ ? "ok   " : "FAIL "); \
        printf(__VA_ARGS__); \
        printf("\n"); \
        fflush(stdout); \
    } while (0)
#else
#define CHECK(cond) \
    do { \
        g_checks++; \
        if (!(cond)) { \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            g_fail++; \
        } \
    } while (0)
#endif

#define CHECK_MSG(cond, ...) \
    do { \
        g_checks++; \
        if (!(cond)) { \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__); \
            fputc('\n', stderr); \
            g_fail++; \
        } \
    } while (0)

#define CHECK_EQ(a, b) \
    do { \
        long long _a = (long long)(a), _b = (long long)(b); \
        g_checks++; \
        if (_a != _b) { \
            fprintf(stderr, "%s:%d: %s = %lld, expected %s = %lld\n", __FILE__, __LINE__, #a, _a, #b, _b); \
            g_fail++; \
        } \
    } while (0)

#define CHECK_NEAR(a, b, tol) \
    do { \
        double va_ = (double)(a), vb_ = (double)(b); \
        g_checks++; \
        if (!(fabs(va_ - vb_) <= (double)(tol))) { \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, tol %.3g\n", __FILE__, __LINE__, #a, va_, \
                    #b, vb_, (double)(tol)); \
            g_fail++; \
        } \
    } while (0)

static inline int check_report(const char *name)
{
    printf("%s: %ld checks, %d failed\n", name, g_checks, g_fail);
    return g_fail ? 1 : 0;
}

#define CHECK_DONE() return check_report("all")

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
    return check_report(argc > 1 ? argv[1] : "all cases");
}

#endif
