/* SPDX-License-Identifier: Apache-2.0 */
// The paper's static claims (Figs. 4, 5): at rest for 60 s with a drifting,
// noisy gyro, gyro-only integration drifts by degrees, while the filter
// holds pitch and roll within 0.2 deg. Two cases: the default settings on a
// warmed-up gyro (constant drift 0.3-0.4 deg/s plus 0.1 deg/s settling over
// a minute or two), and a fast-settling drift
// (0.6 deg/s with T = 20 s) where the filter is given the gyro's fitted
// drift model (C1, C2, T of eq. 17), as the paper intends.
#include "check.h"
#include "imu_sim.h"
extern "C" {
#include "fusion_quat.h"
}

int main()
{
    for (int run = 0; run < 4; run++) {
        int use_mag = run & 1, fitted = run >> 1;
        ImuSim sim;
        if (fitted) {
            sim.c1 = Eigen::Vector3d(0.6, -0.4, 0.5) * M_PI / 180; // deg/s -> rad/s
            sim.c2 = Eigen::Vector3d(0.3, 0.2, -0.4) * M_PI / 180;
            sim.tau = Eigen::Vector3d(20, 35, 50);
        } else {
            sim.c1 = Eigen::Vector3d(0.1, -0.08, 0.1) * M_PI / 180;
            sim.c2 = Eigen::Vector3d(0.3, 0.2, -0.4) * M_PI / 180;
            sim.tau = Eigen::Vector3d(60, 90, 120);
        }
        const double roll = 3.0 * M_PI / 180, pitch = -2.0 * M_PI / 180, yaw = 0.7;
        Eigen::Quaterniond q = euler_q(roll, pitch, yaw);
        fusion_settings_t s;
        fusion_settings_default(&s);
        s.rate_hz = (float)sim.rate;
        s.use_mag = (uint8_t)use_mag;
        if (fitted) {
            for (int i = 0; i < 3; i++) {
                s.drift_c1[i] = (float)sim.c1[i];
                s.drift_c2[i] = (float)sim.c2[i];
                s.drift_tau_s[i] = (float)sim.tau[i];
            }
        }
        fusion_t f;
        CHECK(fusion_init(&f, &s) == FUSION_OK);
        // Gyro-only baseline from the true start attitude, raw gyro.
        float qg[4] = {(float)q.w(), (float)q.x(), (float)q.y(), (float)q.z()};
        double max_err = 0, gyro_err = 0;
        long n = (long)(60 * sim.rate);
        int init_done_at = -1;
        for (long k = 0; k < n; k++) {
            fusion_sample_t x = sim.sample(k, q, Eigen::Vector3d::Zero());
            uint32_t fl = fusion_step(&f, &x);
            fusion_quat_rk4(qg, x.gyr, x.gyr, (float)(1.0 / sim.rate));
            if (fl & FUSION_FLAG_INITIALISING) continue;
            if (init_done_at < 0) init_done_at = (int)k;
            CHECK(!(fl & (FUSION_FLAG_FAULT | FUSION_FLAG_SAMPLE_REJECTED)));
            fusion_euler_t e;
            fusion_get_euler(&f, &e);
            max_err = std::fmax(max_err, std::fmax(std::fabs(e.roll - roll), std::fabs(e.pitch - pitch)));
            fusion_euler_t eg;
            fusion_quat_to_euler(qg, &eg);
            gyro_err = std::fmax(gyro_err, std::fmax(std::fabs(eg.roll - roll), std::fabs(eg.pitch - pitch)));
        }
        std::printf("%s, %dD: initialised after %.2f s; 60 s at rest: filter max |roll/pitch error| = %.3f deg, "
                    "gyro-only = %.2f deg\n",
                    fitted ? "fitted drift model" : "default settings", use_mag ? 9 : 6, init_done_at / sim.rate,
                    max_err * 180 / M_PI, gyro_err * 180 / M_PI);
        CHECK(init_done_at >= 0 && init_done_at < 2 * sim.rate);
        CHECK(max_err * 180 / M_PI < 0.2);
        CHECK(gyro_err * 180 / M_PI > 5.0);
        // The drift estimate follows the true drift.
        float b[3];
        fusion_get_bias(&f, b);
        Eigen::Vector3d d = sim.drift(60.0);
        for (int i = 0; i < 3; i++) CHECK_NEAR(b[i], d[i], 0.05 * M_PI / 180);
        if (use_mag) {
            fusion_euler_t e;
            fusion_get_euler(&f, &e);
            CHECK_NEAR(e.yaw, yaw, 1.0 * M_PI / 180);
        }
    }
    return check_report("test_static");
}
