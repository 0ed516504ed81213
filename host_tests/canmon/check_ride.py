#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""A ride recorded over CAN replays through the core.

Synthesises a 500 Hz IMU trace of a rocking, turning vehicle, sends it
through the raw-IMU telemetry frames (ride_to_can -> candump log), decodes
the log with upright-canmon --to-trace, runs upright-replay on the original
and on the CAN trace and compares the attitudes row by row. The difference
is the frames' quantisation (gyro 0.001 rad/s, acc 0.005 m/s^2, mag 0.02 uT).

usage: check_ride.py CANMON RIDE_TO_CAN UPRIGHT_REPLAY WORKDIR
"""
import csv
import math
import os
import random
import subprocess
import sys

canmon, ride_to_can, replay, work = sys.argv[1:5]
os.makedirs(work, exist_ok=True)
orig = os.path.join(work, "orig.csv")
rate, secs = 500, 30.0
rng = random.Random(7)
with open(orig, "w") as f:
    f.write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n")
    yaw = 0.0
    for k in range(int(rate * secs)):
        t = k / rate
        still = t < 3.0
        th = 0.0 if still else 0.15 * math.sin(1.3 * (t - 3.0))       # pitch
        thd = 0.0 if still else 0.15 * 1.3 * math.cos(1.3 * (t - 3.0))
        wz = 0.0 if still else 0.3 * math.sin(0.2 * (t - 3.0))
        yaw += wz / rate
        g = 9.81
        # body frame: pitch about y; gravity specific force rotated into the body
        ax, ay, az = -g * math.sin(th), 0.0, g * math.cos(th)
        # horizontal field 20 uT north, 40 uT down, rotated by yaw then pitch
        mn, md = 20.0, -40.0
        ex, ey = -mn * math.sin(-yaw), mn * math.cos(-yaw)
        mx = ex * math.cos(th) - md * math.sin(th)
        my = ey
        mz = ex * math.sin(th) + md * math.cos(th)
        # a real IMU's noise (a noise-free trace is a stuck sensor to the fusion)
        n = [rng.gauss(0.0, 1.0) for _ in range(9)]
        gx, gy, gz = 0.003 * n[0], thd + 0.003 * n[1], wz + 0.003 * n[2]
        ax, ay, az = ax + 0.02 * n[3], ay + 0.02 * n[4], az + 0.02 * n[5]
        mx, my, mz = mx + 0.1 * n[6], my + 0.1 * n[7], mz + 0.1 * n[8]
        f.write(f"{t:.6f},{gx:.6f},{gy:.6f},{gz:.6f},{ax:.6f},{ay:.6f},{az:.6f},{mx:.4f},{my:.4f},{mz:.4f}\n")


def run(args):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        print(" ".join(args), "->", p.returncode, p.stdout[-1500:], p.stderr[-1500:])
        sys.exit(1)
    return p


log = os.path.join(work, "ride.log")
trace = os.path.join(work, "can_trace.csv")
run([ride_to_can, orig, log, str(rate)])
p = run([canmon, "--replay", log, "--to-trace", trace])
summ = [l for l in p.stdout.splitlines() if l.startswith("canmon: frames=")][0]
print(summ)
a = os.path.join(work, "fused_orig.csv")
b = os.path.join(work, "fused_can.csv")
run([replay, "--quiet", "--rate", str(rate), orig, "-o", a])
run([replay, "--quiet", "--rate", str(rate), trace, "-o", b])
ra = list(csv.DictReader(open(a)))
rb = list(csv.DictReader(open(b)))
fails = 0
if len(ra) != len(rb) or len(ra) != int(rate * secs):
    print(f"FAIL: rows: original {len(ra)}, over CAN {len(rb)}, expected {int(rate * secs)}")
    sys.exit(1)
worst = {"roll_deg": 0.0, "pitch_deg": 0.0, "yaw_deg": 0.0}
for x, y in zip(ra, rb):
    for k in worst:
        d = abs(float(x[k]) - float(y[k]))
        if k == "yaw_deg":
            d = min(d, 360.0 - d)
        worst[k] = max(worst[k], d)
pitch_amp = max(abs(float(x["pitch_deg"])) for x in ra)
print(f"ride over CAN: {len(rb)} samples, max |difference| roll {worst['roll_deg']:.4f} deg, "
      f"pitch {worst['pitch_deg']:.4f} deg, yaw {worst['yaw_deg']:.4f} deg (pitch amplitude {pitch_amp:.2f} deg)")
if pitch_amp < 5.0:
    print("FAIL: the synthetic ride does not rock (fusion output flat?)")
    fails += 1
if worst["roll_deg"] > 0.2 or worst["pitch_deg"] > 0.2 or worst["yaw_deg"] > 1.0:
    print("FAIL: the trace recorded over CAN does not replay like the original")
    fails += 1
print("OK" if not fails else "FAIL")
sys.exit(1 if fails else 0)
