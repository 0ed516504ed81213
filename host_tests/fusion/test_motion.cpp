/* SPDX-License-Identifier: Apache-2.0 */
// The fusion in motion (issue 12), on exact simulated kinematics
// (motion_sim.h), each target on a short run:
// - start in motion: a pendulum swinging +-60 deg at 0.5..1 Hz from the
//   first sample (the IMU on the pivot axis; and a vehicle body swinging
//   about its axle, the IMU 0.15 m above it, with odometry 0): inclination
//   within 1 deg after 2 s, 9D heading within 3 deg after 10 s, the drift
//   estimate within 3x the true drift throughout;
// - odometry: a vehicle accelerating, braking and turning all the time,
//   started in motion: inclination RMSE <= 0.3 deg in 6D, 0.4 in 9D with
//   wheel_v, at least 3x lower than without (the simulated rides' target:
//   host_tests/replay, replay.vehicle_rides);
// - a restart after a 0.2 s gap while riding, with wheel-speed noise;
// - slip and lift: wheel speed running away from the IMU is rejected within
//   100 ms of its error passing odo_tol, the pitch error stays <= 1 deg, and
//   the wheels are used again afterwards;
// - bad odometry (NaN, inf, huge, invalid) never reaches the state;
// - 6D under vigorous rotation with a 0.5 % gyro scale error: the drift
//   estimate stays within 1 mrad/s of the truth (it wandered to 5 without
//   drift_rate_max).
#include <cstring>
#include <vector>

#include "check.h"
#include "imu_sim.h"
#include "motion_sim.h"

namespace
{

struct StartResult {
    double t_inc = 0, t_head = 0, worst_b_ratio = 0;
};

// Runs a start in motion for `secs`; t_inc / t_head: from when on the
// inclination / heading error stays within 1 / 3 deg.
StartResult start_in_motion(MotionSim m, int use_mag, int odo, double secs)
{
    fusion_settings_t s;
    fusion_settings_default(&s);
    s.use_mag = (uint8_t)use_mag;
    if (odo) s.imu_height = (float)m.z_imu;
    fusion_t f;
    CHECK(fusion_init(&f, &s) == FUSION_OK);
    long last_inc = -1, last_head = -1, n = (long)(secs * m.rate);
    StartResult r;
    for (long k = 0; k < n; k++) {
        fusion_sample_t x = m.sample(k);
        if (odo) {
            x.wheel_v = (float)m.wheel_v(k / m.rate);
            x.wheel_v_valid = 1;
        }
        uint32_t fl = fusion_step(&f, &x);
        CHECK(!(fl & (FUSION_FLAG_FAULT | FUSION_FLAG_SAMPLE_REJECTED)));
        double inc, head;
        attitude_errors(f, m.attitude(k / m.rate), &inc, &head);
        if (inc > 1.0) last_inc = k;
        if (head > 3.0) last_head = k;
        float b[3];
        fusion_get_bias(&f, b);
        double bn = std::sqrt((double)b[0] * b[0] + (double)b[1] * b[1] + (double)b[2] * b[2]);
        r.worst_b_ratio = std::fmax(r.worst_b_ratio, bn / m.drift.norm());
        if (k == (long)(2.5 * m.rate)) CHECK(!(fl & FUSION_FLAG_INITIALISING)); // converged by then
    }
    r.t_inc = (last_inc + 1) / m.rate;
    r.t_head = (last_head + 1) / m.rate;
    return r;
}

double pitch_err_deg(const fusion_t &f, const MotionSim &m, double t)
{
    double inc, head;
    attitude_errors(f, m.attitude(t), &inc, &head);
    return inc;
}

// A vehicle riding: speed 3 m/s sin(2 pi 0.1 t) (accelerations up to 1.9
// m/s^2, braking), a steady 0.5 rad/s turn (centripetal up to 1.5 m/s^2),
// its body rocking 5 deg at 0.8 Hz about the axle, the IMU 0.15 m above it.
MotionSim ride()
{
    MotionSim m;
    m.amp = 5.0 * M_PI / 180;
    m.freq = 0.8;
    m.z_imu = 0.15;
    m.v_amp = 3.0;
    m.v_freq = 0.1;
    m.yaw_rate = 0.5;
    return m;
}

} // namespace

