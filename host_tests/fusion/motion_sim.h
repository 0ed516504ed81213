/* SPDX-License-Identifier: Apache-2.0 */
// motion_sim.h — a body in motion for the fusion tests: a pendulum swinging
// about a horizontal pivot axis (the body's y axis) at a fixed heading, with
// the IMU at z_imu along body z from the pivot (negative: hanging below it;
// positive: above it, like a vehicle body pivoting about its axle), and
// optionally moving along its heading (an axle speed profile) and turning.
// Exact kinematics: the specific force is R^T (a_imu + g z_earth) with
// a_imu = a_axle + alpha x r + w x (w x r); gyro = body rate + drift + white
// noise; field = R^T m_earth + noise. The truth (attitude, drift) is for
// scoring only: the fusion gets the samples, and wheel_v when asked for.
#pragma once
#include <Eigen/Geometry>
#include <cmath>
#include <random>

extern "C" {
#include "fusion.h"
}

struct MotionSim {
    std::mt19937 rng{5};
    std::normal_distribution<double> n{0.0, 1.0};
    double rate = 500.0, g = 9.81;
    double gyr_sigma = 0.004, acc_sigma = 0.03, mag_sigma = 0.4;
    Eigen::Vector3d drift{0.004, -0.003, 0.006}; // rad/s, constant
    Eigen::Vector3d mag_e{0.0, 20.0, -44.0};     // ENU, uT
    // pendulum: theta(t) = amp sin(2 pi f t + phase)
    double amp = 60.0 * M_PI / 180.0, freq = 0.7, phase = 0.0;
    double z_imu = 0.0; // IMU position along body z from the pivot [m]
    double yaw0 = 0.7;  // heading [rad]
    // axle motion along the heading: v(t) = v_amp sin(2 pi v_freq t), and a yaw rate
    double v_amp = 0.0, v_freq = 0.1, yaw_rate = 0.0;

    double theta(double t) const
    {
        return amp * std::sin(2 * M_PI * freq * t + phase);
    }
    double yaw(double t) const
    {
        return yaw0 + yaw_rate * t;
    }
    Eigen::Quaterniond attitude(double t) const
    {
        return Eigen::AngleAxisd(yaw(t), Eigen::Vector3d::UnitZ()) *
               Eigen::AngleAxisd(theta(t), Eigen::Vector3d::UnitY());
    }
    double wheel_v(double t) const
    {
        return v_amp * std::sin(2 * M_PI * v_freq * t);
    }

    // the IMU's offset from the axle/pivot in the earth frame
    Eigen::Vector3d lever(double t) const
    {
        return attitude(t) * Eigen::Vector3d(0, 0, z_imu);
    }

    fusion_sample_t sample(long k)
    {
        const double t = k / rate, w = 2 * M_PI * freq;
        const double thd = amp * w * std::cos(w * t + phase);
        const Eigen::Quaterniond q = attitude(t);
        const Eigen::Matrix3d R = q.toRotationMatrix();
        // body rate: the pitch rate about body y plus the heading's rate about earth z
        const Eigen::Vector3d wb = Eigen::Vector3d(0, thd, 0) + R.transpose() * Eigen::Vector3d(0, 0, yaw_rate);
        // axle: v along the heading, d/dt (v h) = v' h + v yaw_rate h_left; the lever arm's
        // acceleration by central differences (double: errors ~1e-7 m/s^2)
        const double vw = 2 * M_PI * v_freq, v = wheel_v(t), vd = v_amp * vw * std::cos(vw * t);
        const Eigen::Vector3d h(std::cos(yaw(t)), std::sin(yaw(t)), 0), hl(-std::sin(yaw(t)), std::cos(yaw(t)), 0);
        const double e = 1e-4;
        const Eigen::Vector3d a = vd * h + v * yaw_rate * hl + (lever(t + e) - 2 * lever(t) + lever(t - e)) / (e * e);
        const Eigen::Vector3d f = R.transpose() * (a + Eigen::Vector3d(0, 0, g));
        const Eigen::Vector3d gyr = wb + drift, mag = R.transpose() * mag_e;
        fusion_sample_t s{};
        s.t_us = (uint32_t)std::llround(t * 1e6);
        for (int i = 0; i < 3; i++) {
            s.gyr[i] = (float)(gyr[i] + gyr_sigma * n(rng));
            s.acc[i] = (float)(f[i] + acc_sigma * n(rng));
            s.mag[i] = (float)(mag[i] + mag_sigma * n(rng));
        }
        s.mag_valid = 1;
        return s;
    }
};

// Inclination and heading error [deg] of a fusion attitude against the
// truth (the BROAD metric's decomposition of q_est q_true^-1).
static inline void attitude_errors(const fusion_t &f, const Eigen::Quaterniond &qt, double *inc, double *head)
{
    float q[4];
    fusion_get_quat(&f, q);
    Eigen::Quaterniond qe(q[0], q[1], q[2], q[3]);
    Eigen::Quaterniond d = (qe.normalized() * qt.conjugate()).normalized();
    double w = d.w(), z = d.z();
    *inc = 2 * std::acos(std::fmin(1.0, std::sqrt(w * w + z * z))) * 180 / M_PI;
    *head = 2 * std::atan(std::fabs(z / w)) * 180 / M_PI;
}
