/* SPDX-License-Identifier: Apache-2.0 */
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

    // IMU clock restart: after 20 s the timestamps start again from 0 (and,
    // in a second run, from 0 after an old clock of only 40 ms, a step back
    // shorter than a gap). The filter starts again from the new clock and
    // is neither rejecting samples nor in FAULT 0.1 s later.
    for (long run_ms : {20000L, 40L}) {
        ImuSim sim;
        fusion_t f;
        CHECK(fusion_init(&f, &s) == FUSION_OK);
        long n0 = run_ms * (long)sim.rate / 1000;
        for (long k = 0; k < n0; k++) {
            fusion_sample_t x = sim.sample(k, q, w0);
            fusion_step(&f, &x);
        }
        uint32_t fl = 0;
        long last_bad = -1;
        for (long k = 0; k < 1000; k++) {
            fusion_sample_t x = sim.sample(n0 + k, q, w0);
            x.t_us = (uint32_t)(k * 2000); // the restarted clock
            fl = fusion_step(&f, &x);
            if (fl & (FUSION_FLAG_FAULT | FUSION_FLAG_SAMPLE_REJECTED)) last_bad = k;
        }
        std::printf("clock restart after %ld ms: last rejected/FAULT sample %ld after the restart\n", run_ms, last_bad);
        CHECK_MSG(last_bad < 50, "old clock %ld ms: still rejecting %ld samples after the restart", run_ms, last_bad);
        CHECK(!(fl & (FUSION_FLAG_FAULT | FUSION_FLAG_INITIALISING)));
        CHECK(tilt_err_deg(f, roll, pitch) < 0.3);
    }
    // A short step back (out-of-order sample) is still only rejected.
    {
        ImuSim sim;
        fusion_t f;
        CHECK(fusion_init(&f, &s) == FUSION_OK);
        for (long k = 0; k < 1000; k++) {
            fusion_sample_t x = sim.sample(k, q, w0);
            fusion_step(&f, &x);
        }
        fusion_sample_t x = sim.sample(990, q, w0);
        uint32_t fl = fusion_step(&f, &x);
        CHECK((fl & FUSION_FLAG_SAMPLE_REJECTED) && !(fl & FUSION_FLAG_INITIALISING));
    }

    // The drift clamp holds inside every Kalman period: drift_max 0.001,
    // C1 0.5 and T 0.01 s (all accepted) would put eq. 18's fixed point at
    // 0.5 rad/s.
    {
        fusion_settings_t d = s;
        d.drift_max = 0.001f;
        for (int i = 0; i < 3; i++) {
            d.drift_c1[i] = 0.5f;
            d.drift_tau_s[i] = 0.01f;
        }
        fusion_t f;
        CHECK(fusion_init(&f, &d) == FUSION_OK);
        ImuSim sim;
        double worst = 0;
        for (long k = 0; k < 3000; k++) {
            fusion_sample_t x = sim.sample(k, q, Eigen::Vector3d(0.3 * std::sin(k * 0.01), 0.2, -0.1));
            fusion_step(&f, &x);
            float b[3];
            fusion_get_bias(&f, b);
            for (int i = 0; i < 3; i++) worst = std::fmax(worst, std::fabs(b[i]));
        }
        std::printf("drift clamp 0.001: largest |bias| %.6g\n", worst);
        CHECK(worst <= (double)d.drift_max);
    }
    return check_report("test_recover");
}
