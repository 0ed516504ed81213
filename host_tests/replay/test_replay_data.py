#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Real-data replay tests on the committed BROAD excerpts (label replay).

usage: test_replay_data.py BIN_DIR DATA_DIR CASE

  rmse_02, rmse_21  replay the excerpt in 9D and 6D and assert the BROAD RMSE
                    (tools/eval/broadeval.py, the formulas of
                    ../shared/broad/README.md) stays below THRESHOLDS.
  golden_02         the 9D replay output of the trial-02 excerpt must equal
                    golden/broad_02_slow_rotation_9d.csv.gz bit for bit
                    (regenerate with host_tests/replay/update-golden after an
                    intended change of behaviour).
"""
import gzip
import os
import sys

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "eval"))
import broadeval  # noqa: E402

BIN, DATA, CASE = sys.argv[1:4]
REPLAY = os.path.join(BIN, "upright-replay")

# RMSE limits in degrees over the moving samples of each excerpt, about
# 1.15x the values of the released defaults (phased Kalman period, b9a9389):
#   02: 9D incl 0.372, heading 0.851, 6D incl 0.372
#   21: 9D incl 1.888, heading 0.897, 6D incl 1.923
# A regression of 15 % in any of them fails; an intended change updates
# both the figures here and the golden (update-golden).
THRESHOLDS = {
    "02": {"file": "broad_02_slow_rotation_excerpt.csv.gz",
           "9d": {"inclination": 0.43, "heading": 0.98}, "6d": {"inclination": 0.43}},
    "21": {"file": "broad_21_fast_combined_excerpt.csv.gz",
           "9d": {"inclination": 2.17, "heading": 1.03}, "6d": {"inclination": 2.21}},
}
GOLDEN = {"02": ("broad_02_slow_rotation_excerpt.csv.gz", "broad_02_slow_rotation_9d.csv.gz", [])}


def rmse_case(trial):
    th = THRESHOLDS[trial]
    res = broadeval.evaluate(REPLAY, os.path.join(DATA, th["file"]), ("9d", "6d"))
    ok = True
    for mode in ("9d", "6d"):
        r = res[mode]
        check = r["moving_samples"] > 5000
        print(f"{trial} {mode}: " + ", ".join(f"{k} {v:.3f}" for k, v in r.items() if isinstance(v, float))
              + f" ({r['moving_samples']} moving samples, {r['moving_gt_nan']} without ground truth)")
        if not check:
            print(f"FAIL: too few moving samples ({r['moving_samples']})")
            ok = False
        for metric, limit in th[mode].items():
            v = r[metric]
            if not (v <= limit):  # NaN fails too
                print(f"FAIL: {trial} {mode} {metric} RMSE {v:.3f} deg > limit {limit} deg")
                ok = False
    return ok


def golden_case(trial):
    src, gold, opts = GOLDEN[trial]
    import subprocess
    p = subprocess.run([REPLAY, "--quiet", *opts, os.path.join(DATA, src)], stdout=subprocess.PIPE)
    if p.returncode != 0:
        print(f"FAIL: replay exit {p.returncode}")
        return False
    with gzip.open(os.path.join(HERE, "golden", gold), "rb") as f:
        want = f.read()
    got = p.stdout
    if got == want:
        print(f"golden {gold}: {len(want)} bytes identical")
        return True
    gl, wl = got.split(b"\n"), want.split(b"\n")
    diff = [i for i in range(min(len(gl), len(wl))) if gl[i] != wl[i]]
    print(f"FAIL: output differs from golden/{gold}: {len(gl)} vs {len(wl)} lines, "
          f"{len(diff)} lines differ")
    if diff:
        i = diff[0]
        print(f"  first difference at line {i + 1}:\n  got  {gl[i].decode()}\n  want {wl[i].decode()}")
    print("  if the change of behaviour is intended: host_tests/replay/update-golden")
    return False


if __name__ == "__main__":
    kind, trial = CASE.split("_", 1)
    ok = rmse_case(trial) if kind == "rmse" else golden_case(trial)
    sys.exit(0 if ok else 1)
