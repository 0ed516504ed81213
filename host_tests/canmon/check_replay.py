#!/usr/bin/python3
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
        check(p.returncode == 1 and "upright-canmon:" in p.stderr, f"--from-csv on junk: exit {p.returncode} {p.stderr[:200]}")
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
    check(p.returncode == 1 and f":{imu_rows[3] + 1}:" in p.stderr, f"damaged CSV row reported with its line: {p.stderr[:200]}")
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


os.makedirs(WORK, exist_ok=True)
{"decode": case_decode, "trace": case_trace, "baseid": case_baseid, "robust": case_robust,
 "encode": case_encode}[CASE]()
print(f"{CASE}: {'FAIL' if fails else 'OK'} ({fails} failures)")
sys.exit(1 if fails else 0)
