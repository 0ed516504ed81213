#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""test_layers.py - the include graph of the tree follows the layer order
(tools/layers), the README's layer table matches the graph, and
tools/layers finds each kind of upward include and each README mismatch.

  test_layers.py ROOT
1. tools/layers on the real tree with --readme README.md: exit 0, no
   violation, and it saw at least the includes of fusion.h by the filter
   and of hal.h by the backends.
2. On copies of the tree, each with one include added (the maths including
   the filter, a backend including tools/, the step including host_tests/,
   one backend including another, telemetry including the step's main,
   an include of no file, an ambiguous name; and one the rule allows but
   the README's row does not name): exit 1, naming file:line.
3. On copies of the README, each with one row changed (includes naming a
   layer the graph lacks, missing one it has, a rule column that allows
   too much or too little, files put in the wrong layer, an unknown layer
   name, a folder missing from the folder table): exit 1, naming
   README.md:line; and a source file that no row names.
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


def run(root, readme=None):
    cmd = ["/usr/bin/python3", LAYERS, "--root", root, "--graph"] + (["--readme", readme] if readme else [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


README = os.path.join(ROOT, "README.md")
rc, out = run(ROOT, README)
print(out)
check(rc == 0 and " 0 violation(s)" in out, "the tree has no upward include and README.md's layer table matches it")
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
    ("firmware/telemetry/tlm.c", '#include "fusion_math.h"', "layer telemetry includes layer maths "
     "(firmware/telemetry/tlm.c:2), which the row's includes do not name"),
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
        rc, out = run(copy, README)
        check(rc == 1 and ("%s:2" % rel) in out and expect in out, "%s + %s: %s" % (rel, line, expect))

# README rows: (the row's text, its replacement, what tools/layers says)
ROWS = [
    ("| telemetry | `firmware/telemetry/` | app, hal | maths |", "| telemetry | `firmware/telemetry/` | app, hal, maths | nothing |",
     "layer telemetry: the row's includes name maths, which no file of the layer includes"),
    ("| backend | `hal/host/`, `hal/stm32f405/`, `hal/linux/`, `hal/sim/` | driver, hal |",
     "| backend | `hal/host/`, `hal/stm32f405/`, `hal/linux/`, `hal/sim/` | hal |",
     "layer backend includes layer driver (hal/"),
    ("| tools | `tools/` | telemetry, app, fusion, control, backend, hal, maths | driver, main |",
     "| tools | `tools/` | telemetry, app, fusion, control, backend, hal, maths | driver |",
     "layer tools may include main (tools/layers), which the row names in neither column"),
    ("| fusion, control | `fusion/`, `control/` | maths | nothing |", "| fusion, control | `fusion/`, `control/` | maths | hal |",
     "layer control/fusion: the row allows hal, which the rule (tools/layers) forbids"),
    ("`hal/icm20948/`, `hal/hall/`: a", "`hal/icm20948/`, `hal/hall/`, `hal/sim/`: a",
     "`hal/sim/` puts hal/sim/sim_board.c in layer driver, but it is in layer backend"),
    ("| tests | `host_tests/` |", "| tests | host_tests |",
     "host_tests/common/tcase.h: no row of README.md's layer table names it (layer tests)"),
    ("| app | `firmware/app/` | fusion, control, hal, maths |", "| app | `firmware/app/` | fusion, control, hal, math |",
     "'math' is no layer name"),
    ("| `tools/` | `upright.dbc`", "| `tool/` | `upright.dbc`", "the folder table lacks `tools/`"),
]
with tempfile.TemporaryDirectory() as tmp:
    text = open(README, encoding="utf-8").read()
    for i, (old, new, expect) in enumerate(ROWS):
        check(text.count(old) == 1, "README.md holds the row %s once" % old)
        path = os.path.join(tmp, "README.md")
        open(path, "w", encoding="utf-8").write(text.replace(old, new))
        no = text[:text.find(old)].count("\n") + 1
        rc, out = run(ROOT, path)
        named = ("README.md:%d: " % no) in out or "README.md: " in out or ": no row of README.md" in out
        check(rc == 1 and named and expect in out, "README row %d: %s" % (i, expect))
        if rc != 1 or expect not in out:
            print(out)
    rc, out = run(ROOT, os.path.join(tmp, "no_such_README.md"))
    check(rc == 2 and "cannot read" in out, "an unreadable README is bad usage (exit 2)")

print("%d check(s) failed" % failed)
sys.exit(1 if failed else 0)
