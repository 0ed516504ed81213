/* SPDX-License-Identifier: Apache-2.0 */
/* ctl_settings.c — the range check and the load of control/'s settings.
 * See ctl_settings.h. */
#include "ctl_settings.h"

#include <string.h>

#include "ctl_balance.h" /* CTL_OK, CTL_E_SETTINGS */

int ctl_settings_in_range(const void *s, const ctl_setting_range_t *r, uint32_t u32_fields, size_t n)
{
    const unsigned char *p = s;
    for (size_t i = 0; i < n; i++, p += 4) {
        float v;
        if ((u32_fields >> i) & 1u) {
            uint32_t u;
            memcpy(&u, p, sizeof u);
            v = (float)u; /* the bounds of a U32 setting are far below 2^24: exact */
        } else {
            memcpy(&v, p, sizeof v);
        }
        if (!(v >= r[i].lo && v <= r[i].hi)) {
            return 0; /* NaN fails both comparisons, +-inf one of them (finite bounds) */
        }
    }
    return 1;
}

hal_status_t ctl_settings_load(void *obj, size_t zero, const void *src, size_t settings_size, float dt)
{
    if (!(dt >= CTL_DT_MIN && dt <= CTL_DT_MAX)) {
        return CTL_E_SETTINGS; /* NaN too */
    }
    unsigned char *o = obj;
    memcpy(o + settings_size, &dt, sizeof dt); /* beside the settings: src cannot overlap it */
    memmove(o, src, settings_size);
    memset(o + settings_size + sizeof dt, 0, zero - settings_size - sizeof dt);
    return CTL_OK;
}
