/* SPDX-License-Identifier: Apache-2.0 */
// range_ends.h — the check both settings tests make of one float element:
// its range [lo, hi] accepted at both ends, the next float beyond each end,
// NaN and the infinities refused. in_range(v) is the verdict with the
// element set to v.
#pragma once
#include <cmath>

#include "check.h"

template <class InRange> void check_range_ends(InRange in_range, const char *name, unsigned i, float lo, float hi)
{
    CHECK_MSG(in_range(lo), "%s[%u]: lower end %.9g refused", name, i, (double)lo);
    CHECK_MSG(in_range(hi), "%s[%u]: upper end %.9g refused", name, i, (double)hi);
    CHECK_MSG(!in_range(std::nextafter(lo, -INFINITY)), "%s[%u]: below %.9g accepted", name, i, (double)lo);
    CHECK_MSG(!in_range(std::nextafter(hi, INFINITY)), "%s[%u]: above %.9g accepted", name, i, (double)hi);
    CHECK_MSG(!in_range(NAN) && !in_range(INFINITY) && !in_range(-INFINITY), "%s[%u]: non-finite accepted", name, i);
}
