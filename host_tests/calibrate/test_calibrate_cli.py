#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""upright-calibrate and upright-calsynth from the command line (label replay).

usage: test_calibrate_cli.py BIN_DIR DATA_DIR TMP_DIR CASE

  drift_synth      a 15 min still trace at 200 Hz (ICM-20948 noise, eq. 17 with
                   T = 90, 150, 200 s): stdout has one 'x|y|z C1 C2 T sC1 sC2 sT'
                   line per axis; C1, C2 within 2 %, T within 5 %, each within 3
                   of its sigmas; the -o file holds the same values and
                   upright-replay --params accepts it
  static_attitude  that fit (earth rate subtracted) on a second 10 min trace
                   replayed with --params: roll/pitch error <= 0.1 deg, and the
                   default model's error beside it larger
  drift_nan        a NaN gyro sample: exit 2, 'FILE:LINE: gyr_y is nan'
  drift_refuse     a moving trace (exit 3, 'moving'), a 12 s one (exit 3,
                   'too short'), --latitude without magnetometer (exit 2)
  cli              bad options, values, files: exit 2 with the reason, no
                   output file left behind
  imu_synth        18 positions + tumble: acc norm residual <= 0.01 g, field
                   norm spread <= 1 %, every cal.* near the generator's truth,
                   stdout lines = the file's entries
  imu_six          6 positions: offset + scale only (misalignment needs 9)
  imu_refuse       too short, moving, too few orientations, too little
                   magnetometer coverage (field on a plane): exit 3 and the reason
  broad_excerpt    the BROAD rest excerpt (host_tests/data: trial 07's first and
                   last 20 s): the --still-only drift fit over both (a constant:
                   no settling in 3 minutes), its gyro bias equal to the figures
                   kept here and within 2 sigma of the full trial's; ARW
  replay_params    upright-replay --params: a bad file names FILE:LINE, exit 2
  sim_params       upright-sim --params (label sim): the file reaches the
                   firmware's configuration; a bad file stops before any run
