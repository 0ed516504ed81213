// check.h — minimal assertion helpers for the fusion tests: every failed
// check prints file:line and the values, and the test exits non-zero.
#pragma once
#include <cmath>
#include <cstdio>

static int g_failures = 0;
static long g_checks = 0;

#define CHECK(cond)                                                                       \
    do {                                                                                  \
        ++g_checks;                                                                       \
        if (!(cond)) {                                                                    \
            ++g_failures;                                                                 \
            std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                                 \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                    \
    do {                                                                                         \
        ++g_checks;                                                                              \
        double va_ = (double)(a), vb_ = (double)(b);                                             \
        if (!(std::fabs(va_ - vb_) <= (double)(tol))) {                                          \
            ++g_failures;                                                                        \
            std::fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, tol %.3g\n",   \
                         __FILE__, __LINE__, #a, va_, #b, vb_, (double)(tol));                   \
        }                                                                                        \
    } while (0)

// CHECK with a printf-style explanation printed when it fails.
#define CHECK_MSG(cond, ...)                          \
    do {                                              \
        const bool ok_ = (cond);                      \
        ++g_checks;                                   \
        if (!ok_) {                                   \
            ++g_failures;                             \
            std::fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
            std::fprintf(stderr, __VA_ARGS__);        \
            std::fprintf(stderr, "\n");               \
        }                                             \
    } while (0)

static inline int check_report(const char *name)
{
    std::printf("%s: %ld checks, %d failed\n", name, g_checks, g_failures);
    return g_failures ? 1 : 0;
}
