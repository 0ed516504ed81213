/* SPDX-License-Identifier: Apache-2.0 */
// fusion_cal_default / fusion_cal_is_identity / fusion_cal_check against the
// list in fusion_cal.h (FUSION_CAL_SETTINGS), expanded here a second time:
// every element has exactly its listed default (the bits: +0, never -0); every
// element is covered by exactly one line; the default is the identity, and
// changing any one element (to -0, the next float, NaN) makes it not; the
// range check accepts both ends of every element's range and refuses the next
// float beyond each end, NaN and the infinities; fusion_cal_apply with the
// identity keeps finite values.
#include <cmath>
#include <cstddef>
#include <cstring>

#include "check.h"
#include "range_ends.h"

extern "C" {
#include "fusion_cal.h"
}

namespace
{
struct row {
    const char *name;
    size_t offset;
    unsigned mask; // the elements of the field this line covers
    float def, lo, hi;
};
#define MASK_V3       0x007u
#define MASK_M33_DIAG 0x111u
#define MASK_M33_OFF  0x0EEu
#define ROW_(name, kind, unit, def, lo, hi, id, cls, desc) \
    {#name, offsetof(fusion_cal_t, name), MASK_##kind, def, lo, hi},
const row k_rows[] = {FUSION_CAL_SETTINGS(ROW_)};
constexpr size_t k_n = sizeof(fusion_cal_t) / sizeof(float);

float *elem(fusion_cal_t *c, const row &r, unsigned i)
{
    return reinterpret_cast<float *>(reinterpret_cast<unsigned char *>(c) + r.offset) + i;
}

// the range verdict with element i of row r set to v (a determinant
// constraint may fail at an end of a range: that is not a range error)
bool in_range(const row &r, unsigned i, float v)
{
    fusion_cal_t c;
    fusion_cal_default(&c);
    *elem(&c, r, i) = v;
    return fusion_cal_check(&c) != FUSION_E_SETTINGS;
}

void test_default()
{
    fusion_cal_t d;
    std::memset(&d, 0xA5, sizeof d);
    fusion_cal_default(&d);
    CHECK(fusion_cal_check(&d) == FUSION_OK);
    CHECK(fusion_cal_check(nullptr) == FUSION_E_SETTINGS);
    CHECK(fusion_cal_is_identity(&d));
    unsigned covered[k_n] = {};
    for (const row &r : k_rows) {
        for (unsigned i = 0; i < 9u; i++) {
            if (!((r.mask >> i) & 1u)) continue;
            size_t k = (r.offset / sizeof(float)) + i;
            CHECK_MSG(k < k_n && ++covered[k] == 1u, "%s[%u] covered twice", r.name, i);
            float v = *elem(&d, r, i);
            CHECK_MSG(std::memcmp(&v, &r.def, sizeof v) == 0, "%s[%u] default %.9g, listed %.9g", r.name, i, (double)v,
                      (double)r.def);
            check_range_ends([&](float x) { return in_range(r, i, x); }, r.name, i, r.lo, r.hi);
            // one element off the identity, however little: not the identity
            const float off[3] = {-r.def, std::nextafter(r.def, INFINITY), NAN};
            for (float o : off) {
                fusion_cal_t c = d;
                *elem(&c, r, i) = o;
                CHECK_MSG(!fusion_cal_is_identity(&c), "%s[%u] = %g still the identity", r.name, i, (double)o);
            }
        }
    }
    for (size_t k = 0; k < k_n; k++) CHECK_MSG(covered[k] == 1u, "element %zu of fusion_cal_t in no line", k);
}

void test_apply_identity()
{
    fusion_cal_t id;
    fusion_cal_default(&id);
    fusion_sample_t x{};
    const float g[3] = {0.1f, -2.0f, 3.5f}, a[3] = {-9.81f, 0.25f, 1e-3f}, m[3] = {20.0f, -4.0f, 45.0f};
    std::memcpy(x.gyr, g, sizeof g);
    std::memcpy(x.acc, a, sizeof a);
    std::memcpy(x.mag, m, sizeof m);
    x.mag_valid = 1;
    fusion_cal_apply(&id, &x);
    for (int i = 0; i < 3; i++) CHECK(x.gyr[i] == g[i] && x.acc[i] == a[i] && x.mag[i] == m[i]);
}
} // namespace

int main()
{
    test_default();
    test_apply_identity();
    return check_report("test_cal");
}
