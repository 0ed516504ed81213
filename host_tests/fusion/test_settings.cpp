/* SPDX-License-Identifier: Apache-2.0 */
// fusion_settings_default / fusion_settings_check against the schema in
// fusion.h (FUSION_SETTINGS), expanded here a second time: every setting
// (each element of the per-axis ones) has exactly its listed default; its
// range check accepts both ends and refuses the next float beyond each end,
// NaN and the infinities (an integer setting: exactly the whole numbers of
// its range); ids and names are unique; rate_hz has its own range; the
// joint constraints (FUSION_CONSTRAINTS) hold for the defaults and refuse
// with FUSION_E_CONSTRAINT exactly where they end. gyr_hold = 0 passes only
// when built with FUSION_RK4_3POINT: this test runs in both builds.
#include <cmath>
#include <cstddef>
#include <cstring>
#include <set>
#include <string>

#include "check.h"
#include "range_ends.h"

extern "C" {
#include "fusion.h"
}

namespace
{
struct row {
    const char *name;
    size_t offset;
    unsigned n; // elements
    bool is_u8;
    float def, lo, hi;
    unsigned id;
};
#define SHAPE_F32 1u, false
#define SHAPE_V3  3u, false
#define SHAPE_U8  1u, true
#define ROW_(name, kind, unit, def, lo, hi, id, cls, desc) \
    {#name, offsetof(fusion_settings_t, name), SHAPE_##kind, (float)(def), lo, hi, id},
const row k_rows[] = {FUSION_SETTINGS(ROW_)};

// the range verdict of fusion_settings_check with element i of row r set to v
// (a joint constraint may fail at an end of a range: that is not a range error)
int verdict(const row &r, unsigned i, float v)
{
    fusion_settings_t s;
    fusion_settings_default(&s);
    unsigned char *p = reinterpret_cast<unsigned char *>(&s) + r.offset;
    if (r.is_u8) {
        *p = static_cast<uint8_t>(v);
    } else {
        std::memcpy(p + i * sizeof(float), &v, sizeof v);
    }
    return fusion_settings_check(&s);
}
bool in_range(const row &r, unsigned i, float v)
{
    return verdict(r, i, v) != FUSION_E_SETTINGS;
}

void test_rows()
{
    fusion_settings_t d;
    std::memset(&d, 0xA5, sizeof d);
    fusion_settings_default(&d);
    CHECK(fusion_settings_check(&d) == FUSION_OK);
    CHECK(fusion_settings_check(nullptr) == FUSION_E_SETTINGS);
    CHECK(d.rate_hz == 500.0f);
    std::set<unsigned> ids;
    std::set<std::string> names;
    size_t bytes = sizeof d.rate_hz;
    for (const row &r : k_rows) {
        CHECK_MSG(names.insert(r.name).second, "%s listed twice", r.name);
        CHECK_MSG(r.lo <= r.def && r.def <= r.hi, "%s: default outside its range", r.name);
        for (unsigned i = 0; i < r.n; i++) {
            CHECK_MSG(ids.insert(r.id + i).second, "%s: id %u used twice", r.name, r.id + i);
            CHECK_MSG(r.id + i >= 300u && r.id + i <= 399u, "%s: id %u outside fusion's 300..399", r.name, r.id + i);
            const unsigned char *p = reinterpret_cast<const unsigned char *>(&d) + r.offset;
            if (r.is_u8) {
                CHECK_MSG(*p == (unsigned)r.def, "%s default %u, listed %g", r.name, *p, (double)r.def);
                for (unsigned v = 0; v < 256; v++) {
                    CHECK_MSG(in_range(r, i, (float)v) == ((float)v >= r.lo && (float)v <= r.hi), "%s = %u", r.name, v);
                }
                continue;
            }
            float v;
            std::memcpy(&v, p + i * sizeof(float), sizeof v);
            CHECK_MSG(std::memcmp(&v, &r.def, sizeof v) == 0, "%s[%u] default %.9g, listed %.9g", r.name, i, (double)v,
                      (double)r.def);
            check_range_ends([&](float x) { return in_range(r, i, x); }, r.name, i, r.lo, r.hi);
        }
        bytes += r.is_u8 ? 1u : r.n * sizeof(float);
    }
    // every field of the struct is in the list (rate_hz aside): no padding, no field beyond it
    CHECK_MSG(bytes == offsetof(fusion_settings_t, kf_decimation) + 1u, "%zu bytes listed", bytes);
    // rate_hz: 20..4000 Hz
    fusion_settings_t s = d;
    s.rate_hz = 20.0f;
    CHECK(fusion_settings_check(&s) == FUSION_OK);
    s.rate_hz = 4000.0f;
    CHECK(fusion_settings_check(&s) == FUSION_OK);
    s.rate_hz = std::nextafter(20.0f, 0.0f);
    CHECK(fusion_settings_check(&s) == FUSION_E_SETTINGS);
    s.rate_hz = std::nextafter(4000.0f, INFINITY);
    CHECK(fusion_settings_check(&s) == FUSION_E_SETTINGS);
    s.rate_hz = NAN;
    CHECK(fusion_settings_check(&s) == FUSION_E_SETTINGS);
    fusion_t f;
    CHECK(fusion_init(&f, &s) == FUSION_E_SETTINGS);
}

// init_before_timeout: the still period must be able to end before the timeout
void test_constraints()
{
    fusion_settings_t s;
    fusion_settings_default(&s);
    s.init_timeout_s = 2.0f;
    s.init_time_s = std::nextafter(2.0f, 0.0f);
    CHECK(fusion_settings_check(&s) == FUSION_OK);
    s.init_time_s = 2.0f;
    CHECK(fusion_settings_check(&s) == FUSION_E_CONSTRAINT);
    s.init_time_s = 60.0f;
    CHECK(fusion_settings_check(&s) == FUSION_E_CONSTRAINT);
    fusion_t f;
    CHECK(fusion_init(&f, &s) == FUSION_E_CONSTRAINT);
    s.init_timeout_s = NAN; // a range error first, whatever the constraint says
    CHECK(fusion_settings_check(&s) == FUSION_E_SETTINGS);
}
} // namespace

int main()
{
    test_rows();
    test_constraints();
    return check_report("test_settings");
}
