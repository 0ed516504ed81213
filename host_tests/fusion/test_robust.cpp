/* SPDX-License-Identifier: Apache-2.0 */
// Bad input never reaches the state: NaN, inf, over-range, time going
// backwards, gaps, stuck sensors, disturbed magnetometer; and the filter
// recovers by itself afterwards.
#include <cstring>

#include "check.h"
#include "imu_sim.h"

static double tilt_err(const fusion_t &f, double roll, double pitch)
{
    fusion_euler_t e;
    fusion_get_euler(&f, &e);
    return std::fmax(std::fabs(e.roll - roll), std::fabs(e.pitch - pitch)) * 180 / M_PI;
}

static bool finite_state(const fusion_t &f)
{
    for (int i = 0; i < 4; i++)
        if (!std::isfinite(f.q[i])) return false;
    for (int i = 0; i < 3; i++)
        if (!std::isfinite(f.b[i])) return false;
    return true;
}

int main()
{
    const double roll = 0.05, pitch = -0.08, yaw = 0.3;
    Eigen::Quaterniond q = euler_q(roll, pitch, yaw);
    fusion_settings_t s;
    fusion_settings_default(&s);
    s.rate_hz = 500.0f;

    // Settings are checked.
    {
        fusion_t f;
        fusion_settings_t bad = s;
        bad.rate_hz = 0.0f;
        CHECK(fusion_init(&f, &bad) == FUSION_E_SETTINGS);
        bad = s;
        bad.acc_sigma = NAN;
        CHECK(fusion_init(&f, &bad) == FUSION_E_SETTINGS);
        bad = s;
        bad.drift_tau_s[1] = 0.0f;
        CHECK(fusion_init(&f, &bad) == FUSION_E_SETTINGS);
    }

    ImuSim sim;
    fusion_t f;
    CHECK(fusion_init(&f, &s) == FUSION_OK);
    long k = 0;
    for (; k < 1500; k++) {
        fusion_sample_t x = sim.sample(k, q, Eigen::Vector3d::Zero());
        fusion_step(&f, &x);
    }
    CHECK(!(fusion_flags(&f) & FUSION_FLAG_INITIALISING));
    CHECK(tilt_err(f, roll, pitch) < 0.3);

    // NaN / inf / over-range: sample rejected, state finite and unharmed.
    const float bad_vals[] = {NAN, INFINITY, -INFINITY, 1000.0f};
    for (float bv : bad_vals) {
        for (int field = 0; field < 2; field++) {
            fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
            (field == 0 ? x.gyr : x.acc)[1] = bv;
            uint32_t fl = fusion_step(&f, &x);
            CHECK(fl & FUSION_FLAG_SAMPLE_REJECTED);
            CHECK(!(fl & FUSION_FLAG_FAULT)); // one bad sample is not a fault
            CHECK(finite_state(f));
            CHECK(tilt_err(f, roll, pitch) < 0.3);
        }
    }
    // The over-range limit itself is accepted (|v| <= range), the next float
    // beyond it is not, on every axis and with either sign (on a copy).
    for (int field = 0; field < 2; field++) {
        const float lim = field == 0 ? f.s.gyr_range : f.s.acc_range;
        for (int i = 0; i < 3; i++) {
            for (float sign : {1.0f, -1.0f}) {
                fusion_t g = f, h = f;
                fusion_sample_t x = sim.sample(k, q, Eigen::Vector3d::Zero());
                fusion_sample_t y = x;
                (field == 0 ? x.gyr : x.acc)[i] = sign * lim;
                (field == 0 ? y.gyr : y.acc)[i] = sign * std::nextafter(lim, INFINITY);
                CHECK(!(fusion_step(&g, &x) & FUSION_FLAG_SAMPLE_REJECTED));
                CHECK(fusion_step(&h, &y) & FUSION_FLAG_SAMPLE_REJECTED);
            }
        }
    }
    // A NaN magnetometer only rejects the magnetometer.
    {
        fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
        x.mag[0] = NAN;
        uint32_t fl = fusion_step(&f, &x);
        CHECK((fl & FUSION_FLAG_MAG_REJECTED) && !(fl & FUSION_FLAG_SAMPLE_REJECTED));
        CHECK(finite_state(f));
    }
    // A run of bad samples is a fault, and the filter recovers afterwards.
    for (int i = 0; i < 100; i++) {
        fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
        x.gyr[0] = NAN;
        fusion_step(&f, &x);
    }
    CHECK(fusion_flags(&f) & FUSION_FLAG_FAULT);
    CHECK(finite_state(f));
    for (int i = 0; i < 10; i++) {
        fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
        fusion_step(&f, &x);
    }
    CHECK(!(fusion_flags(&f) & (FUSION_FLAG_FAULT | FUSION_FLAG_SAMPLE_REJECTED)));
    CHECK(tilt_err(f, roll, pitch) < 0.5);

    // Time going backwards or repeating: rejected without touching the state.
    {
        fusion_sample_t x = sim.sample(k - 3, q, Eigen::Vector3d::Zero());
        float q0[4];
        fusion_get_quat(&f, q0);
        uint32_t fl = fusion_step(&f, &x);
        CHECK(fl & FUSION_FLAG_SAMPLE_REJECTED);
        float q1[4];
        fusion_get_quat(&f, q1);
        CHECK(std::memcmp(q0, q1, sizeof q0) == 0);
        fusion_sample_t y = sim.sample(k - 1, q, Eigen::Vector3d::Zero()); // same time as the last accepted
        CHECK(fusion_step(&f, &y) & FUSION_FLAG_SAMPLE_REJECTED);
    }
    // A short gap is flagged and bridged; a long one restarts initialisation.
    {
        k += 5;
        fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
        uint32_t fl = fusion_step(&f, &x);
        CHECK((fl & FUSION_FLAG_GAP) && !(fl & FUSION_FLAG_INITIALISING));
        k += 1000;
        x = sim.sample(k++, q, Eigen::Vector3d::Zero());
        fl = fusion_step(&f, &x);
        CHECK((fl & FUSION_FLAG_GAP) && (fl & FUSION_FLAG_INITIALISING));
        for (int i = 0; i < 1000; i++) {
            x = sim.sample(k++, q, Eigen::Vector3d::Zero());
            fl = fusion_step(&f, &x);
        }
        CHECK(!(fl & FUSION_FLAG_INITIALISING));
        CHECK(tilt_err(f, roll, pitch) < 0.3);
    }
    // Stuck gyro: bit-identical samples for stuck_time -> STUCK and FAULT,
    // cleared when the data moves again.
    {
        fusion_sample_t frozen = sim.sample(k++, q, Eigen::Vector3d::Zero());
        uint32_t fl = 0;
        for (int i = 0; i < 200; i++) {
            fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
            std::memcpy(x.gyr, frozen.gyr, sizeof x.gyr);
            fl = fusion_step(&f, &x);
        }
        CHECK((fl & FUSION_FLAG_STUCK) && (fl & FUSION_FLAG_FAULT));
        for (int i = 0; i < 5; i++) {
            fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
            fl = fusion_step(&f, &x);
        }
        CHECK(!(fl & (FUSION_FLAG_STUCK | FUSION_FLAG_FAULT)));
    }
    // Disturbed magnetometer (a magnet nearby): rejected, heading kept.
    {
        fusion_euler_t e0;
        fusion_get_euler(&f, &e0);
        int rejected = 0;
        for (int i = 0; i < 500; i++) {
            fusion_sample_t x = sim.sample(k++, q, Eigen::Vector3d::Zero());
            x.mag[0] += 30.0f;
            rejected += (fusion_step(&f, &x) & FUSION_FLAG_MAG_REJECTED) ? 1 : 0;
        }
        CHECK(rejected >= 500 - s.kf_decimation); // verdicts come with each Kalman step
        fusion_euler_t e1;
        fusion_get_euler(&f, &e1);
        CHECK(std::fabs(e1.yaw - e0.yaw) < 0.5 * M_PI / 180);
    }
    // An undisturbed but rotated field (a heading error) corrects yaw without
    // tilting: the tilt stays put while yaw converges.
    {
        ImuSim sim2;
        sim2.mag_e = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * sim.mag_e; // field turned 17 deg
        double tilt0 = tilt_err(f, roll, pitch);
        double worst = 0;
        for (int i = 0; i < 5000; i++) {
            fusion_sample_t x = sim2.sample(k++, q, Eigen::Vector3d::Zero());
            fusion_step(&f, &x);
            worst = std::fmax(worst, tilt_err(f, roll, pitch));
        }
        fusion_euler_t e;
        fusion_get_euler(&f, &e);
        std::printf("heading step: yaw moved to %.2f deg (expect %.2f), worst tilt error %.3f deg (before %.3f)\n",
                    e.yaw * 180 / M_PI, (yaw - 0.3) * 180 / M_PI, worst, tilt0);
        CHECK(std::fabs(e.yaw - (yaw - 0.3)) < 2.0 * M_PI / 180);
        CHECK(worst < 0.3);
    }
    // Initialisation needs a still period; without one it times out and
    // initialises from the accelerometer anyway.
    {
        fusion_t g;
        fusion_init(&g, &s);
        ImuSim sim3;
        uint32_t fl = 0;
        long j = 0;
        for (; j < (long)(s.init_timeout_s * 500) - 10; j++) {
            Eigen::Vector3d w(0.5 * std::sin(j * 0.05), 0.3, 0.0);
            fusion_sample_t x = sim3.sample(j, q, w);
            fl = fusion_step(&g, &x);
        }
        CHECK(fl & FUSION_FLAG_INITIALISING);
        for (; j < (long)(s.init_timeout_s * 500) + 10; j++) {
            Eigen::Vector3d w(0.5 * std::sin(j * 0.05), 0.3, 0.0);
            fusion_sample_t x = sim3.sample(j, q, w);
            fl = fusion_step(&g, &x);
        }
        CHECK(!(fl & FUSION_FLAG_INITIALISING));
    }
    // Initial heading from the tilt-compensated magnetometer, any yaw, tilted.
    for (double yd : {-170.0, -45.0, 100.0, 179.0}) {
        fusion_t g;
        fusion_init(&g, &s);
        ImuSim sim5;
        Eigen::Quaterniond qy = euler_q(0.3, -0.2, yd * M_PI / 180);
        for (int i = 0; i < 300; i++) {
            fusion_sample_t x = sim5.sample(i, qy, Eigen::Vector3d::Zero());
            fusion_step(&g, &x);
        }
        fusion_euler_t e;
        fusion_get_euler(&g, &e);
        double dy = std::remainder(e.yaw - yd * M_PI / 180, 2 * M_PI) * 180 / M_PI;
        std::printf("initial yaw %.0f deg: estimate off by %.3f deg\n", yd, dy);
        CHECK(!(fusion_flags(&g) & FUSION_FLAG_INITIALISING));
        CHECK(std::fabs(dy) < 1.0);
    }
    // Declination (east positive): magnetic North 0.3 rad east of true
    // North; yaw comes out against true North, at start and while running.
    {
        fusion_settings_t sd = s;
        sd.mag_declination = 0.3f;
        fusion_t g;
        fusion_init(&g, &sd);
        ImuSim sim6;
        sim6.mag_e = Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitZ()) * sim6.mag_e;
        Eigen::Quaterniond qd = euler_q(0.1, 0.2, 1.0);
        for (int i = 0; i < 300; i++) {
            fusion_sample_t x = sim6.sample(i, qd, Eigen::Vector3d::Zero());
            fusion_step(&g, &x);
        }
        fusion_euler_t e;
        fusion_get_euler(&g, &e);
        CHECK_NEAR(e.yaw, 1.0, 1.0 * M_PI / 180);
        for (int i = 300; i < 3000; i++) {
            fusion_sample_t x = sim6.sample(i, qd, Eigen::Vector3d::Zero());
            fusion_step(&g, &x);
        }
        fusion_get_euler(&g, &e);
        CHECK_NEAR(e.yaw, 1.0, 1.0 * M_PI / 180);
    }
    // Deterministic: the same input gives the same bits.
    {
        fusion_t a, b;
        fusion_init(&a, &s);
        fusion_init(&b, &s);
        ImuSim sa, sb;
        for (int i = 0; i < 3000; i++) {
            Eigen::Vector3d w(0.2, -0.1, 0.4);
            fusion_sample_t x = sa.sample(i, q, w), y = sb.sample(i, q, w);
            fusion_step(&a, &x);
            fusion_step(&b, &y);
        }
        CHECK(std::memcmp(a.q, b.q, sizeof a.q) == 0 && std::memcmp(a.b, b.b, sizeof a.b) == 0);
    }
    // 6D mode: magnetometer never used.
    {
        fusion_settings_t s6 = s;
        s6.use_mag = 0;
        fusion_t g;
        fusion_init(&g, &s6);
        ImuSim sim4;
        uint32_t fl = 0;
        for (int i = 0; i < 2000; i++) {
            fusion_sample_t x = sim4.sample(i, q, Eigen::Vector3d::Zero());
            fl = fusion_step(&g, &x);
        }
        CHECK(fl & FUSION_FLAG_MAG_REJECTED);
        CHECK(tilt_err(g, roll, pitch) < 0.3);
    }
    return check_report("test_robust");
}
