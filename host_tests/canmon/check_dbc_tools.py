#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Tests of tools/canmon/upright-busload and upright-dbc-shift.

usage: check_dbc_tools.py TOOLS_DIR busload|shift
busload: the printed load follows the frame-length formula for the DBC's
         messages and is <= 25 % of 500 kbit/s; a DBC with attitude at 1 kHz
         fails the target (exit 1).
shift:   a copy for base 0x120 has every message at 0x120 + UprOffset with the
         same signals, and canmatrix reads it; bad bases are refused.
"""
import contextlib
import io
import os
import re
import subprocess
import sys
import tempfile

with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    import canmatrix.formats

tools, case = sys.argv[1], sys.argv[2]
dbc = os.path.join(tools, "upright.dbc")
busload = os.path.join(tools, "canmon", "upright-busload")
shift = os.path.join(tools, "canmon", "upright-dbc-shift")


def load(path):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return canmatrix.formats.loadp_flat(path)


fails = 0
if case == "busload":
    p = subprocess.run(["/usr/bin/python3", busload, "--dbc", dbc], capture_output=True, text=True)
    print(p.stdout)
    m = re.search(r"busload telemetry \(default, vehicle\): (\d+) bit/s = ([\d.]+) %", p.stdout)
    # independent computation
    db = load(dbc)
    want = 0.0
    for f in db.frames:
        cyc = int(f.attributes.get("GenMsgCycleTime", 0))
        if cyc and list(f.transmitters) == ["Vehicle"] and int(f.attributes.get("UprDefaultOn", 1)):
            n = f.size
            want += (47 + 8 * n + (34 + 8 * n - 1) // 4) * 1000.0 / cyc
    if not (p.returncode == 0 and m and abs(float(m.group(1)) - want) < 1.0 and float(m.group(2)) <= 25.0):
        print(f"FAIL: busload exit {p.returncode}, printed {m.groups() if m else None}, expected {want:.0f} bit/s <= 25 %")
        fails += 1
    with tempfile.TemporaryDirectory() as tmp:
        t = open(dbc).read().replace('BA_ "GenMsgCycleTime" BO_ 273 10;', 'BA_ "GenMsgCycleTime" BO_ 273 1;')
        t = t.replace('BA_ "GenMsgCycleTime" BO_ 274 10;', 'BA_ "GenMsgCycleTime" BO_ 274 1;')
        bad = os.path.join(tmp, "fast.dbc")
        open(bad, "w").write(t)
        p = subprocess.run(["/usr/bin/python3", busload, "--dbc", bad], capture_output=True, text=True)
        if p.returncode != 1 or "FAIL" not in p.stdout:
            print("FAIL: 2 x 1 kHz attitude/control should exceed 25 %:", p.stdout[-300:])
            fails += 1
elif case == "shift":
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "s.dbc")
        p = subprocess.run(["/usr/bin/python3", shift, "0x120", dbc], capture_output=True, text=True)
        open(out, "w").write(p.stdout)
        a, b = load(dbc), load(out)
        if p.returncode != 0 or int(b.attributes["UprBaseId"]) != 0x120 or len(a.frames) != len(b.frames):
            print("FAIL: shift", p.returncode, p.stderr)
            fails += 1
        for f in a.frames:
            g = b.frame_by_name(f.name)
            off = int(f.attributes["UprOffset"])
            ok = (g is not None and g.arbitration_id.id == 0x120 + off and f.arbitration_id.id == 0x100 + off and
                  [s.name for s in f.signals] == [s.name for s in g.signals] and
                  all(x.is_float == y.is_float for x, y in zip(f.signals, g.signals)) and
                  g.attributes.get("GenMsgCycleTime") == f.attributes.get("GenMsgCycleTime"))
            if not ok:
                print("FAIL: shifted", f.name)
                fails += 1
        for badbase in ("0x121", "0x800", "zz"):
            p = subprocess.run(["/usr/bin/python3", shift, badbase, dbc], capture_output=True, text=True)
            if p.returncode != 2:
                print("FAIL: base", badbase, "accepted")
                fails += 1
print("OK" if not fails else f"FAIL ({fails})")
sys.exit(1 if fails else 0)
