#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""qemu_store_test.py - the parameter store on the emulated STM32F405 (label qemu).

  qemu_store_test.py --root R --host-bin B --emu-build D

Copies A and B are placed in flash sectors 10 and 11 with QEMU's
`-device loader` (what `upright-store image --layout slot` makes, then
corrupted here), and the emulation image (--store) loads them as the board
image does at boot. Its semihosted line "upright-emu: store RESULT source S
seq N entries E copies A B" must name the right copy for each case: the
newer valid copy; a bit flip, a torn write (magic erased), a wrong layout
version and an out-of-range value (CRC re-sealed; a ctl.kp and a cal.*
one) each detected and the other copy taken; a stored calibration (cal.*)
changes the ride's output (it is applied); both copies bad -> defaults, FW_STORE_INVALID. With both
bad, the vehicle (a simulated ride, --arm --clear: an operator asking to
arm and to clear faults all along) must never enable the motors and end in
FAULT with stop reason 14 (params); with a valid copy the same ride arms.
"""
import argparse
import os
import re
import struct
import subprocess
import sys
import tempfile
import zlib

SLOT = 4096
ADDR_A, ADDR_B = 0x080C0000, 0x080E0000


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def run(cmd):
    print("+ " + " ".join(cmd), flush=True)
    return subprocess.run(cmd, capture_output=True, text=True)


def reseal(b):
    n = struct.unpack_from("<I", b, 8)[0]
    struct.pack_into("<I", b, n - 4, zlib.crc32(bytes(b[:n - 4])) & 0xFFFFFFFF)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--host-bin", required=True)
    ap.add_argument("--emu-build", required=True)
    a = ap.parse_args()
    elf = os.path.join(a.emu_build, "firmware/stm32f405/upright-stm32f405.elf")
    store = os.path.join(a.host_bin, "upright-store")
    with tempfile.TemporaryDirectory(prefix="upright-store-") as tmp:
        csv = os.path.join(tmp, "ride.csv")
        r = run(["/usr/bin/python3", os.path.join(os.path.dirname(__file__), "make_vehicle_trace.py"), csv])
        if r.returncode != 0:
            fail("make_vehicle_trace.py: " + r.stderr)
        upti = os.path.join(tmp, "ride.upti")
        r = run([os.path.join(a.host_bin, "upright-trace2bin"), csv, upti])
        if r.returncode != 0:
            fail("upright-trace2bin: " + r.stderr)
        blocks = {}
        # "c": copy A's parameters and a calibration (cal.* rows of the table)
        cal = ["--set", "cal.gyr_bias_y=0.004", "--set", "cal.acc_offset_x=0.05", "--set", "cal.acc_m_11=1.02"]
        for name, seq, kp, extra in (("a", 1, 910, []), ("b", 2, 920, []), ("c", 1, 910, cal)):
            path = os.path.join(tmp, name + ".bin")
            r = run([store, "image", "--layout", "slot", "--seq", str(seq), "--set", "ctl.kp=%d" % kp] + extra +
                    ["-o", path])
            if r.returncode != 0:
                fail("upright-store image: " + r.stdout + r.stderr)
            blocks[name] = bytearray(open(path, "rb").read())
            if len(blocks[name]) != SLOT:
                fail("a slot image of %d bytes" % len(blocks[name]))
        A, B = blocks["a"], blocks["b"]
        erased = bytearray(b"\xff" * SLOT)
        flip = bytearray(B)
        flip[100] ^= 0x04
        torn = bytearray(B)
        torn[0:4] = b"\xff\xff\xff\xff"
        ver = bytearray(B)
        struct.pack_into("<I", ver, 4, 2)
        reseal(ver)
        rng = bytearray(B)
        # ctl.kp (id 100) entry: find it and write 1e9 (range 0..1e4)
        count = struct.unpack_from("<I", rng, 16)[0]
        for i in range(count):
            off = 20 + 8 * i
            if struct.unpack_from("<H", rng, off)[0] == 100:
                struct.pack_into("<f", rng, off + 4, 1e9)
        reseal(rng)
        # the calibration out of range (cal.gyr_bias_x, id 400: |x| <= 0.5 rad/s), CRC re-sealed
        badcal = bytearray(B)
        for i in range(count):
            off = 20 + 8 * i
            if struct.unpack_from("<H", badcal, off)[0] == 400:
                struct.pack_into("<f", badcal, off + 4, 0.75)
        reseal(badcal)
        C = blocks["c"]
        bad_a = bytearray(A)
        bad_a[60] ^= 0x80
        cases = [
            ("A only", A, erased, "ok source A seq 1", "valid empty"),
            ("A and newer B", A, B, "ok source B seq 2", "valid valid"),
            ("B bit flip", A, flip, "fallback source A seq 1", "valid bad_crc"),
            ("B torn write", A, torn, "ok source A seq 1", "valid torn"),
            ("B wrong version", A, ver, "fallback source A seq 1", "valid bad_version"),
            ("B out-of-range kp", A, rng, "fallback source A seq 1", "valid bad_value"),
            ("A calibrated", C, erased, "ok source A seq 1", "valid empty"),
            ("B out-of-range cal", C, badcal, "fallback source A seq 1", "valid bad_value"),
            ("both bad", bad_a, ver, "invalid source - seq 0", "bad_crc bad_version"),
            ("both erased", erased, erased, "empty source - seq 0", "empty empty"),
        ]
        ok = 0
        armed = {}
        outs = {}
        for name, sa, sb, want, copies in cases:
            fa, fb = os.path.join(tmp, "slot_a.bin"), os.path.join(tmp, "slot_b.bin")
            open(fa, "wb").write(bytes(sa))
            open(fb, "wb").write(bytes(sb))
            out = os.path.join(tmp, "out.upto")
            semi = "enable=on,target=native,arg=upright,arg=%s,arg=%s,arg=--store,arg=--arm,arg=--clear" % (upti, out)
            r = run(["timeout", "60", "qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
                     "-serial", "none", "-icount", "shift=0", "-semihosting-config", semi,
                     "-device", "loader,file=%s,addr=0x%08x" % (fa, ADDR_A),
                     "-device", "loader,file=%s,addr=0x%08x" % (fb, ADDR_B), "-kernel", elf])
            msg = r.stdout + r.stderr
            m = re.search(r"upright-emu: store (\S+ source \S seq \d+) entries \d+ copies (\S+ \S+)", msg)
            en = re.search(r"steps with motors enabled (\d+)", msg)
            fin = re.search(r"final supervisor state (\d+) reason (\d+)", msg)
            got = "%s / %s" % (m.group(1), m.group(2)) if m else "no store line"
            print("  %-18s status %d: %s; motors enabled %s steps, final %s" %
                  (name, r.returncode, got, en.group(1) if en else "?", fin.groups() if fin else "?"))
            if r.returncode != 0 or not m or not en or not fin:
                print(msg[-2000:])
                fail("%s: the image did not run to the end with its store line" % name)
            if m.group(1) != want or m.group(2) != copies:
                fail("%s: got '%s', expected '%s / %s'" % (name, got, want, copies))
            armed[name] = (int(en.group(1)), int(fin.group(1)), int(fin.group(2)))
            outs[name] = open(out, "rb").read()
            ok += 1
        n_bad, st_bad, why_bad = armed["both bad"]
        if n_bad != 0 or st_bad != 4 or why_bad != 14:
            fail("both copies bad: motors enabled %d steps, final state %d reason %d (want 0, FAULT 4, params 14)"
                 % armed["both bad"])
        if armed["B bit flip"][0] == 0 or armed["both erased"][0] == 0:
            fail("with a valid copy (or a never-written store) the same ride must arm")
        # the stored calibration is applied on the MCU: the same ride with the same
        # parameters but the calibration gives another output; the fallback from a bad
        # calibration runs on copy A's (the calibrated one) exactly
        if outs["A calibrated"] == outs["A only"]:
            fail("the stored calibration changed nothing in the emulated image's output")
        if outs["B out-of-range cal"] != outs["A calibrated"]:
            fail("the fallback from an out-of-range calibration did not run on copy A")
    print("PASS: %d store cases on the emulated MCU; both copies bad never arms (FAULT, reason params); "
          "a valid or empty store arms; the stored calibration is applied, a bad one falls back" % ok)


if __name__ == "__main__":
    main()
