#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Replay tests of the vehicle targets (issue 12) on shorter runs than
tools/bench/vehicle-bench, with its code (the same traces and scoring):

usage: test_vehicle.py UPRIGHT_REPLAY UPRIGHT_SIM TMP_DIR CASE

  rides   simulated closed-loop rides (one seed): mean inclination RMSE with
          the wheel speed <= 0.3 deg, 9D and 6D, at least 3x lower than with
          --no-odometry;
  start   a body swinging +-60 deg at 0.7 Hz from the first sample (about
          the IMU; about a vehicle's axle with wheel_v 0) and a restart after
          a 0.2 s gap while riding: inclination within 1 deg within 2 s, 9D
          heading within 3 deg within 10 s, drift estimate within 3x the true
          drift;
  slip    a wheel spinning for 1 s and a lift: ODO_REJECTED within 100 ms of
          the wheel speed's error passing odo_tol, inclination error <= 1 deg.
"""
import importlib.machinery
import importlib.util
import math
import os
import sys

REPLAY, SIM, TMP, CASE = sys.argv[1:5]
_bench = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "bench", "vehicle-bench")
_loader = importlib.machinery.SourceFileLoader("vehicle_bench", _bench)
_spec = importlib.util.spec_from_loader("vehicle_bench", _loader)
vb = importlib.util.module_from_spec(_spec)
_loader.exec_module(vb)

failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


def sim_traces():
    d = os.path.join(TMP, "seed1")
    if not os.path.exists(os.path.join(d, "pickup_tilt.csv")):
        vb.rides(REPLAY, SIM, TMP, 1)
    return d


def case_rides():
    f = vb.rides(REPLAY, SIM, TMP, 1)
    for m in ("9", "6"):
        w, wo = f["ride" + m], f["ride" + m + "_none"]
        check(w <= 0.3, f"{m}D: mean inclination RMSE with odometry {w:.3f} <= 0.3 deg")
        check(wo >= 3 * w, f"{m}D: without odometry {wo:.3f} >= 3x with ({w:.3f})")


def case_start():
    for z, odo in ((0.0, False), (0.15, True)):
        tr = os.path.join(TMP, "pend.csv")
        cols = vb.pendulum(tr, 0.7, 1.0, z, odo)
        t = cols["t_s"]
        for six in (True, False):
            out = vb.replay(REPLAY, tr, six, ["--imu-height", "%.2f" % z] if odo else [])
            inc, head = vb.err_series(cols, out)
            what = "IMU at %.2f m from the pivot%s, %dD" % (z, ", wheel_v 0" if odo else "", 6 if six else 9)
            ti = vb.settle_time(t, inc, 1.0)
            check(ti <= 2.0, f"{what}: inclination within 1 deg after {ti:.2f} s (<= 2 s)")
            if not six:
                th = vb.settle_time(t, head, 3.0)
                check(th <= 10.0, f"{what}: heading within 3 deg after {th:.2f} s (<= 10 s)")
            br = vb.drift_ratio(cols, out, t >= 0)
            check(br <= 3.0, f"{what}: drift estimate <= {br:.2f}x the true drift (<= 3)")
    g = vb.gap_restart(REPLAY, TMP, sim_traces())
    check(max(g["inc6"], g["inc9"]) <= 2.0, f"gap restart: inclination within 1 deg after {g['inc9']:.2f} s")
    check(g["head"] <= 10.0, f"gap restart: heading within 3 deg after {g['head']:.2f} s")
    check(g["b"] <= 3.0, f"gap restart: drift estimate <= {g['b']:.2f}x the true drift")


def case_slip():
    w = vb.slip_lift(REPLAY, TMP, sim_traces())
    check(w["det"] <= 100.0 and math.isfinite(w["det"]), f"slip and lift rejected within {w['det']:.0f} ms (<= 100)")
    check(w["err"] <= 1.0, f"inclination error through slip and lift {w['err']:.2f} deg (<= 1)")


if __name__ == "__main__":
    os.makedirs(TMP, exist_ok=True)
    {"rides": case_rides, "start": case_start, "slip": case_slip}[CASE]()
    print("FAIL" if failures else "OK")
    sys.exit(1 if failures else 0)
