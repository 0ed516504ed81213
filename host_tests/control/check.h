/* SPDX-License-Identifier: Apache-2.0 */
/* check.h — forwards to the one test harness, host_tests/common/tcase.h
 * (kept so the control, firmware and sim tests' includes stay as they are). */
#include "../common/tcase.h"
