/* SPDX-License-Identifier: Apache-2.0 */
// imu_sim.h — a small IMU model for the fusion tests: a body at a fixed or
// slowly moving attitude, gravity and the earth field seen in the body
// frame, white noise, and the paper's gyro drift model (eq. 17).
#pragma once
#include <Eigen/Geometry>
#include <random>

extern "C" {
#include "fusion.h"
}

struct ImuSim {
    std::mt19937 rng{11};
    std::normal_distribution<double> n{0.0, 1.0};
    double g = 9.81, gyr_sigma = 0.003, acc_sigma = 0.03, mag_sigma = 0.4;
    Eigen::Vector3d c1{0.0, 0.0, 0.0}, c2{0.0, 0.0, 0.0}, tau{30.0, 30.0, 30.0};
    Eigen::Vector3d mag_e{0.0, 15.0, -40.0}; // ENU, uT
    double rate = 500.0;

    Eigen::Vector3d drift(double t) const
    {
        Eigen::Vector3d e;
        for (int i = 0; i < 3; i++) e[i] = c1[i] * (1.0 - std::exp(-t / tau[i])) + c2[i];
        return e;
    }
    // Sample k of a body with attitude q (body to earth) and body rate w.
    fusion_sample_t sample(long k, const Eigen::Quaterniond &q, const Eigen::Vector3d &w)
    {
        double t = k / rate;
        fusion_sample_t s{};
        s.t_us = (uint32_t)std::llround(t * 1e6);
        Eigen::Vector3d gyr = w + drift(t), acc = q.conjugate() * Eigen::Vector3d(0, 0, g), mag = q.conjugate() * mag_e;
        for (int i = 0; i < 3; i++) {
            s.gyr[i] = (float)(gyr[i] + gyr_sigma * n(rng));
            s.acc[i] = (float)(acc[i] + acc_sigma * n(rng));
            s.mag[i] = (float)(mag[i] + mag_sigma * n(rng));
        }
        s.mag_valid = 1;
        return s;
    }
};

static inline Eigen::Quaterniond euler_q(double roll, double pitch, double yaw)
{
    using A = Eigen::AngleAxisd;
    return A(yaw, Eigen::Vector3d::UnitZ()) * A(pitch, Eigen::Vector3d::UnitY()) * A(roll, Eigen::Vector3d::UnitX());
}
