#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Checks the C telemetry table (tlm_dump JSON) against tools/upright.dbc.

The DBC is parsed independently with canmatrix. Every message id, name, dlc,
cycle time (GenMsgCycleTime), send type, default-on and offset attribute and
every signal's start bit, length, byte order, signedness, float type, factor,
offset, min, max and unit are compared; then each test frame packed by the C
code is decoded by canmatrix and must give the values the C code decodes.

usage: check_dbc.py TLM_DUMP_EXE DBC            compare, exit 1 on mismatch
       check_dbc.py TLM_DUMP_EXE DBC --mutations  also prove that each kind of
                                                  DBC edit is detected
"""
import contextlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile

with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    import canmatrix.formats  # prints notes about optional formats

SEND = {0: "Event", 1: "Cyclic", 2: "CyclicAndOnChange"}


def close(a, b, rel=2e-6, abs_=0.0):
    a, b = float(a), float(b)
    return abs(a - b) <= max(abs_, rel * max(abs(a), abs(b)))


def load_dbc(path):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return canmatrix.formats.loadp_flat(path)


def compare(table, db):
    errs = []
    base = int(db.attributes.get("UprBaseId", -1))
    if base != table["base_id"]:
        errs.append(f"base id: DBC {base} C {table['base_id']}")
    dbc_frames = {f.name: f for f in db.frames}
    c_msgs = {m["name"]: m for m in table["messages"]}
    for n in sorted(set(dbc_frames) - set(c_msgs)):
        errs.append(f"message {n} in the DBC but not in C")
    for n in sorted(set(c_msgs) - set(dbc_frames)):
        errs.append(f"message {n} in C but not in the DBC")
    for name in sorted(set(c_msgs) & set(dbc_frames)):
        m, f = c_msgs[name], dbc_frames[name]
        def chk(what, dv, cv):
            if dv != cv:
                errs.append(f"{name}: {what}: DBC {dv!r} C {cv!r}")
        chk("id", f.arbitration_id.id, m["id"])
        chk("extended", bool(f.arbitration_id.extended), False)
        chk("dlc", f.size, m["dlc"])
        chk("UprOffset", int(f.attributes.get("UprOffset", -1)), m["offset"])
        chk("id - base", f.arbitration_id.id - base, m["offset"])
        chk("GenMsgCycleTime", int(f.attributes.get("GenMsgCycleTime", 0)), m["cycle_ms"])
        chk("GenMsgSendType", f.attributes.get("GenMsgSendType", "Event").strip('"'), SEND[m["send_type"]])
        chk("UprDefaultOn", int(f.attributes.get("UprDefaultOn", 1)), m["default_on"])
        chk("sender", list(f.transmitters), ["Host"] if m["dir"] == 0 else ["Vehicle"])
        ds = [s.name for s in f.signals]
        cs = [s["name"] for s in m["signals"]]
        if sorted(ds) != sorted(cs):
            errs.append(f"{name}: signals DBC {sorted(ds)} C {sorted(cs)}")
            continue
        if "Counter" not in ds or m["counter"] != "Counter":
            errs.append(f"{name}: no 4-bit rolling Counter")
        for cs_ in m["signals"]:
            s = f.signal_by_name(cs_["name"])
            sn = f"{name}.{s.name}"
            if s.name == "Counter" and (s.size != 4 or s.is_signed):
                errs.append(f"{sn}: counter must be 4-bit unsigned")
            for what, dv, cv in (("start bit", s.start_bit, cs_["start"]), ("length", s.size, cs_["len"]),
                                 ("little endian", bool(s.is_little_endian), bool(cs_["little_endian"])),
                                 ("signed", bool(s.is_signed), bool(cs_["signed"])),
                                 ("float", bool(s.is_float), bool(cs_["float"])),
                                 ("unit", s.unit or "", cs_["unit"])):
                if dv != cv:
                    errs.append(f"{sn}: {what}: DBC {dv!r} C {cv!r}")
            for what, dv, cv in (("factor", s.factor, cs_["factor"]), ("offset", s.offset, cs_["offset"]),
                                 ("min", s.min, cs_["min"]), ("max", s.max, cs_["max"])):
                if not close(dv, cv, abs_=1e-12):
                    errs.append(f"{sn}: {what}: DBC {dv} C {cv}")
            if s.start_bit + s.size > 8 * f.size:
                errs.append(f"{sn}: outside the {f.size}-byte frame")
        # no two signals share a bit, in the DBC or in C (cantools refuses overlaps)
        for side, sigs in (("DBC", [(s.name, s.start_bit, s.size) for s in f.signals]),
                           ("C", [(c["name"], c["start"], c["len"]) for c in m["signals"]])):
            used = {}
            for sn_, st_, ln_ in sigs:
                for b in range(st_, st_ + ln_):
                    if b in used:
                        errs.append(f"{name}: {side}: {sn_} overlaps {used[b]} at bit {b}")
                        break
                    used[b] = sn_
        # cross-decode the C test frame with canmatrix
        data = bytes.fromhex(m["test_frame"])
        if len(data) != f.size:
            errs.append(f"{name}: test frame length {len(data)} != dlc {f.size}")
            continue
        dec = f.decode(data)
        for cs_, cv in zip(m["signals"], m["test_values"]):
            dv = float(dec[cs_["name"]].phys_value)
            if not close(dv, cv, rel=1e-6, abs_=float(cs_["factor"]) * 1e-3):
                errs.append(f"{name}.{cs_['name']}: test frame decodes to {dv} with the DBC, {cv} in C")
    # value tables (VAL_): supervisor codes must match the control module's names
    for key, want in table.get("value_tables", {}).items():
        mname, sname = key.split(".")
        f = dbc_frames.get(mname)
        s = f.signal_by_name(sname) if f else None
        got = {str(int(k)): v for k, v in (s.values.items() if s else [])}
        if got != want:
            errs.append(f"{key}: value table DBC {got} C {want}")
    for f in db.frames:
        for s in f.signals:
            if s.values and f"{f.name}.{s.name}" not in table.get("value_tables", {}):
                errs.append(f"{f.name}.{s.name}: value table in the DBC only")
    return errs


MUTATIONS = [  # (description, regex, replacement) applied once to the DBC text
    ("factor", r"(SG_ Pitch : 0\|16@1- \()0\.0001", r"\g<1>0.0002"),
    ("offset", r"(SG_ CmdLeft : 0\|16@1- \(0\.0001,)0", r"\g<1>0.5"),
    ("start bit", r"SG_ Roll : 16\|", "SG_ Roll : 17|"),
    ("length", r"SG_ PitchRate : 48\|12", "SG_ PitchRate : 48|11"),
    ("byte order", r"SG_ Yaw : 32\|16@1-", "SG_ Yaw : 47|16@0-"),
    ("signedness", r"SG_ SpeedEst : 48\|16@1-", "SG_ SpeedEst : 48|16@1+"),
    ("min", r"\[-5\|5\]|\[-0\.5\|0\.5\]", "[-0.6|0.5]"),
    ("max", r"(SG_ BiasZ : 48\|16@1- \(1E-005,0\) \[-0\.32768\|)0\.32767", r"\g<1>0.3"),
    ("unit", r'(SG_ StepTime [^"]*)"us"', r'\1"ms"'),
    ("dlc", r"BO_ 272 UPR_Supervisor: 3", "BO_ 272 UPR_Supervisor: 4"),
    ("id", r"BO_ 277 UPR_Heartbeat", "BO_ 278 UPR_Heartbeat"),
    ("cycle time", r'BA_ "GenMsgCycleTime" BO_ 275 100;', 'BA_ "GenMsgCycleTime" BO_ 275 50;'),
    ("float type", r"SIG_VALTYPE_ 259 ParamValue : 1;", ""),
    ("removed signal", r" SG_ FlagStuck [^\n]*\n", ""),
    ("added signal", r"( SG_ MagValid [^\n]*\n)", r'\1 SG_ Extra : 49|2@1+ (1,0) [0|3] "" Host\n'),
    ("renamed message", r"UPR_LoopHealth", "UPR_Loop"),
    ("base id", r'BA_ "UprBaseId" 256;', 'BA_ "UprBaseId" 288;'),
    ("start bit into a neighbour", r"SG_ Counter : 52\|4", "SG_ Counter : 50|4"),
    ("value table", r'3 "STOPPED" 4 "FAULT"', '3 "FAULT" 4 "STOPPED"'),
    ("value removed", r'13 "lift" 14 "params" 15 "arm_timeout" ;', '13 "lift" ;'),
]


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    table = json.loads(subprocess.run([sys.argv[1]], check=True, capture_output=True, text=True).stdout)
    dbc = sys.argv[2]
    errs = compare(table, load_dbc(dbc))
    nsig = sum(len(m["signals"]) for m in table["messages"])
    for e in errs:
        print("MISMATCH:", e)
    if errs:
        print(f"FAIL: {len(errs)} mismatches between the C table and {dbc}")
        return 1
    print(f"OK: {len(table['messages'])} messages, {nsig} signals match {dbc}; test frames decode alike")
    if "--mutations" in sys.argv:
        text = open(dbc).read()
        bad = 0
        with tempfile.TemporaryDirectory() as tmp:
            for what, rx, rep in MUTATIONS:
                mutated, n = re.subn(rx, rep, text, count=1)
                if n != 1:
                    print(f"mutation '{what}': pattern not found in the DBC (update the test)")
                    bad += 1
                    continue
                p = os.path.join(tmp, "m.dbc")
                open(p, "w").write(mutated)
                e = compare(table, load_dbc(p))
                print(f"mutation '{what}': {'detected (' + e[0] + ')' if e else 'NOT DETECTED'}")
                bad += 0 if e else 1
        if bad:
            print(f"FAIL: {bad} DBC mutations not detected")
            return 1
        print(f"OK: all {len(MUTATIONS)} DBC mutations detected")
    return 0


if __name__ == "__main__":
    sys.exit(main())
