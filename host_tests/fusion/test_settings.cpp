// fusion_settings_default / fusion_settings_check against the list in
// fusion.h, expanded here a second time: every float setting (each element of
// the per-axis ones) has exactly its documented default, accepts both ends
// of its range, refuses the next float beyond each end, NaN and infinities;
// the integer settings accept exactly their ranges (gyr_hold = 0 only when
// built with FUSION_RK4_3POINT: this test runs in both builds).
#include <cmath>
#include <cstddef>
#include <cstring>

#include "check.h"

extern "C" {
#include "fusion.h"
}

namespace {
struct row {
    const char *name;
    float def, lo, hi;
};
#define ROW_(name, def, lo, hi) {#name, def, lo, hi},
#define ROW3_(name, def, lo, hi) ROW_(name, def, lo, hi) ROW_(name, def, lo, hi) ROW_(name, def, lo, hi)
const row k_rows[] = {FUSION_SETTINGS_FLOATS(ROW_, ROW3_)};
const size_t k_n = sizeof k_rows / sizeof k_rows[0];

float *field(fusion_settings_t *s, size_t k)
{
    return reinterpret_cast<float *>(reinterpret_cast<unsigned char *>(s) + k * sizeof(float));
}

bool accepted(size_t k, float v)
{
    fusion_settings_t s;
    fusion_settings_default(&s);
    std::memcpy(field(&s, k), &v, sizeof v);
    return fusion_settings_check(&s) == FUSION_OK;
}
} // namespace

int main()
{
    CHECK(k_n * sizeof(float) == offsetof(fusion_settings_t, use_mag));
    fusion_settings_t d;
    std::memset(&d, 0xA5, sizeof d);
    fusion_settings_default(&d);
    CHECK(fusion_settings_check(&d) == FUSION_OK);
    CHECK(fusion_settings_check(nullptr) == FUSION_E_SETTINGS);
    for (size_t k = 0; k < k_n; k++) {
        const row &r = k_rows[k];
        float v;
        std::memcpy(&v, field(&d, k), sizeof v);
        CHECK_MSG(std::memcmp(&v, &r.def, sizeof v) == 0, "%s default %.9g, documented %.9g", r.name, (double)v,
                  (double)r.def);
        CHECK_MSG(accepted(k, r.lo), "%s: lower end %.9g refused", r.name, (double)r.lo);
        CHECK_MSG(accepted(k, r.hi), "%s: upper end %.9g refused", r.name, (double)r.hi);
        CHECK_MSG(!accepted(k, std::nextafter(r.lo, -INFINITY)), "%s: below %.9g accepted", r.name, (double)r.lo);
        CHECK_MSG(!accepted(k, std::nextafter(r.hi, INFINITY)), "%s: above %.9g accepted", r.name, (double)r.hi);
        CHECK_MSG(!accepted(k, NAN) && !accepted(k, INFINITY) && !accepted(k, -INFINITY), "%s: non-finite accepted",
                  r.name);
    }
    // the integer settings
    struct irow {
        uint8_t fusion_settings_t::*m;
        unsigned lo, hi, def;
    };
    const irow ir[] = {{&fusion_settings_t::use_mag, 0, 1, 1},
                       {&fusion_settings_t::gyr_hold, FUSION_RK4_3POINT ? 0u : 1u, 1, 1}, /* fusion.h */
                       {&fusion_settings_t::kf_decimation, 1, 16, 4}};
    for (const irow &r : ir) {
        CHECK(d.*r.m == r.def);
        for (unsigned v = 0; v < 256; v++) {
            fusion_settings_t s = d;
            s.*r.m = (uint8_t)v;
            CHECK_MSG((fusion_settings_check(&s) == FUSION_OK) == (v >= r.lo && v <= r.hi), "integer setting = %u", v);
        }
    }
    return check_report("test_settings");
}
