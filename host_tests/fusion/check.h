/* SPDX-License-Identifier: Apache-2.0 */
// check.h — forwards to the one test harness, host_tests/common/tcase.h
// (kept so the fusion tests' includes stay as they are).
#pragma once
#include <cmath>
#include "../common/tcase.h"
