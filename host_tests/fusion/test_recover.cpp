// The fusion's robustness findings of issue 11, each as it was found:
// - a stuck sensor (bit-identical values with fresh timestamps) is a FAULT
//   within stuck_time_s (default 20 ms, at most 0.1 s: the settings check
//   refuses more), not after 0.2 s;
// - an IMU clock that restarts from 0 (an IMU reset) restarts the filter
//   instead of locking it in FAULT for as long as the old clock had run;
// - the drift estimate never leaves its drift_max clamp, also inside a
//   Kalman period, with settings the check accepts.
#include <cstring>

#include "check.h"
#include "imu_sim.h"

static double tilt_err_deg(const fusion_t &f, double roll, double pitch)
{
    fusion_euler_t e;
    fusion_get_euler(&f, &e);
    return std::fmax(std::fabs(e.roll - roll), std::fabs(e.pitch - pitch)) * 180 / M_PI;
}

int main()
{
    const double roll = 0.04, pitch = -0.07, yaw = 0.5;
    const Eigen::Quaterniond q = euler_q(roll, pitch, yaw);
    const Eigen::Vector3d w0 = Eigen::Vector3d::Zero();
    fusion_settings_t s;
    fusion_settings_default(&s);

    // Stuck gyro, stuck accelerometer, both: FAULT | STUCK within 20 ms of
    // the first repeated sample (the default stuck_time_s).
    for (int which = 0; which < 3; which++) {
        ImuSim sim;
        fusion_t f;
        CHECK(fusion_init(&f, &s) == FUSION_OK);
        long k = 0;
        for (; k < 1000; k++) {
            fusion_sample_t x = sim.sample(k, q, w0);
            fusion_step(&f, &x);
        }
        CHECK(!(fusion_flags(&f) & (FUSION_FLAG_INITIALISING | FUSION_FLAG_FAULT)));
        fusion_sample_t frozen = sim.sample(k++, q, w0);
        fusion_step(&f, &frozen);
        int first_fault = -1;
        for (int i = 1; i <= 100 && first_fault < 0; i++) {
            fusion_sample_t x = sim.sample(k++, q, w0); // fresh timestamp
            if (which != 1) std::memcpy(x.gyr, frozen.gyr, sizeof x.gyr);
            if (which != 0) std::memcpy(x.acc, frozen.acc, sizeof x.acc);
            uint32_t fl = fusion_step(&f, &x);
            if ((fl & FUSION_FLAG_FAULT) && (fl & FUSION_FLAG_STUCK)) first_fault = i;
        }
        const int lim = (int)(0.02 * s.rate_hz + 0.5); // 20 ms: the supervisor's stale-IMU time
        CHECK_MSG(first_fault > 0 && first_fault <= lim, "stuck sensor %d: FAULT after %d repeats, limit %d", which,
                  first_fault, lim);
    }
    CHECK_NEAR(s.stuck_time_s, 0.02, 1e-9);
    {
        fusion_settings_t b = s;
        b.stuck_time_s = 0.1f;
        CHECK(fusion_settings_check(&b) == FUSION_OK);
        for (float v : {0.2f, 1.0f, 60.0f}) {
            b.stuck_time_s = v;
            CHECK_MSG(fusion_settings_check(&b) == FUSION_E_SETTINGS, "stuck_time_s = %g accepted", (double)v);
        }
    }

    return check_report("test_recover");
}
