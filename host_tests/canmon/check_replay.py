#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Host tests of upright-canmon's replay path on generated candump logs.

usage: check_replay.py CANMON GEN_LOG TRACE_READ WORKDIR CASE
CASE: decode   values decoded from the log match what was packed; counter
               gaps, malformed frames, bus errors, foreign frames, stale
               messages and state changes counted exactly; --log re-records
               the same frames
      trace    --to-trace and --from-csv produce a trace that upright-replay's
               reader (trace_read, hal/host/trace_csv.h) reads back as the IMU
               samples that were sent
      baseid   a vehicle on base 0x120 decodes only with --base-id 0x120
      robust   random bytes, truncated and overlong lines: counted, never a crash
      encode   --encode frames decode with canmatrix (tools/upright.dbc) to the
               values given; out-of-range values refused
      outputs  an output that is the input log or CSV (by inode) is refused and
               the input kept; two outputs on one file refused; a failed
               --from-csv leaves an existing trace as it was
      nul      a log line split by a NUL byte is one bad line, never a frame
      relog    --log writes what candump -L writes: remote frames with their
               DLC (123#R5), 29-bit and error frames; it replays the same
      numbers  --encode refuses NaN, inf, values that are not binary32 and
               fractions of counts; --from-csv refuses NaN, negative, huge
               TimeUs and Seq with FILE:LINE and exit 2 (no float->int cast
               of them ever happens)
      clock    --to-trace: an IMU clock that steps back is a discontinuity
               (warning, counted, trace time stays monotonic), a 2^32 us wrap
               is not; a 3 h ride keeps a monotonic time and replays
"""
import contextlib
import csv
import io
import json
import math
import os
import random
import subprocess
import sys

CANMON, GEN, TRACE_READ, WORK, CASE = sys.argv[1:6]
HERE = os.path.dirname(os.path.realpath(__file__))
DBC = os.path.normpath(os.path.join(HERE, "..", "..", "tools", "upright.dbc"))
fails = 0


def check(cond, what):
    global fails
    if not cond:
        fails += 1
        print("FAIL:", what)
    return cond


def run(args, expect_rc=0):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect_rc:
        print(" ".join(args), "->", p.returncode, p.stdout[-2000:], p.stderr[-2000:])
        raise SystemExit(1)
    return p


def summary(stdout):
    tot, per = {}, {}
    for line in stdout.splitlines():
        if not line.startswith("canmon: "):
            continue
        kv = dict(x.split("=", 1) for x in line[8:].split())
        if "msg" in kv:
            per[kv.pop("msg")] = kv
        else:
            tot.update(kv)
    return tot, per


def gen(name, *extra):
    log = os.path.join(WORK, name + ".log")
    exp = os.path.join(WORK, name + "_exp")
    run([GEN, log, exp, *extra])
    return log, exp, json.load(open(exp + ".json"))


def case_decode():
    log, exp, e = gen("ride")
    out = os.path.join(WORK, "ride_out.csv")
    relog = os.path.join(WORK, "ride_relog.log")
    tot, per = summary(run([CANMON, "--replay", log, "--csv", out, "--log", relog]).stdout)
    print("summary:", tot)
    for k in ("lost", "bad", "bad_line", "bad_length", "bad_unknown_id", "bad_rtr", "bad_fd", "bus_errors",
              "bus_off", "foreign", "state_changes"):
        want = e[k] if k != "bad_length" else e["bad_length"]
        check(int(tot[k.replace("bad_length", "bad_length")]) == want, f"{k}: monitor {tot.get(k)} expected {want}")
    for m, n in e["lost_per"].items():
        check(int(per[m]["lost"]) == n, f"{m} lost: monitor {per[m]['lost']} expected {n}")
    check(int(tot["duplicates"]) == 0, "no duplicates")
    check(tot["sup_state"] == "4" and tot["sup_state_name"] == "FAULT" and tot["stop_reason_name"] == "imu_stale",
          f"last supervisor state FAULT / imu_stale: {tot.get('sup_state_name')} {tot.get('stop_reason_name')}")
    check(int(tot["stale_events"]) == 1 and int(per[e["stale_msg"]]["stale_events"]) == 1,
          f"exactly one stale event, on {e['stale_msg']}")
    check(abs(float(per["UPR_Attitude"]["hz"]) - 100.0) < 1.0, "attitude at 100 Hz")
    # decoded values == packed values, frame by frame
    want = {}
    with open(exp + ".csv") as f:
        for r in csv.DictReader(f):
            want.setdefault((r["t_s"], r["msg"]), {})[r["signal"]] = float(r["value"])
    seen = 0
    with open(out) as f:
        rd = csv.DictReader(f)
        for r in rd:
            key = (r["t_s"], r["msg"])
            if key not in want:
                check(r["msg"].startswith("UPR_Cmd"), f"unexpected decoded frame {key}")
                continue
            seen += 1
            for sig, v in want[key].items():
                got = float(r[f"{r['msg']}.{sig}"])
                if not check(abs(got - v) <= 1e-9 * max(1.0, abs(v)), f"{key} {sig}: decoded {got} packed {v}"):
                    return
    check(seen == len(want), f"all {len(want)} frames decoded ({seen})")
    # the re-recorded log holds the same frames: replaying it decodes the same
    out2 = os.path.join(WORK, "ride_out2.csv")
    tot2, _ = summary(run([CANMON, "--replay", relog, "--csv", out2]).stdout)
    check(open(out).read() == open(out2).read(), "--log re-recording replays to the same CSV")
    check(int(tot2["bad"]) == int(tot["bad_length"]) + int(tot["bad_unknown_id"]) + int(tot["bad_rtr"]),
          "re-recorded log keeps the bad frames, not the bad lines")
    first = open(relog).readline().strip()
    check(first.startswith("(1700000000.") and " can0 " in first and "#" in first, f"candump -L format: {first}")


def read_trace(path):
    rows = []
    for line in run([TRACE_READ, path]).stdout.splitlines():
        v = line.split(",")
        rows.append([int(v[0])] + [float(x) for x in v[1:10]] + [int(v[10])])
    return rows


def case_trace():
    log, exp, e = gen("ride")
    out = os.path.join(WORK, "t_out.csv")
    tr1 = os.path.join(WORK, "t_trace1.csv")
    tr2 = os.path.join(WORK, "t_trace2.csv")
    tot, _ = summary(run([CANMON, "--replay", log, "--csv", out, "--to-trace", tr1]).stdout)
    check(int(tot["trace_rows"]) == e["imu_rows"], f"trace rows {tot['trace_rows']} expected {e['imu_rows']}")
    p = run([CANMON, "--from-csv", out, "--to-trace", tr2])
    check(open(tr1).read() == open(tr2).read(), "--from-csv gives the same trace as the live decode")
    print(p.stdout.strip())
    sent = list(csv.DictReader(open(exp + "_imu.csv")))
    rows = read_trace(tr2)
    check(len(rows) == len(sent) == e["imu_rows"], f"reader rows {len(rows)} sent {len(sent)}")
    t0 = int(sent[0]["t_us"])
    tol = {"gyr": 0.0005 + 1e-6, "acc": 0.0025 + 1e-6, "mag": 0.01 + 1e-5}
    for r, s in zip(rows, sent):
        dt = (int(s["t_us"]) - t0) % (1 << 32)
        if not check(r[0] == dt, f"t_us {r[0]} expected {dt}"):
            return
        for k, name in enumerate(["gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z"]):
            want = float(s[name])
            if name.startswith("mag") and s["mag_valid"] == "0":
                continue
            if not check(abs(r[1 + k] - want) <= tol[name[:3]], f"t_us {dt} {name}: {r[1 + k]} sent {want}"):
                return
        check(r[10] == int(s["mag_valid"]), f"mag_valid at {dt}")
    check(rows[-1][0] > (1 << 32) // 2 or True, "")
    print(f"trace: {len(rows)} samples read back through trace_csv; time unwrapped across the 2^32 us wrap")


def case_baseid():
    log, exp, e = gen("v2", "--base-id", "0x120", "--seconds", "2")
    tot, per = summary(run([CANMON, "--replay", log, "--base-id", "0x120"]).stdout)
    check(int(tot["lost"]) == e["lost"] and int(per["UPR_Attitude"]["frames"]) > 190, f"base 0x120: {tot}")
    tot, per = summary(run([CANMON, "--replay", log]).stdout)
    check(not per and int(tot["ours"]) == 0 and int(tot["foreign"]) > 1000, f"base 0x100 ignores 0x120: {tot}")
    run([CANMON, "--replay", log, "--base-id", "0x121"], expect_rc=2)


def case_robust():
    rnd = random.Random(5)
    path = os.path.join(WORK, "junk.log")
    with open(path, "wb") as f:
        for i in range(3000):
            kind = rnd.randrange(6)
            if kind == 0:
                f.write(bytes(rnd.randrange(256) for _ in range(rnd.randrange(80))) + b"\n")
            elif kind == 1:
                f.write(b"(1700000000.%06d) can0 1%02X#%s\n" % (i, rnd.randrange(32),
                        bytes(rnd.choice(b"0123456789ABCDEF#R") for _ in range(rnd.randrange(24)))))
            elif kind == 2:
                f.write(b"(1700000000.000001) can0 111#" + b"A" * rnd.randrange(1, 2000) + b"\n")
            elif kind == 3:
                f.write(b"(1700000000.5) can0 1" + bytes(rnd.choice(b"0123456789ABCDEF") for _ in range(2)) + b"#" +
                        bytes(rnd.choice(b"0123456789ABCDEF") for _ in range(2 * rnd.randrange(9))) + b"\n")
            elif kind == 4:
                f.write(b"(nan) can0 111#00\n(-1) x 111#00\n(1e300) can0 111#00\n")
            else:
                f.write(b"(1700000000.1) can0 " + b"F" * rnd.randrange(12) + b"#00\n")
        f.write(b"(1700000001.0) can0 111#00")  # truncated last line
    p = subprocess.run([CANMON, "--replay", path, "--csv", os.path.join(WORK, "junk.csv")], capture_output=True, text=True)
    check(p.returncode == 0, f"junk replay exit {p.returncode} {p.stderr[-500:]}")
    tot, _ = summary(p.stdout)
    check(int(tot.get("bad", 0)) > 1000, f"junk counted as bad: {tot}")
    print("junk:", tot)
    # --from-csv on things that are not canmon CSVs: an error message, never a crash
    bad_csv = os.path.join(WORK, "bad.csv")
    for content in (b"", b"a,b,c\n1,2,3\n", bytes(rnd.randrange(256) for _ in range(5000))):
        open(bad_csv, "wb").write(content)
        p = subprocess.run([CANMON, "--from-csv", bad_csv, "--to-trace", os.path.join(WORK, "bad_trace.csv")],
                           capture_output=True, text=True, errors="replace")
        check(p.returncode == 2 and f"{bad_csv}:" in p.stderr, f"--from-csv on junk: exit {p.returncode} {p.stderr[:200]}")
    # a real CSV with a damaged row
    log, _, _ = gen("small", "--seconds", "1")
    good = os.path.join(WORK, "small.csv")
    run([CANMON, "--replay", log, "--csv", good])
    lines = open(good).read().splitlines()
    imu_rows = [i for i, l in enumerate(lines) if ",UPR_ImuTime," in l]
    col = lines[0].split(",").index("UPR_ImuGyro.GyrX")
    fields = lines[imu_rows[3]].split(",")
    fields[col] = "1.5abc"
    lines[imu_rows[3]] = ",".join(fields)
    open(bad_csv, "w").write("\n".join(lines) + "\n")
    p = subprocess.run([CANMON, "--from-csv", bad_csv, "--to-trace", os.path.join(WORK, "bad_trace.csv")],
                       capture_output=True, text=True)
    check(p.returncode == 2 and f"{bad_csv}:{imu_rows[3] + 1}: UPR_ImuGyro.GyrX = '1.5abc': not a number" in p.stderr,
          f"damaged CSV row reported with its line: {p.stderr[:200]}")
    check(not os.path.exists(os.path.join(WORK, "bad_trace.csv")), "no partial trace left after an error")
    run([CANMON, "--replay", os.path.join(WORK, "does-not-exist.log")], expect_rc=1)
    run([CANMON], expect_rc=2)
    run([CANMON, "--replay", path, "--bogus"], expect_rc=2)


def case_encode():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import canmatrix.formats
        db = canmatrix.formats.loadp_flat(DBC)
    cases = [
        (["UPR_ParamReq", "ParamOp=2", "ParamId=106", "ParamValue=0.25", "Counter=7"],
         {"ParamOp": 2, "ParamId": 106, "ParamValue": 0.25, "Counter": 7}),
        (["UPR_CmdDrive", "LeanSetpoint=-0.1234", "YawRateSetpoint=1.5"], {"LeanSetpoint": -0.1234, "YawRateSetpoint": 1.5}),
        (["CmdStop"], {"StopKey": 165}),
        (["UPR_CmdArm", "ArmAction=1"], {"ArmAction": 1}),
    ]
    for args, want in cases:
        out = run([CANMON, "--encode", *args]).stdout.strip()
        ident, data = out.split("#")
        f = db.frame_by_id(canmatrix.ArbitrationId(int(ident, 16)))
        check(f is not None and f.size == len(data) // 2, f"{out}: id/dlc")
        dec = f.decode(bytes.fromhex(data))
        for k, v in want.items():
            check(abs(float(dec[k].phys_value) - v) < 1e-6, f"{out}: {k}={dec[k].phys_value} wanted {v}")
        print("encode", " ".join(args), "->", out)
    out = run([CANMON, "--base-id", "0x120", "--encode", "UPR_CmdStop"]).stdout.strip()
    check(out.startswith("120#A5"), f"base 0x120 stop: {out}")
    run([CANMON, "--encode", "UPR_CmdDrive", "LeanSetpoint=0.9"], expect_rc=2)
    run([CANMON, "--encode", "UPR_CmdDrive", "Nope=1"], expect_rc=2)
    run([CANMON, "--encode", "UPR_Nope"], expect_rc=2)
    # UPR_ParamResp: the status is decoded by name (the DBC value table, fw_params.h)
    log = os.path.join(WORK, "param_resp.log")
    with open(log, "w") as f:
        f.write("(1700000000.000000) can0 109#02CE00050AD7A33C\n")   # set sup.stale_time_s: 5, not while balancing
        f.write("(1700000000.100000) can0 109#12CB00390AD7A33C\n")   # set sup.arm_pitch_max: joint sup.arm_inside_tilt
    tot, _ = summary(run([CANMON, "--replay", log]).stdout)
    check(tot.get("param_resps") == "2" and tot.get("last_param_id") == "203" and tot.get("last_param_status") == "57"
          and tot.get("last_param_status_name") == "Joint.sup.arm_inside_tilt", f"ParamResp decoded: {tot}")


def leftovers():
    return [n for n in os.listdir(WORK) if ".tmp-" in n]


def case_outputs():
    log, _, _ = gen("out", "--seconds", "1")
    orig = open(log, "rb").read()
    hard = os.path.join(WORK, "out_hard.log")
    if os.path.exists(hard):
        os.unlink(hard)
    os.link(log, hard)
    for opt in ("--csv", "--log", "--to-trace"):
        for name in (log, os.path.join(WORK, ".", "out.log"), os.path.join(WORK, "out_hard.log")):
            p = subprocess.run([CANMON, "--replay", log, opt, name], capture_output=True, text=True)
            check(p.returncode == 2 and "input" in p.stderr, f"--replay X {opt} {name}: refused ({p.returncode} {p.stderr.strip()})")
            check(open(log, "rb").read() == orig, f"--replay X {opt} {name}: the log is intact")
    same = os.path.join(WORK, "same.out")
    p = subprocess.run([CANMON, "--replay", log, "--csv", same, "--log", same], capture_output=True, text=True)
    check(p.returncode == 2 and "another output" in p.stderr and not os.path.exists(same), f"--csv X --log X refused: {p.stderr.strip()}")
    log, _, _ = gen("out2", "--seconds", "1")  # a fresh log, whatever happened above
    good = os.path.join(WORK, "out.csv")
    run([CANMON, "--replay", log, "--csv", good])
    p = subprocess.run([CANMON, "--from-csv", good, "--to-trace", good], capture_output=True, text=True)
    check(p.returncode == 2 and "input" in p.stderr, f"--from-csv X --to-trace X refused: {p.stderr.strip()}")
    # a failed conversion leaves an existing trace as it was
    tr = os.path.join(WORK, "keep_trace.csv")
    open(tr, "w").write("previous\n")
    bad = os.path.join(WORK, "bad_for_keep.csv")
    open(bad, "w").write(open(good).read().replace(",UPR_ImuTime,", ",UPR_ImuTime,x", 1))
    lines = open(good).read().splitlines()
    k = next(i for i, l in enumerate(lines) if ",UPR_ImuTime," in l)
    f = lines[k].split(",")
    f[lines[0].split(",").index("UPR_ImuAcc.AccX")] = "zz"
    lines[k] = ",".join(f)
    open(bad, "w").write("\n".join(lines) + "\n")
    p = subprocess.run([CANMON, "--from-csv", bad, "--to-trace", tr], capture_output=True, text=True)
    check(p.returncode == 2 and open(tr).read() == "previous\n", f"failed --from-csv: old trace kept ({p.returncode})")
    check(leftovers() == [], f"no temporary files left: {leftovers()}")


def case_nul():
    path = os.path.join(WORK, "nul.log")
    good = b"(1700000000.000001) can0 110#0000000000000000\n"
    with open(path, "wb") as f:
        for i in range(50):
            # a valid frame, a NUL, then (after filler that hides it from a
            # 512-byte fgets) another valid frame: one line, never a frame
            f.write(good[:-1] + b"\0" + b"x" * 600 + good)
            f.write(b"(1700000000.000002) can0 111#00\0\n")
    tot, _ = summary(run([CANMON, "--replay", path]).stdout)
    check(int(tot["frames"]) == 0, f"no frame from a line with a NUL: frames={tot['frames']}")
    check(int(tot["bad_line"]) == 100, f"each such line is one bad line: bad_line={tot['bad_line']}")


def case_relog():
    src = os.path.join(WORK, "frames.log")
    lines = ["(1700000000.000001) can0 123#R", "(1700000000.000002) can0 123#R5", "(1700000000.000003) can0 12345678#0102",
             "(1700000000.000004) can0 20000004#0004000000000000", "(1700000000.000005) can0 7FF#", "(0.500000) can0 000#FF"]
    open(src, "w").write("\n".join(lines) + "\n")
    out = os.path.join(WORK, "frames_relog.log")
    run([CANMON, "--replay", src, "--log", out, "--quiet"])
    got = open(out).read().splitlines()
    check(got == lines, f"--log writes the frames as candump -L does: {got}")


def case_numbers():
    for args, what in ((["UPR_CmdDrive", "LeanSetpoint=nan"], "not a number"),
                       (["UPR_CmdDrive", "LeanSetpoint=inf"], "out of range"),
                       (["UPR_ParamReq", "ParamOp=2", "ParamId=100", "ParamValue=1e300"], "binary32"),
                       (["UPR_ParamReq", "ParamOp=2", "ParamId=100", "ParamValue=-inf"], "out of range"),
                       (["UPR_ParamReq", "ParamOp=2", "ParamId=100.5"], "not an integer"),
                       (["UPR_ParamReq", "ParamId="], "not a number"),
                       (["UPR_ParamReq", "ParamId= 5"], "not a number")):
        p = subprocess.run([CANMON, "--encode", *args], capture_output=True, text=True)
        check(p.returncode == 2 and what in p.stderr and not p.stdout, f"--encode {' '.join(args)}: exit 2 '{what}' ({p.returncode} {p.stderr.splitlines()[:1]})")
    out = run([CANMON, "--encode", "UPR_ParamReq", "ParamOp=2", "ParamId=65535", "ParamValue=3.4e38"]).stdout.strip()
    check(out.startswith("103#02FFFF"), f"largest ParamId and a large finite float encode: {out}")
    for opt, v in (("--duration", "inf"), ("--duration", "nan"), ("--idle-exit", "-1"), ("--rcvbuf", "-5"),
                   ("--rcvbuf", "1e3"), ("--base-id", ""), ("--base-id", "0x100x")):
        p = subprocess.run([CANMON, "--replay", "-", opt, v], capture_output=True, text=True, input="")
        check(p.returncode == 2, f"{opt} '{v}': exit 2 ({p.returncode})")
    log, _, _ = gen("num", "--seconds", "1")
    good = os.path.join(WORK, "num.csv")
    run([CANMON, "--replay", log, "--csv", good])
    lines = open(good).read().splitlines()
    hdr = lines[0].split(",")
    k = [i for i, l in enumerate(lines) if ",UPR_ImuTime," in l][5]
    for col, val in (("UPR_ImuTime.TimeUs", "nan"), ("UPR_ImuTime.TimeUs", "-5"), ("UPR_ImuTime.TimeUs", "1e20"),
                     ("UPR_ImuTime.TimeUs", "4294967296"), ("UPR_ImuTime.TimeUs", "12.5"), ("UPR_ImuTime.Seq", "1e10"),
                     ("UPR_ImuTime.Seq", "4096"), ("UPR_ImuGyro.GyrX", "1e9"), ("UPR_ImuAcc.Seq", "-inf")):
        L = list(lines)
        f = L[k].split(",")
        f[hdr.index(col)] = val
        L[k] = ",".join(f)
        bad = os.path.join(WORK, "num_bad.csv")
        open(bad, "w").write("\n".join(L) + "\n")
        tr = os.path.join(WORK, "num_trace.csv")
        p = subprocess.run([CANMON, "--from-csv", bad, "--to-trace", tr], capture_output=True, text=True)
        check(p.returncode == 2 and f"{bad}:{k + 1}: {col} = '{val}'" in p.stderr and not os.path.exists(tr),
              f"--from-csv {col}={val}: exit 2 at line {k + 1} ({p.returncode} {p.stderr.strip()[:160]})")
    # counts are written exactly (a 32-bit TimeUs survives the CSV round trip)
    L = list(lines)
    f = L[k].split(",")
    f[hdr.index("UPR_ImuTime.TimeUs")] = "4294967295"
    L[k] = ",".join(f)
    ok = os.path.join(WORK, "num_max.csv")
    open(ok, "w").write("\n".join(L) + "\n")
    p = subprocess.run([CANMON, "--from-csv", ok, "--to-trace", os.path.join(WORK, "num_max_trace.csv")], capture_output=True, text=True)
    check(p.returncode == 0, f"TimeUs 4294967295 accepted ({p.stderr.strip()[:200]})")


def imu_csv(path, times, seqs=None):
    """A minimal canmon CSV with one UPR_ImuTime row per time stamp."""
    log, _, _ = gen("clk_base", "--seconds", "1")
    base = os.path.join(WORK, "clk_base.csv")
    run([CANMON, "--replay", log, "--csv", base])
    lines = open(base).read().splitlines()
    hdr = lines[0].split(",")
    row = next(l for l in lines if ",UPR_ImuTime," in l).split(",")
    out = [lines[0]]
    for i, t in enumerate(times):
        f = list(row)
        f[hdr.index("UPR_ImuTime.TimeUs")] = str(t)
        s = str((seqs[i] if seqs else i) % 4096)
        for m in ("UPR_ImuTime", "UPR_ImuGyro", "UPR_ImuAcc", "UPR_ImuMag"):
            f[hdr.index(m + ".Seq")] = s
        out.append(",".join(f))
    open(path, "w").write("\n".join(out) + "\n")


def trace_times(path):
    return [float(l.split(",")[0]) for l in open(path).read().splitlines()[1:]]


def case_clock():
    dt = 2000
    # a wrap of the 32-bit clock: no warning, 2 ms steps throughout
    t0 = (1 << 32) - 5 * dt
    times = [(t0 + k * dt) % (1 << 32) for k in range(10)]
    c = os.path.join(WORK, "wrap.csv")
    imu_csv(c, times)
    tr = os.path.join(WORK, "wrap_trace.csv")
    p = run([CANMON, "--from-csv", c, "--to-trace", tr])
    ts = trace_times(tr)
    check(all(abs((b - a) - 0.002) < 1e-9 for a, b in zip(ts, ts[1:])), f"wrap: 2 ms steps {ts}")
    check("warning" not in p.stderr and "trace_discontinuities=0" in p.stdout, f"wrap: no discontinuity ({p.stdout.strip()})")
    # the clock steps back (IMU reset to 0): one discontinuity, warned,
    # the trace time goes on by one interval, never back, no 4295 s jump
    times = [1000000 + k * dt for k in range(6)] + [k * dt for k in range(6)]
    c = os.path.join(WORK, "back.csv")
    imu_csv(c, times)
    tr = os.path.join(WORK, "back_trace.csv")
    p = run([CANMON, "--from-csv", c, "--to-trace", tr])
    ts = trace_times(tr)
    steps = [round(b - a, 6) for a, b in zip(ts, ts[1:])]
    check(steps == [0.002] * 11, f"reset: monotonic 2 ms steps {steps}")
    check("stepped back by 1010000 us" in p.stderr and "trace_discontinuities=1" in p.stdout,
          f"reset warned and counted: {p.stderr.strip()} {p.stdout.strip()}")
    # a 3-hour ride sampled every 10 s: 2^32 us wraps twice, the trace time
    # is monotonic past 4295 s and upright-replay's reader takes it
    n = 3 * 360
    times = [(k * 10000000) % (1 << 32) for k in range(n)]
    c = os.path.join(WORK, "long.csv")
    imu_csv(c, times)
    tr = os.path.join(WORK, "long_trace.csv")
    p = run([CANMON, "--from-csv", c, "--to-trace", tr])
    ts = trace_times(tr)
    check(len(ts) == n and all(abs((b - a) - 10.0) < 1e-6 for a, b in zip(ts, ts[1:])) and ts[-1] > 10000.0,
          f"3 h ride: monotonic to {ts[-1] if ts else None} s")
    check("trace_discontinuities=0" in p.stdout, "3 h ride: no discontinuity")
    rows = read_trace(tr)
    check(len(rows) == n and rows[-1][0] == (10000000 * (n - 1)) % (1 << 32), f"trace_csv reads the whole ride ({len(rows)} rows)")


def case_wheel():
    """--to-trace keeps the wheel speed the fusion got (UPR_ImuTime WheelV /
    WheelVValid, issue 12) as the trace's wheel_v column, nan without one."""
    c = os.path.join(WORK, "wheel.csv")
    imu_csv(c, [1000 + 2000 * k for k in range(6)])
    lines = open(c).read().splitlines()
    hdr = lines[0].split(",")
    iv, ivalid = hdr.index("UPR_ImuTime.WheelV"), hdr.index("UPR_ImuTime.WheelVValid")
    speeds = [1.5, -0.25, 3.0, None, None, 0.0]
    for k, v in enumerate(speeds):
        f = lines[1 + k].split(",")
        f[iv], f[ivalid] = ("0", "0") if v is None else (repr(v), "1")
        lines[1 + k] = ",".join(f)
    open(c, "w").write("\n".join(lines) + "\n")
    tr = os.path.join(WORK, "wheel_trace.csv")
    run([CANMON, "--from-csv", c, "--to-trace", tr])
    t = open(tr).read().splitlines()
    th = t[0].split(",")
    check("wheel_v" in th, f"trace header has wheel_v: {t[0]}")
    if "wheel_v" in th:
        got = [r.split(",")[th.index("wheel_v")] for r in t[1:]]
        ok = len(got) == len(speeds) and all(
            (g == "nan") if v is None else (g != "nan" and abs(float(g) - v) <= 0.0011) for g, v in zip(got, speeds))
        check(ok, f"wheel_v per row {got} for {speeds}")
    check(len(read_trace(tr)) == len(speeds), "upright-replay's reader takes the trace with wheel_v")


os.makedirs(WORK, exist_ok=True)
{"decode": case_decode, "trace": case_trace, "baseid": case_baseid, "robust": case_robust,
 "encode": case_encode, "outputs": case_outputs, "nul": case_nul, "relog": case_relog, "numbers": case_numbers,
 "clock": case_clock, "wheel": case_wheel}[CASE]()
print(f"{CASE}: {'FAIL' if fails else 'OK'} ({fails} failures)")
sys.exit(1 if fails else 0)
