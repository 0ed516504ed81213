#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Unit test of the BROAD error metric in tools/eval/broadeval.py (label unit).

Checks the error decomposition on rotations whose errors are known in closed
form, nanmean semantics (NaN ground truth left out, only moving = 1 counted),
and invariance of the inclination error to a heading offset of the estimate.
"""
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "eval"))
import broadeval  # noqa: E402

fails = []


def check(c, what):
    if not c:
        fails.append(what)
        print("FAIL:", what)


def axis_angle(axis, deg):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    h = math.radians(deg) / 2
    return np.concatenate([[math.cos(h)], math.sin(h) * a])


def err_deg(q_est, q_gt):
    e = broadeval.errors(np.atleast_2d(q_est), np.atleast_2d(q_gt))
    return [math.degrees(float(x[0])) for x in e]


rng = np.random.default_rng(1)
for _ in range(50):
    q_gt = broadeval.normalise(rng.normal(size=4))
    # pure heading error (about earth z): q_est = q_z (x) q_gt
    d = rng.uniform(-170, 170)
    tot, head, inc = err_deg(broadeval.quat_mul(axis_angle([0, 0, 1], d), q_gt), q_gt)
    check(abs(tot - abs(d)) < 1e-6 and abs(head - abs(d)) < 1e-6 and inc < 1e-5,
          f"heading-only error {d:.3f}: got {tot:.6f} {head:.6f} {inc:.6f}")
    # pure tilt error about a horizontal earth axis
    t = rng.uniform(-170, 170)
    ang = rng.uniform(0, 2 * math.pi)
    tot, head, inc = err_deg(broadeval.quat_mul(axis_angle([math.cos(ang), math.sin(ang), 0], t), q_gt), q_gt)
    check(abs(tot - abs(t)) < 1e-6 and head < 1e-5 and abs(inc - abs(t)) < 1e-6,
          f"tilt-only error {t:.3f}: got {tot:.6f} {head:.6f} {inc:.6f}")
    # heading offset of the estimate's earth frame leaves inclination unchanged
    q_est = broadeval.quat_mul(axis_angle([1, 0, 0], 3.0), q_gt)
    inc0 = err_deg(q_est, q_gt)[2]
    inc1 = err_deg(broadeval.quat_mul(axis_angle([0, 0, 1], rng.uniform(-180, 180)), q_est), q_gt)[2]
    check(abs(inc0 - inc1) < 1e-6 and abs(inc0 - 3.0) < 1e-6, f"inclination heading-invariant {inc0} {inc1}")
    # sign of the quaternion does not matter
    tot2 = err_deg(-q_est, q_gt)[0]
    check(abs(tot2 - 3.0) < 1e-6, f"q and -q same error {tot2}")

# RMSE with nanmean semantics over moving samples only
n = 10
trace = {"gt_qw": np.ones(n), "gt_qx": np.zeros(n), "gt_qy": np.zeros(n), "gt_qz": np.zeros(n),
         "moving": np.array([0, 1, 1, 1, 1, 0, 1, 1, 0, 0], float)}
errs = [50, 1, 2, 3, 4, 60, 5, 6, 70, 80]  # tilt errors [deg] about x
qs = np.array([axis_angle([1, 0, 0], e) for e in errs])
out = {"qw": qs[:, 0], "qx": qs[:, 1], "qy": qs[:, 2], "qz": qs[:, 3]}
trace["gt_qw"][3] = np.nan  # sample with error 3 drops out
m = broadeval.metrics(trace, out)
want = math.sqrt((1 + 4 + 16 + 25 + 36) / 5)
check(abs(m["inclination"] - want) < 1e-9 and abs(m["total"] - want) < 1e-9 and m["heading"] < 1e-9,
      f"RMSE over moving, NaN left out: {m} want {want}")
check(m["moving_samples"] == 6 and m["moving_gt_nan"] == 1, f"counts {m}")
try:
    broadeval.metrics(trace, {k: v[:5] for k, v in out.items()})
    check(False, "row count mismatch refused")
except ValueError:
    pass

if fails:
    print(f"{len(fails)} check(s) failed")
    sys.exit(1)
print("broad metric: ok")
