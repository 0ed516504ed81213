#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""test_layers.py - the include graph of the tree follows the layer order
(tools/layers), and tools/layers finds each kind of upward include.

  test_layers.py ROOT
1. tools/layers on the real tree: exit 0, no violation, and it saw at least
   the includes of fusion.h by the filter and of hal.h by the backends.
2. On copies of the tree, each with one include added (the maths including
   the filter, a backend including tools/, the step including host_tests/,
   one backend including another, telemetry including the step's main,
   an include of no file, an ambiguous name): exit 1, naming file:line.
"""
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = sys.argv[1]
LAYERS = os.path.join(ROOT, "tools", "layers")
failed = 0


def check(cond, what):
    global failed
    print(("ok   " if cond else "FAIL ") + what)
    failed += 0 if cond else 1


def run(root):
    r = subprocess.run(["/usr/bin/python3", LAYERS, "--root", root, "--graph"], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


rc, out = run(ROOT)
print(out)
check(rc == 0 and " 0 violation(s)" in out, "the tree has no upward include")
check("fusion           -> fusion" in out and "hal/sim          -> hal" in out,
      "the graph holds the filter's and the simulated board's includes")

CASES = [
    ("fusion/fusion_quat.h", '#include "fusion.h"', "layer maths must not include layer fusion"),
    ("hal/sim/sim_board.c", '#include "sim_run.h"', "layer hal/sim must not include layer tools"),
    ("firmware/app/fw_app.c", '#include "tcase.h"', "layer app must not include layer tests"),
    ("hal/sim/sim_model.c", '#include "hal_host.h"', "layer hal/sim must not include layer hal/host"),
    ("firmware/telemetry/tlm.c", '#include "fw_linux_sim.h"', "layer telemetry must not include layer main/linux"),
    ("control/ctl_balance.c", '#include "fusion.h"', "layer control must not include layer fusion"),
    ("hal/icm20948/icm20948.c", '#include "hal_stm32f405.h"', "layer driver/icm20948 must not include layer hal/stm32f405"),
    ("hal/hal_imu.h", '#include "fusion_math.h"', "layer hal must not include layer maths"),
    ("hal/hal_status.h", '#include "hal_bus.h"', "layer status must not include layer hal"),
    ("fusion/fusion.c", '#include "hal_imu.h"', "layer fusion must not include layer hal"),
    ("fusion/fusion.c", '#include "no_such_header.h"', "which is no file of the tree"),
    ("control/ctl_balance.c", '#include "check.h"', "which is ambiguous"),
]
with tempfile.TemporaryDirectory() as tmp:
    for i, (rel, line, expect) in enumerate(CASES):
        copy = os.path.join(tmp, "t%d" % i)
        for d in ("fusion", "control", "hal", "firmware", "tools", "host_tests"):
            shutil.copytree(os.path.join(ROOT, d), os.path.join(copy, d),
                            ignore=shutil.ignore_patterns("data", "golden", "*.gz", "*.png"))
        path = os.path.join(copy, rel)
        text = open(path).read().splitlines(True)
        text.insert(1, line + "\n")  # line 2
        open(path, "w").write("".join(text))
        rc, out = run(copy)
        check(rc == 1 and ("%s:2: " % rel) in out and expect in out, "%s + %s: %s" % (rel, line, expect))

print("%d check(s) failed" % failed)
sys.exit(1 if failed else 0)
