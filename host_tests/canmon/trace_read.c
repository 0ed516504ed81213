/* SPDX-License-Identifier: Apache-2.0 */
/* trace_read — reads a trace with upright-replay's reader (hal/host/trace_csv.h)
 * and prints every row as the reader parsed it: t_us gyr[3] acc[3] mag[3] mag_valid. */
#include <stdio.h>
#include "trace_csv.h"

int main(int argc, char **argv)
{
    static trace_csv_t r;
    if (argc != 2) {
        fprintf(stderr, "usage: trace_read TRACE.csv\n");
        return 2;
    }
    if (trace_csv_open(&r, argv[1]) != 0) {
        fprintf(stderr, "%s\n", trace_csv_error(&r));
        return 1;
    }
    int rc;
    while ((rc = trace_csv_next(&r)) == TRACE_CSV_ROW) {
        const hal_imu_sample_t *s = trace_csv_sample(&r);
        printf("%u", s->t_us);
        for (int k = 0; k < 3; k++) printf(",%.9g", (double)s->gyr[k]);
        for (int k = 0; k < 3; k++) printf(",%.9g", (double)s->acc[k]);
        for (int k = 0; k < 3; k++) printf(",%.9g", (double)s->mag[k]);
        printf(",%d\n", (s->flags & HAL_IMU_MAG_VALID) ? 1 : 0);
    }
    if (rc == TRACE_CSV_ERR) {
        fprintf(stderr, "%s\n", trace_csv_error(&r));
        return 1;
    }
    return trace_csv_close(&r) == 0 ? 0 : 1;
}