int main()
{
    // Start in motion.
    for (int vehicle = 0; vehicle < 2; vehicle++) {
        for (double freq : {0.5, 0.7, 1.0}) {
            for (double phase : {0.0, 1.0, M_PI / 2}) {
                for (int use_mag = 0; use_mag < 2; use_mag++) {
                    MotionSim m;
                    m.freq = freq;
                    m.phase = phase;
                    m.z_imu = vehicle ? 0.15 : 0.0;
                    StartResult r = start_in_motion(m, use_mag, vehicle, use_mag ? 12.0 : 6.0);
                    std::printf("start in motion, %s, %.1f Hz, phase %.2f, %dD: inclination <= 1 deg from %.2f s, "
                                "heading <= 3 deg from %.2f s, |drift| <= %.2fx true\n",
                                vehicle ? "vehicle body about its axle (odometry 0)" : "pendulum about the IMU", freq,
                                phase, use_mag ? 9 : 6, r.t_inc, use_mag ? r.t_head : -1.0, r.worst_b_ratio);
                    CHECK(r.t_inc <= 2.0);
                    if (use_mag) CHECK(r.t_head <= 10.0);
                    CHECK(r.worst_b_ratio <= 3.0);
                }
            }
        }
    }

    // Odometry: inclination RMSE from 3 s on, with and without wheel_v.
    for (int use_mag = 0; use_mag < 2; use_mag++) {
        double rmse[2];
        for (int odo = 0; odo < 2; odo++) {
            MotionSim m = ride();
            fusion_settings_t s;
            fusion_settings_default(&s);
            s.use_mag = (uint8_t)use_mag;
            s.imu_height = 0.15f;
            fusion_t f;
            fusion_init(&f, &s);
            double se = 0;
            long n = 0;
            for (long k = 0; k < (long)(25 * m.rate); k++) {
                fusion_sample_t x = m.sample(k);
                if (odo) {
                    x.wheel_v = (float)m.wheel_v(k / m.rate);
                    x.wheel_v_valid = 1;
                }
                uint32_t fl = fusion_step(&f, &x);
                if (odo && k > 10) CHECK(fl & FUSION_FLAG_ODO_USED);
                CHECK(!(fl & FUSION_FLAG_ODO_REJECTED));
                if (k >= (long)(3 * m.rate)) {
                    double e = pitch_err_deg(f, m, k / m.rate);
                    se += e * e;
                    n++;
                }
            }
            rmse[odo] = std::sqrt(se / (double)n);
        }
        std::printf("ride (accelerating, braking, turning), %dD: inclination RMSE %.3f deg with odometry, %.3f "
                    "without (%.1fx)\n",
                    use_mag ? 9 : 6, rmse[1], rmse[0], rmse[0] / rmse[1]);
        // (the target's 0.3 deg is for the simulated rides: replay.vehicle;
        // this synthetic ride turns at 0.5 rad/s throughout, starts moving)
        CHECK(rmse[1] <= (use_mag ? 0.4 : 0.3));
        CHECK(rmse[0] >= 3.0 * rmse[1]);
    }

    // Slip (one wheel spinning on ice for 1 s: half its excess rim speed
    // shows in wheel_v, ramping to 2 m/s in 0.1 s) and lift (free wheels
    // spinning up at 20 m/s^2 for 0.5 s, then coasting).
    for (int lift = 0; lift < 2; lift++) {
        MotionSim m = ride();
        fusion_settings_t s;
        fusion_settings_default(&s);
        s.imu_height = 0.15f;
        fusion_t f;
        fusion_init(&f, &s);
        const double t0 = 10.0;
        double first_over = -1, detected = -1, worst = 0, used_again = -1;
        for (long k = 0; k < (long)(16 * m.rate); k++) {
            double t = k / m.rate, u = t - t0, extra = 0;
            if (!lift && u >= 0 && u < 1.1) extra = 2.0 * std::fmin(1.0, u / 0.1) * (u < 1.0 ? 1.0 : (1.1 - u) / 0.1);
            if (lift && u >= 0) extra = u < 0.5 ? 10.0 * u * u : 2.5 + 10.0 * (u - 0.5) - 1.0 * (u - 0.5) * (u - 0.5);
            if (lift && u > 3.0) extra = 0; // set down (odometry right again)
            fusion_sample_t x = m.sample(k);
            x.wheel_v = (float)(m.wheel_v(t) + extra);
            x.wheel_v_valid = 1;
            uint32_t fl = fusion_step(&f, &x);
            if (first_over < 0 && std::fabs(extra) > s.odo_tol) first_over = t;
            if (detected < 0 && (fl & FUSION_FLAG_ODO_REJECTED)) detected = t;
            if (detected >= 0 && used_again < 0 && (fl & FUSION_FLAG_ODO_USED)) used_again = t;
            if (t > t0 - 1) worst = std::fmax(worst, pitch_err_deg(f, m, t));
        }
        std::printf("%s: wheel speed off by > odo_tol at %.3f s, rejected at %.3f s (%.0f ms), worst inclination "
                    "error %.3f deg, wheels used again at %.2f s\n",
                    lift ? "lift" : "slip", first_over, detected, (detected - first_over) * 1e3, worst, used_again);
        CHECK(detected >= first_over && detected - first_over <= 0.1);
        CHECK(worst <= 1.0);
        CHECK(used_again > detected && used_again < (lift ? t0 + 5.0 : t0 + 3.0));
    }

    // A restart after a 0.2 s gap while riding (a re-initialisation in
    // motion), with hall-like wheel-speed noise (2 % of the speed per
    // reading): inclination within 1 deg within 2 s of the gap, 9D heading
    // within 3 deg within 10 s, the drift estimate within 3x the truth. (The
    // noise of a differenced speed over the first few samples once tilted
    // the restart by 30 deg; and the rolling wheels once let a still-period
    // initialisation read the ride's pitch rate as drift.)
    for (int use_mag = 0; use_mag < 2; use_mag++) {
        MotionSim m = ride();
        std::mt19937 rng{9};
        std::normal_distribution<double> nz{0.0, 1.0};
        fusion_settings_t s;
        fusion_settings_default(&s);
        s.use_mag = (uint8_t)use_mag;
        s.imu_height = 0.15f;
        fusion_t f;
        fusion_init(&f, &s);
        const double tg = 10.0;
        long last_inc = -1, last_head = -1;
        double worst_b = 0;
        uint32_t fl_after = 0;
        for (long k = 0; k < (long)(22 * m.rate); k++) {
            double t = k / m.rate;
            fusion_sample_t x = m.sample(k);
            if (t >= tg && t < tg + 0.2) continue;
            double v = m.wheel_v(t);
            x.wheel_v = (float)(v * (1.0 + 0.02 * nz(rng)));
            x.wheel_v_valid = 1;
            uint32_t fl = fusion_step(&f, &x);
            if (t >= tg && t < tg + 0.21) fl_after |= fl;
            if (t < tg) continue;
            double inc, head;
            attitude_errors(f, m.attitude(t), &inc, &head);
            if (inc > 1.0) last_inc = k;
            if (head > 3.0) last_head = k;
            float b[3];
            fusion_get_bias(&f, b);
            worst_b = std::fmax(worst_b, std::sqrt((double)b[0] * b[0] + (double)b[1] * b[1] + (double)b[2] * b[2]) /
                                             m.drift.norm());
        }
        double t_inc = (last_inc + 1) / m.rate - (tg + 0.2), t_head = (last_head + 1) / m.rate - (tg + 0.2);
        std::printf("restart after a 0.2 s gap while riding, %dD: inclination within 1 deg after %.2f s, heading "
                    "within 3 deg after %.2f s, |drift| <= %.2fx true\n",
                    use_mag ? 9 : 6, t_inc, use_mag ? t_head : -1.0, worst_b);
        CHECK((fl_after & FUSION_FLAG_GAP) && (fl_after & FUSION_FLAG_INITIALISING));
        CHECK(t_inc <= 2.0);
        if (use_mag) CHECK(t_head <= 10.0);
        CHECK(worst_b <= 3.0);
    }

    // Bad odometry never reaches the state: an invalid sample's wheel_v is
    // never read (same bits as no odometry), NaN, inf and huge values are
    // no reading, and the state stays finite.
    {
        fusion_settings_t s;
        fusion_settings_default(&s);
        s.imu_height = 0.15f;
        fusion_t a, b, c;
        fusion_init(&a, &s);
        fusion_init(&b, &s);
        fusion_init(&c, &s);
        MotionSim m1 = ride(), m2 = ride(), m3 = ride();
        const float bad[] = {NAN, INFINITY, -INFINITY, 1e30f, -101.0f, 101.0f};
        for (long k = 0; k < 3000; k++) {
            fusion_sample_t x = m1.sample(k), y = m2.sample(k), z = m3.sample(k);
            y.wheel_v = bad[k % 6]; // valid 0: never read
            z.wheel_v = bad[k % 6];
            z.wheel_v_valid = 1; // "valid" garbage: treated as no reading
            fusion_step(&a, &x);
            fusion_step(&b, &y);
            uint32_t fl = fusion_step(&c, &z);
            CHECK(!(fl & (FUSION_FLAG_ODO_USED | FUSION_FLAG_ODO_REJECTED)));
        }
        CHECK(std::memcmp(a.q, b.q, sizeof a.q) == 0 && std::memcmp(a.b, b.b, sizeof a.b) == 0);
        CHECK(std::memcmp(a.q, c.q, sizeof a.q) == 0 && std::memcmp(a.b, c.b, sizeof a.b) == 0);
    }

    // 6D under vigorous rotation (|w| up to 15 rad/s, median 8 as in BROAD's
    // fast-rotation trials, for 20 s between rests) with a gyro scale error
    // of 0.5 %: with the default drift_rate_max the drift estimate stays
    // within 1 mrad/s of the truth through the rotation (it wanders without);
    // the ~6 deg of tilt the scale error leaves behind then moves it for a
    // while, and the rest observation brings it back.
    for (float rmax : {6.0f, 1000.0f}) {
        fusion_settings_t s;
        fusion_settings_default(&s);
        s.use_mag = 0;
        s.drift_rate_max = rmax;
        fusion_t f;
        fusion_init(&f, &s);
        ImuSim sim;
        sim.c2 = Eigen::Vector3d(0.003, -0.002, 0.004);
        Eigen::Quaterniond q = euler_q(0.1, -0.2, 0.3);
        double worst = 0, end = 0;
        const double dt = 1.0 / sim.rate;
        for (long k = 0; k < (long)(45 * sim.rate); k++) {
            double t = k * dt;
            Eigen::Vector3d w = Eigen::Vector3d::Zero();
            if (t >= 5 && t < 25) {
                double u = t - 5;
                w = Eigen::Vector3d(10 * std::sin(1.3 * u), 8 * std::sin(0.7 * u + 1), 7 * std::cos(1.9 * u));
            }
            fusion_sample_t x = sim.sample(k, q, w);
            for (int i = 0; i < 3; i++) x.gyr[i] += (float)(0.005 * w[i]); // scale error
            q = (q * Eigen::Quaterniond(
                         Eigen::AngleAxisd(w.norm() * dt, w.norm() > 0 ? w.normalized() : Eigen::Vector3d::UnitX())))
                    .normalized();
            fusion_step(&f, &x);
            float b[3];
            fusion_get_bias(&f, b);
            double e = Eigen::Vector3d(b[0] - sim.c2[0], b[1] - sim.c2[1], b[2] - sim.c2[2]).norm();
            if (t >= 5 && t < 26) worst = std::fmax(worst, e);
            end = e;
        }
        std::printf("6D, vigorous rotation, 0.5 %% scale error, drift_rate_max %g: drift estimate off by up to %.2f "
                    "mrad/s through the rotation, %.2f mrad/s 20 s after it\n",
                    (double)rmax, worst * 1e3, end * 1e3);
        if (rmax < 1000.0f) {
            CHECK(worst <= 1.0e-3);
            CHECK(end <= 1.5e-3);
        } else {
            CHECK(worst > 3.0e-3); // the wander the setting prevents
        }
    }
    return check_report("test_motion");
}
