/* SPDX-License-Identifier: Apache-2.0 */
// fusion_math: the portable float functions against double-precision libm.
#include <cmath>
#include <random>

#include "check.h"
extern "C" {
#include "fusion_math.h"
}

int main()
{
    std::mt19937 rng(42);
    double e_atan2 = 0, e_asin = 0, e_sin = 0, e_cos = 0;
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int i = 0; i < 200000; i++) {
        float y = u(rng) * 100.0f, x = u(rng) * 100.0f;
        if (i % 3 == 0) {
            y *= 1e-4f;
        }
        e_atan2 = std::fmax(e_atan2, std::fabs(fusion_atan2f(y, x) - std::atan2((double)y, (double)x)));
        float a = u(rng);
        e_asin = std::fmax(e_asin, std::fabs(fusion_asinf(a) - std::asin((double)a)));
        float t = u(rng) * 50.0f;
        e_sin = std::fmax(e_sin, std::fabs(fusion_sinf(t) - std::sin((double)t)));
        e_cos = std::fmax(e_cos, std::fabs(fusion_cosf(t) - std::cos((double)t)));
    }
    std::printf("max abs error: atan2 %.3g asin %.3g sin %.3g cos %.3g rad\n", e_atan2, e_asin, e_sin, e_cos);
    CHECK(e_atan2 < 1e-6);
    CHECK(e_asin < 1e-6);
    CHECK(e_sin < 1e-6);
    CHECK(e_cos < 1e-6);
    // Quadrants and special values.
    CHECK_NEAR(fusion_atan2f(1.0f, -1.0f), 3 * M_PI / 4, 1e-6);
    CHECK_NEAR(fusion_atan2f(-1.0f, -1.0f), -3 * M_PI / 4, 1e-6);
    CHECK_NEAR(fusion_atan2f(0.0f, -1.0f), M_PI, 1e-6);
    CHECK_NEAR(fusion_atan2f(2.0f, 0.0f), M_PI / 2, 1e-7);
    CHECK(fusion_atan2f(0.0f, 0.0f) == 0.0f);
    CHECK(fusion_atan2f(-0.0f, -0.0f) == 0.0f);
    // NaN in, NaN out (a NaN must reach the finite checks downstream).
    CHECK(std::isnan(fusion_atan2f(NAN, 1.0f)) && std::isnan(fusion_atan2f(1.0f, NAN)));
    CHECK(std::isnan(fusion_atan2f(NAN, 0.0f)) && std::isnan(fusion_atan2f(0.0f, NAN)));
    CHECK(std::isnan(fusion_atanf(NAN)));
    // Every octant boundary and the reduction point tan(pi/8), against double.
    for (int k = -8; k <= 8; k++) {
        double a = k * M_PI / 8;
        CHECK_NEAR(fusion_atan2f((float)std::sin(a), (float)std::cos(a)),
                   std::atan2((float)std::sin(a), (float)std::cos(a)), 4e-7);
    }
    CHECK_NEAR(fusion_atanf(1e6f), M_PI / 2, 1e-6);
    CHECK_NEAR(fusion_atanf(-0.5f), std::atan(-0.5), 2e-7);
    CHECK_NEAR(fusion_asinf(1.0f), M_PI / 2, 1e-6);
    CHECK_NEAR(fusion_asinf(-1.5f), -M_PI / 2, 1e-6); // clamped
    CHECK(std::isnan(fusion_asinf(NAN)));
    CHECK(!fusion_isfinitef(NAN) && !fusion_isfinitef(INFINITY) && fusion_isfinitef(3.0f));
    CHECK(fusion_sqrtf(2.0f) == std::sqrt(2.0f));
    // fusion_count: the nearest whole number of t * rate, halves up
    CHECK(fusion_count(0.0f, 500.0f) == 0u && fusion_count(0.5f, 500.0f) == 250u);
    CHECK(fusion_count(0.001f, 500.0f) == 1u);   // 0.5 samples: up
    CHECK(fusion_count(0.0009f, 500.0f) == 0u);  // 0.45
    CHECK(fusion_count(0.02f, 125.0f) == 3u);    // 2.5: up
    CHECK(fusion_count(1.0f, 4000.0f) == 4000u); // exact
    for (int i = 0; i < 100000; i++) {
        float t = (u(rng) + 1.0f) * 300.0f, r = (u(rng) + 1.0f) * 2000.0f;
        float p = t * r; // the product the function rounds (float, as on the MCU)
        CHECK_MSG(fusion_count(t, r) == (uint32_t)std::floor((double)p + 0.5), "t %g rate %g", (double)t, (double)r);
    }
    return check_report("test_math");
}