"""
import math
import os
import shutil
import subprocess
import sys

BIN, DATA, TMP, CASE = sys.argv[1:5]
os.makedirs(TMP, exist_ok=True)
FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)
    return cond


def run(*args, env=None):
    p = subprocess.run([os.path.join(BIN, args[0])] + list(args[1:]), stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, env=env)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


def synth(name, *args):
    path = os.path.join(TMP, name)
    rc, _, err = run("upright-calsynth", *args, "-o", path)
    assert rc == 0, err
    return path


def read_params(path):
    vals = {}
    with open(path) as f:
        for line in f:
            line = line.split("#")[0].strip()
            if not line or line.startswith("upright-params"):
                continue
            name, rest = line.split("=")
            vals[name.strip()] = (float(rest.split()[0]), rest.split()[1] if len(rest.split()) > 1 else "")
    return vals


def drift_lines(out):
    lines = [l.split() for l in out.strip().splitlines()]
    check(len(lines) == 3 and [l[0] for l in lines] == ["x", "y", "z"] and all(len(l) == 7 for l in lines),
          f"three 'axis C1 C2 T sC1 sC2 sT' lines: {out!r}")
    return {l[0]: [float(v) for v in l[1:]] for l in lines}


TRUE = {"x": (8e-3, 6e-3, 90.0), "y": (-9e-3, 7e-3, 150.0), "z": (1e-2, -6e-3, 200.0)}
SYN = ["--c1", "8e-3,-9e-3,1e-2", "--c2", "6e-3,7e-3,-6e-3", "--tau", "90,150,200", "--rate", "200"]


def case_drift_synth():
    tr = synth("still.csv", "still", "--duration", "900", "--seed", "11", *SYN)
    par = os.path.join(TMP, "fit.params")
    rc, out, err = run("upright-calibrate", "drift", tr, "--latitude", "52.5", "-o", par)
    print(err)
    check(rc == 0, f"exit 0, got {rc}")
    fit = drift_lines(out)
    for ax, (c1, c2, tau) in TRUE.items():
        f = fit[ax]
        rel = [abs(f[0] / c1 - 1), abs(f[1] / c2 - 1), abs(f[2] / tau - 1)]
        pull = [abs(f[0] - c1) / f[3], abs(f[1] - c2) / f[4], abs(f[2] - tau) / f[5]]
        print(f"{ax}: relative errors C1 {100 * rel[0]:.2f} % C2 {100 * rel[1]:.2f} % T {100 * rel[2]:.2f} %; "
              f"|error| / sigma {pull[0]:.2f} {pull[1]:.2f} {pull[2]:.2f}")
        check(rel[0] <= 0.02 and rel[1] <= 0.02 and rel[2] <= 0.05, f"{ax}: C1, C2 within 2 %, T within 5 %")
        check(max(pull) <= 3.0, f"{ax}: within 3 sigma")
    p = read_params(par)
    for ax in "xyz":
        for k, name in enumerate(["drift_c1", "drift_c2", "drift_tau_s"]):
            v, unit = p[f"fusion.{name}_{ax}"]
            check(abs(v - fit[ax][k]) <= 1e-6 * abs(fit[ax][k]), f"file {name}_{ax} {v} = stdout {fit[ax][k]}")
            check(unit == ("s" if k == 2 else "rad/s"), f"unit of {name}_{ax}: {unit}")
    rc, _, err = run("upright-replay", "--quiet", "--params", par, tr, "-o", os.path.join(TMP, "r.csv"))
    check(rc == 0, f"upright-replay --params accepts the file: {err}")
    check(not os.path.exists(par + ".tmp"), "no temporary file left")


def attitude_error(trace, out):
    import numpy as np
    tr = np.genfromtxt(trace, delimiter=",", names=True)
    o = np.genfromtxt(out, delimiter=",", names=True)
    w, x, y, z = tr["gt_qw"], tr["gt_qx"], tr["gt_qy"], tr["gt_qz"]
    roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
    ok = (o["flags"].astype(int) & 1) == 0
    return max(np.abs(o["roll_deg"] - roll)[ok].max(), np.abs(o["pitch_deg"] - pitch)[ok].max())


def case_static_attitude():
    fit_tr = synth("fit.csv", "still", "--duration", "900", "--seed", "11", *SYN)
    par = os.path.join(TMP, "fit.params")
    rc, _, err = run("upright-calibrate", "drift", fit_tr, "--latitude", "52.5", "-q", "-o", par)
    check(rc == 0, f"fit: {err}")
    test_tr = synth("test.csv", "still", "--duration", "600", "--seed", "12", *SYN)
    res = {}
    for label, extra in (("default model", []), ("fitted model", ["--params", par])):
        out = os.path.join(TMP, "replay.csv")
        rc, _, err = run("upright-replay", "--quiet", *extra, test_tr, "-o", out)
        check(rc == 0, err)
        res[label] = attitude_error(test_tr, out)
        print(f"static attitude over 10 min, {label}: max |roll/pitch error| {res[label]:.3f} deg")
    check(res["fitted model"] <= 0.1, "fitted model <= 0.1 deg")
    check(res["default model"] > 1.5 * res["fitted model"], "the default model is clearly worse")


def case_drift_nan():
    tr = synth("still.csv", "still", "--duration", "60", "--seed", "3", "--rate", "100")
    with open(tr) as f:
        lines = f.read().splitlines()
    cols = lines[1000].split(",")
    cols[2] = "nan"
    lines[1000] = ",".join(cols)
    bad = os.path.join(TMP, "nan.csv")
    with open(bad, "w") as f:
        f.write("\n".join(lines) + "\n")
    par = os.path.join(TMP, "nan.params")
    rc, out, err = run("upright-calibrate", "drift", bad, "-o", par)
    print(err.strip())
    check(rc == 2, f"exit 2, got {rc}")
    check(f"{bad}:1001: gyr_y is nan" in err, "message names FILE:LINE and the column")
    check(out == "" and not os.path.exists(par) and not os.path.exists(par + ".tmp"), "no output")
    cols[2] = "inf"
    lines[1000] = ",".join(cols)
    with open(bad, "w") as f:
        f.write("\n".join(lines) + "\n")
    rc, _, err = run("upright-calibrate", "imu", bad)
    check(rc == 2 and f"{bad}:1001: gyr_y is inf" in err, f"imu: inf refused too: {err}")


def case_drift_refuse():
    mov = synth("imu.csv", "imu", "--positions", "6", "--tumble", "5")
    rc, out, err = run("upright-calibrate", "drift", mov)
    print(err.strip().splitlines()[-1])
    check(rc == 3 and "refused: moving" in err and out == "", f"moving: exit 3, got {rc}")
    rc, out, err = run("upright-calibrate", "drift", mov, "--still-only")
    print(err.strip().splitlines()[-1])
    check(rc in (0, 3), "--still-only runs or refuses cleanly")
    short = synth("short.csv", "still", "--duration", "12")
    rc, out, err = run("upright-calibrate", "drift", short)
    check(rc == 3 and "too short" in err, f"short: exit 3 'too short', got {rc}: {err}")
    nomag = os.path.join(TMP, "nomag.csv")
    with open(synth("still.csv", "still", "--duration", "30", "--rate", "100")) as f, open(nomag, "w") as g:
        for line in f:
            g.write(",".join(line.strip().split(",")[:7]) + "\n")
    rc, out, err = run("upright-calibrate", "drift", nomag, "--latitude", "50")
    check(rc == 2 and "--latitude needs magnetometer" in err, f"--latitude without mag: {rc} {err}")
    rc, out, err = run("upright-calibrate", "drift", nomag)
    check(rc == 0 and len(out.splitlines()) == 3, f"without mag it fits: {rc} {err}")


def case_cli():
    tr = synth("still.csv", "still", "--duration", "30", "--rate", "100")
    par = os.path.join(TMP, "x.params")
    for args, words in [
        ([], "usage"),
        (["fit", tr], "unknown command 'fit'"),
        (["drift"], "no TRACE given"),
        (["drift", tr, tr], "more than one TRACE"),
        (["drift", tr, "--bogus"], "unknown option '--bogus'"),
        (["drift", tr, "--block"], "--block needs a value"),
        (["drift", tr, "--block", "0"], "--block: bad value '0'"),
        (["drift", tr, "--block", "1s"], "--block: bad value '1s'"),
        (["drift", tr, "--latitude", "91"], "--latitude: bad value"),
        (["drift", tr, "--latitude", "nan"], "--latitude: bad value"),
        (["drift", tr, "--gravity", "9.8"], "--gravity is not an option of 'drift'"),
        (["imu", tr, "--block", "2"], "--block is not an option of 'imu'"),
        (["imu", tr, "--min-orientations", "3"], "--min-orientations: bad value"),
        (["drift", os.path.join(TMP, "missing.csv")], "cannot open"),
        (["drift", tr, "--params", os.path.join(TMP, "missing.params")], "cannot open"),
        (["drift", tr, "-o", os.path.join(TMP, "no/such/dir/x.params")], "cannot create"),
    ]:
        rc, out, err = run("upright-calibrate", *args)
        expect = 1 if "cannot create" in words else 2
        check(rc == expect and words in err, f"{args}: exit {expect} and '{words}', got {rc}: {err.strip()[:200]}")
    with open(os.path.join(TMP, "bad.params"), "w") as f:
        f.write("upright-params 1\ncal.gyr_bias_x = 0.1 deg/s\n")
    rc, out, err = run("upright-calibrate", "drift", tr, "--params", os.path.join(TMP, "bad.params"))
    check(rc == 2 and "bad.params:2: cal.gyr_bias_x: unit 'deg/s', expected 'rad/s'" in err, f"bad params: {err}")
    with open(os.path.join(TMP, "empty.csv"), "w") as f:
        f.write("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n")
    rc, out, err = run("upright-calibrate", "drift", os.path.join(TMP, "empty.csv"), "-o", par)
    check(rc == 2 and "empty.csv:2: no data rows" in err and not os.path.exists(par), f"header only: {rc} {err}")
    # a long, odd output path: the file written still parses (comments wrapped, control bytes as '?')
    odd = os.path.join(TMP, "d" * 150 + "\x01 x")
    os.makedirs(odd, exist_ok=True)
    tr2 = os.path.join(odd, "t\tr.csv")
    shutil.copy(tr, tr2)
    p2 = os.path.join(odd, "fit.params")
    rc, out, err = run("upright-calibrate", "drift", tr2, "-q", "-o", p2, "--block", "0.5")
    check(rc == 0, f"odd path: {rc} {err}")
    rc, out, err = run("upright-replay", "--quiet", "--params", p2, tr, "-o", os.path.join(TMP, "r.csv"))
    check(rc == 0, f"the file written for an odd path parses: {err}")
    check(all(len(l) <= 201 for l in open(p2, "rb").read().split(b"\n")), "lines <= 200 bytes")
    rc, out, err = run("upright-calibrate", "drift", tr, "-o", tr)
    check(rc == 2 and "refusing to overwrite" in err and os.path.getsize(tr) > 1000, f"-o TRACE: {rc} {err}")
    stuck = os.path.join(TMP, "stuck.csv")
    with open(tr) as f, open(stuck, "w") as g:
        g.write(f.readline())
        for line in f:
            c = line.split(",")
            c[3] = "0.0125"
            g.write(",".join(c))
    rc, out, err = run("upright-calibrate", "drift", stuck)
    check(rc == 3 and "refused: stuck: gyro axis z" in err, f"stuck gyro: {rc} {err}")
    rc, out, err = run("upright-calibrate", "--help")
    check(rc == 0 and "usage: upright-calibrate drift" in out, "--help")
    rc, out, err = run("upright-calsynth", "still", "--duration", "-5", "-o", par)
    check(rc == 2 and "--duration: bad value" in err, f"calsynth bad value: {err}")
    rc, out, err = run("upright-calsynth", "still", "--c1", "1,2", "-o", par)
    check(rc == 2 and "--c1: bad value" in err, f"calsynth bad list: {err}")
    # calibrating the calibration: with --params the cal.* is applied first
    with open(os.path.join(TMP, "bias.params"), "w") as f:
        f.write("upright-params 1\ncal.gyr_bias_x = 0.01 rad/s\n")
    rc0, out0, _ = run("upright-calibrate", "drift", tr, "-q")
    rc1, out1, _ = run("upright-calibrate", "drift", tr, "-q", "--params", os.path.join(TMP, "bias.params"))
    c0, c1 = drift_lines(out0), drift_lines(out1)
    check(rc0 == 0 and rc1 == 0 and abs((c0["x"][1] - c1["x"][1]) - 0.01) < 1e-6 and c0["y"] == c1["y"],
          "--params: the x bias is removed before the fit, y unchanged")


def cal_values(text):
    vals = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            n, r = line.split("=")
            vals[n.strip()] = float(r.split()[0])
    return vals


def case_imu_synth():
    truth = os.path.join(TMP, "truth.params")
    tr = synth("imu.csv", "imu", "--positions", "18", "--seed", "5", "--truth", truth)
    par = os.path.join(TMP, "imu.params")
    rc, out, err = run("upright-calibrate", "imu", tr, "-o", par)
    print(err)
    check(rc == 0, f"exit 0, got {rc}")
    acc = [l for l in err.splitlines() if l.startswith("accelerometer:")][0]
    mag = [l for l in err.splitlines() if l.startswith("magnetometer:")][0]
    acc_max = float(acc.split("max ")[1].split(" g")[0])
    spread = float(mag.split("norm spread ")[1].split(" %")[0])
    check("symmetric matrix" in acc, "misalignment fitted with 18 orientations")
    check(acc_max <= 0.01, f"accelerometer norm residual {acc_max} g <= 0.01 g")
    check(spread <= 1.0, f"field norm spread {spread} % <= 1 %")
    fit, want = cal_values(out), read_params(truth)
    check(cal_values(open(par).read()) == fit and len(fit) == 27, "stdout lines = the file's 27 entries")
    tol = {"gyr_bias": 2e-4, "acc_offset": 0.01, "acc_m": 2e-3, "mag_hard": 0.3, "mag_soft": 3e-3}
    for name, (v, _) in want.items():
        t = next(t for k, t in tol.items() if name.startswith("cal." + k))
        check(abs(fit[name] - v) <= t, f"{name}: {fit[name]:.6g} vs truth {v:.6g} (tol {t})")


def case_imu_six():
    tr = synth("imu6.csv", "imu", "--positions", "6", "--seed", "6")
    rc, out, err = run("upright-calibrate", "imu", tr)
    print(err)
    acc = [l for l in err.splitlines() if l.startswith("accelerometer:")][0]
    check(rc == 0 and "offset + scale (misalignment needs >= 9 orientations)" in acc, "6 positions: scale only")
    v = cal_values(out)
    check(all(v[f"cal.acc_m_{i}{j}"] == 0.0 for i in range(3) for j in range(3) if i != j), "diagonal matrix")


def case_imu_refuse():
    for args, words in [
        (["--positions", "2", "--hold", "2", "--tumble", "0"], "too short"),
        (["--positions", "1", "--hold", "1", "--tumble", "30"], "moving"),
        (["--positions", "4", "--tumble", "10"], "too few orientations:"),
    ]:
        tr = synth("r.csv", "imu", *args)
        rc, out, err = run("upright-calibrate", "imu", tr)
        last = err.strip().splitlines()[-1]
        print(last)
        check(rc == 3 and f"refused: {words}" in last and out == "", f"{args}: exit 3 '{words}', got {rc}: {last}")
    tr = synth("plane.csv", "imu", "--positions", "18", "--tumble", "0")
    flat = os.path.join(TMP, "flat.csv")
    with open(tr) as f, open(flat, "w") as g:
        g.write(f.readline())
        for line in f:
            c = line.strip().split(",")
            c[9] = "20.0"  # the field's z reading stuck on a plane
            g.write(",".join(c) + "\n")
    rc, out, err = run("upright-calibrate", "imu", flat)
    last = err.strip().splitlines()[-1]
    print(last)
    check(rc == 3 and "refused: too little magnetometer coverage" in last, f"planar field: {rc} {last}")
    rc, out, err = run("upright-calibrate", "imu", flat, "--no-mag")
    check(rc == 0 and "cal.mag" not in out and "cal.acc_m_00" in out, "--no-mag: no cal.mag_* written")


def case_broad_excerpt():
    ex = os.path.join(DATA, "broad_07_rest_excerpt.csv.gz")
    if not os.path.exists(ex):
        check(False, f"{ex} missing")
        return
    rc, out, err = run("upright-calibrate", "drift", ex, "--still-only")
    print(err)
    check(rc == 0, f"exit 0: {rc}")
    fit = drift_lines(out)
    # the excerpt's own figures (rad/s), and the full trial 07's (start and end rest, --still-only)
    expect = {"x": 3.554303e-03, "y": 2.092998e-03, "z": -4.086252e-03}
    full = {"x": 3.558882e-03, "y": 2.100256e-03, "z": -4.086756e-03}
    for ax, v in expect.items():
        f = fit[ax]
        check(abs(f[1] - v) <= 2e-6, f"{ax}: bias C2 {f[1]:.6e} = {v:.6e} (the excerpt's figure) within 2e-6 rad/s")
        check(abs(f[1] - full[ax]) <= 2 * f[4], f"{ax}: within 2 sigma of the full trial's {full[ax]:.6e}")
        check(f[0] == 0.0 and f[2] == 30000.0, f"{ax}: no settling within 3 minutes: constant model")
        check(0.0 < f[4] < 3e-5, f"{ax}: sigma {f[4]:.2e} < 3e-5")
    arw = [l for l in err.splitlines() if "angle random walk" in l][-1]
    vals = [float(v) for v in arw.split(":")[1].split("(")[0].split()]
    check(all(7e-5 < v < 1.4e-4 for v in vals), f"ARW {vals} near the full trial's 0.8..1.1e-4 rad/s/sqrt(Hz)")


def case_replay_params():
    tr = synth("still.csv", "still", "--duration", "20", "--rate", "100")
    for text, words in [
        ("upright-params 1\nfusion.drift_c1_x = 1 deg/s\n", "p.params:2: fusion.drift_c1_x: unit 'deg/s'"),
        ("upright-params 1\nfusion.acc_sigma = 0.1 rad\nfusion.acc_sigma = 0.2 rad\n", "p.params:3: duplicate"),
        ("upright-params 2\n", "p.params:1: format version '2'"),
        ("upright-params 1\nctl.kp = -5 N*m/rad\n", "p.params:2: ctl.kp: -5 is outside the accepted range"),
        ("upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\ncal.acc_m_22 = 0.6\n",
         "Joint.cal.acc_m_conditioned: det acc_m"),
    ]:
        p = os.path.join(TMP, "p.params")
        with open(p, "w") as f:
            f.write(text)
        out = os.path.join(TMP, "o.csv")
        rc, _, err = run("upright-replay", "--quiet", "--params", p, tr, "-o", out)
        check(rc == 2 and words in err and not os.path.exists(out), f"{text!r}: exit 2 '{words}', got {rc}: {err}")
    rc, _, err = run("upright-replay", "--params")
    check(rc == 2 and "--params needs a value" in err, "--params without a value")


def case_sim_params():
    sim = os.path.join(BIN, "..", "tools", "sim", "upright-sim")
    base = ["--scenario", "push", "--source", "fused", "--seeds", "1"]

    def sim_run(*extra):
        p = subprocess.run([sim] + base + list(extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        row = [l for l in p.stdout.decode().splitlines() if l.startswith("push ") and " fused " in l]
        return p.returncode, row[0].split() if row else None, p.stderr.decode()

    rc0, row0, _ = sim_run()
    par = os.path.join(TMP, "sim.params")
    with open(par, "w") as f:
        f.write("upright-params 1\nctl.kp = 400 N*m/rad\nsup.tilt_time_s = 0.3 s\n")
    rc1, row1, err = sim_run("--params", par)
    print(" ".join(row0 or []), "\n", " ".join(row1 or []))
    check(rc0 == 0 and rc1 == 0 and row0 and row1, f"runs: {rc0} {rc1} {err}")
    check(row0 != row1, "the parameter file reaches the firmware (ctl.kp changes the push response)")
    # the calibration reaches the simulated firmware: an accelerometer offset
    # its IMU does not have tilts the fused attitude, and so the push
    # response (the fused/true ISE ratio may then miss its target: exit 1)
    with open(par, "w") as f:
        f.write("upright-params 1\ncal.acc_offset_x = 0.1 m/s^2\ncal.gyr_bias_y = 0.002 rad/s\n")
    rc2, row2, err = sim_run("--params", par)
    print(" ".join(row2 or []))
    check(rc2 in (0, 1) and row2 and row2 != row0, f"cal.* reaches the firmware: {rc2} {err}")
    for text, words in [("upright-params 1\ncal.acc_m_00 = 2.5\n", "sim.params:2: cal.acc_m_00: 2.5 is outside"),
                        ("upright-params 1\ncal.acc_m_00 = 0.6\ncal.acc_m_11 = 0.6\ncal.acc_m_22 = 0.6\n",
                         "Joint.cal.acc_m_conditioned"),
                        ("upright-params 1\nctl.kp = 4e5 N*m/rad\n", "sim.params:2: ctl.kp: 400000 is outside"),
                        ("upright-params 1\nfusion.rate_hz = 400 Hz\n", "sys.rate_hz")]:
        with open(par, "w") as f:
            f.write(text)
        rc, row, err = sim_run("--params", par)
        check(rc == 2 and words in err and row is None, f"{text!r}: exit 2 '{words}' before any run, got {rc}: {err}")


if __name__ == "__main__":
    fn = globals().get("case_" + CASE)
    if fn is None:
        sys.exit(f"unknown case {CASE}")
    fn()
    print(f"{CASE}: {'FAILED (' + str(len(FAILS)) + ')' if FAILS else 'ok'}")
    sys.exit(1 if FAILS else 0)
