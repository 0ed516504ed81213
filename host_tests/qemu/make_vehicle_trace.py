#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""make_vehicle_trace.py - a simulated two-wheeled vehicle IMU trace (CSV in
the BROAD column format: t_s, gyr_x..z rad/s, acc_x..z m/s^2, mag_x..z uT,
mag = nan where the magnetometer has no new sample).

  make_vehicle_trace.py OUT.csv [--seconds 8] [--rate 500] [--seed 4]

Kinematics (vehicle frame x forward, y left, z up; IMU 0.35 m above the
axle): R = Rz(yaw) Ry(pitch). Still and upright for 2 s (the filter's
initialisation), then balancing sway (2 deg at 1.3 Hz plus a 4 deg rider lean
step), forward speed ramps to 2.5 m/s and back, two turns of +-0.8 rad/s.
Sensors: gyro = body rate + drifting bias + white noise, quantised to the
ICM-20948's +-2000 dps LSB; accelerometer = specific force of the IMU point
(finite differences of its position) + 40 Hz wheel vibration while moving +
noise, quantised to the +-16 g LSB; magnetometer at 100 Hz: the Berlin field
(ENU 0, 19, -45 uT) in the body frame + a motor-current disturbance
proportional to the acceleration + noise. Two faults are injected: one NaN
gyro sample and one saturated accelerometer sample (both must be rejected
identically on host and MCU).
"""
import argparse
import numpy as np


def rot(yaw, pitch):
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    return rz @ ry


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--seed", type=int, default=4)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    n = int(a.seconds * a.rate)
    dt = 1.0 / a.rate
    t = np.arange(n) * dt
    move = np.clip((t - 2.0) / 0.5, 0.0, 1.0)                     # 0 while still
    deg = np.pi / 180.0
    pitch = move * (2.0 * deg * np.sin(2 * np.pi * 1.3 * (t - 2.0)) + 4.0 * deg * (t > 4.5))
    v = 2.5 * np.clip((t - 2.5) / 2.0, 0, 1) * np.clip((a.seconds - 0.5 - t) / 2.0, 0, 1)
    yaw_rate = 0.8 * ((t > 3.5) & (t < 4.5)) - 0.8 * ((t > 5.5) & (t < 6.3))
    yaw_rate = np.convolve(yaw_rate, np.ones(25) / 25, mode="same")  # smooth turns
    yaw = 0.3 + np.cumsum(yaw_rate) * dt
    pitch_rate = np.gradient(pitch, dt)
    # axle position, IMU position
    pos = np.zeros((n, 3))
    pos[:, 0] = np.cumsum(v * np.cos(yaw)) * dt
    pos[:, 1] = np.cumsum(v * np.sin(yaw)) * dt
    Rs = np.array([rot(y, p) for y, p in zip(yaw, pitch)])
    imu = pos + Rs @ np.array([0.0, 0.0, 0.35])
    acc_w = np.gradient(np.gradient(imu, dt, axis=0), dt, axis=0)
    f_w = acc_w + np.array([0.0, 0.0, 9.81])
    m_w = np.array([0.0, 19.0, -45.0])
    bias = np.array([0.004, -0.006, 0.003]) + np.cumsum(rng.normal(0, 2e-5, (n, 3)), axis=0)
    gyr = np.empty((n, 3))
    acc = np.empty((n, 3))
    mag = np.empty((n, 3))
    for k in range(n):
        R = Rs[k]
        # body rate of R = Rz(yaw) Ry(pitch): Ry^T (0,0,yaw') + (0,pitch',0)
        w = R[:, :].T @ np.array([0.0, 0.0, yaw_rate[k]]) + np.array([0.0, pitch_rate[k], 0.0])
        gyr[k] = w
        acc[k] = R.T @ f_w[k]
        mag[k] = R.T @ m_w
    vib = 0.4 * np.sin(2 * np.pi * 40.0 * t + 0.5)[:, None] * (v > 0.2)[:, None] * np.array([0.3, 0.2, 1.0])
    gyr = gyr + bias + rng.normal(0, 0.004, (n, 3))
    acc = acc + vib + rng.normal(0, 0.04, (n, 3))
    mag = mag + np.abs(np.gradient(v, dt))[:, None] * np.array([1.5, -0.8, 2.0]) + rng.normal(0, 0.3, (n, 3))
    glsb = 2000.0 / 32768.0 * deg
    alsb = 16.0 * 9.80665 / 32768.0
    gyr = np.round(gyr / glsb) * glsb
    acc = np.round(acc / alsb) * alsb
    mag = np.round(mag / 0.15) * 0.15
    gyr[int(5.0 * a.rate), 1] = np.nan
    acc[int(6.0 * a.rate), 2] = 32767 * alsb
    with open(a.out, "w") as f:
        f.write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n")
        for k in range(n):
            mg = ",".join("%.7g" % x for x in mag[k]) if k % 5 == 0 else "nan,nan,nan"
            f.write("%.8g,%s,%s,%s\n" % (t[k], ",".join("%.7g" % x for x in gyr[k]),
                                          ",".join("%.7g" % x for x in acc[k]), mg))


if __name__ == "__main__":
    main()
