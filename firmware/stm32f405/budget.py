#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""budget.py - memory budget of the STM32F405 image, from its map file, the
size output and GCC's -fcallgraph-info=su call graphs (.ci files).

Prints: flash (whole image: vectors + code + rodata + .data load), static RAM
(.data + .bss, and with the reserved stacks), the flash of fusion and of
control (input sections of libupright_fusion.a / libupright_control.a placed
in flash, each against its own budget, built at plain -Os),
the worst-case stack of fw_app_step (on the thread stack): its own frame plus
the deepest call chain; an indirect call (the HAL callbacks) counts as the
deepest of every function defined in the HAL backend, IMU driver, telemetry,
firmware main (a safe upper bound), and the worst-case handler stack: every
exception level that can nest (SysTick < hall EXTI < priority-0 interrupts
and faults < HardFault < NMI), each a 104-byte FPU exception frame plus its deepest
handler. Functions without call-graph info (newlib memcpy/strlen) count 0
bytes and are listed.

  budget.py --map X.map --elf X.elf --build BUILD_DIR [--size arm-none-eabi-size]
            [--report-only] [--check all|image|core] [--flash-max 49152] [--fusion-max 7168]
            [--control-max 3584] [--ram-max 16384]
Exit 0 when within the budgets (or --report-only), 1 over budget, 2 bad input.
"""
import argparse
import glob
import os
import re
import subprocess
import sys


def section_sizes(size_tool, elf):
    out = subprocess.run([size_tool, "-A", elf], check=True, capture_output=True, text=True).stdout
    sizes = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)", line)
        if m:
            sizes[m.group(1)] = int(m.group(2))
    return sizes


FLASH_OUT = (".isr_vector", ".text", ".ARM.exidx", ".data")


def core_flash(map_path):
    """Bytes of fusion and control input sections placed in flash sections."""
    text = open(map_path, encoding="utf-8", errors="replace").read()
    start = text.find("Linker script and memory map")
    if start < 0:
        raise ValueError("no memory map in " + map_path)
    lines = text[start:].splitlines()
    per_lib = {"fusion": 0, "control": 0}
    out_sec = None
    pending = None
    for line in lines:
        m = re.match(r"^(\.\S+)\s", line) or re.match(r"^(\.\S+)$", line)
        if m and not line.startswith(" "):
            out_sec = m.group(1)
            continue
        m = re.match(r"^ (\.\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
        if m:
            name, size, obj = m.group(1), int(m.group(3), 16), m.group(4)
        else:
            m1 = re.match(r"^ (\.\S+)$", line)
            if m1:
                pending = m1.group(1)
                continue
            m2 = re.match(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", line)
            if not (m2 and pending):
                pending = None
                continue
            name, size, obj = pending, int(m2.group(2), 16), m2.group(3)
            pending = None
        if out_sec not in FLASH_OUT:
            continue
        for lib in per_lib:
            if "libupright_%s.a(" % lib in obj:
                per_lib[lib] += size
    return per_lib


NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def load_callgraph(build):
    frames, edges, files = {}, {}, {}
    for ci in glob.glob(os.path.join(build, "**", "*.ci"), recursive=True):
        if "CompilerId" in ci:
            continue
        txt = open(ci, encoding="utf-8", errors="replace").read()
        for title, label in NODE.findall(txt):
            m = re.search(r"\\n(\d+) bytes \(([a-z, ]+)\)", label)
            if not m:
                continue
            frames[title] = (int(m.group(1)), m.group(2))
            parts = label.split("\\n")
            files[title] = parts[1].split(":")[0] if len(parts) > 1 else ""
        for src, dst in EDGE.findall(txt):
            edges.setdefault(src, []).append(dst)
    return frames, edges, files


def worst_stack(root, frames, edges, files):
    indirect = [t for t, f in files.items()
                if re.search(r"/(hal/stm32f405|hal/icm20948|firmware/stm32f405|firmware/telemetry)/", f)
                and "init" not in t and "Reset_Handler" not in t and not t.endswith(":reset_c") and t != "main"]
    unknown, dynamic = set(), set()

    def resolve(name):
        if name in frames:
            return name
        return name  # external symbol without info

    def walk(fn, path):
        if fn == "__indirect_call":
            best, chain = 0, ["<indirect>"]
            for t in indirect:
                if t in path:
                    continue
                s, c = walk(t, path | {t})
                if s > best:
                    best, chain = s, ["<indirect>"] + c
            return best, chain
        fn = resolve(fn)
        if fn not in frames:
            unknown.add(fn)
            return 0, [fn + "(?)"]
        own, kind = frames[fn]
        if "dynamic" in kind and "bounded" not in kind:
            dynamic.add(fn)
        best, chain = 0, []
        for d in edges.get(fn, []):
            if d in path:
                continue
            s, c = walk(d, path | {d})
            if s > best:
                best, chain = s, c
        return own + best, [fn.split(":")[-1] + "(%d)" % own] + chain

    total, chain = walk(root, {root})
    return total, chain, sorted(unknown), sorted(dynamic)


SOFT = re.compile(r"<(__aeabi_d\w+|__aeabi_f2d|__aeabi_[iu]i2d|__aeabi_[ul]*2d|__aeabi_f2u?lz|"
                  r"sqrtf?|sinf?|cosf?|atan2f?|asinf?|expf?|logf?|powf?)>")


def soft_float_calls(elf):
    """{callee: set(callers)} of software double helpers and libm calls."""
    out = subprocess.run(["arm-none-eabi-objdump", "-d", elf], check=True, capture_output=True,
                         text=True).stdout
    calls, fn, vsqrt = {}, None, 0
    for line in out.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            fn = m.group(1)
            continue
        if "vsqrt.f32" in line:
            vsqrt += 1
        if "\tbl" not in line and "\tb.w" not in line and "\tb\t" not in line:
            continue
        m = SOFT.search(line)
        if m and fn and not SOFT.fullmatch("<%s>" % fn):
            calls.setdefault(m.group(1), set()).add(fn)
    return calls, vsqrt


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", required=True)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--size", default="arm-none-eabi-size")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--check", choices=["all", "image", "core"], default="all",
                    help="image: flash, RAM, stack; core: fusion and control flash")
    ap.add_argument("--flash-max", type=int, default=48 * 1024)
    # Issue 10's budgets at plain -Os (no per-file flags): fusion 7 KB (its
    # odometry, slip detection and the IMU calibration included), control 3.5 KB.
    ap.add_argument("--fusion-max", type=int, default=7168)
    ap.add_argument("--control-max", type=int, default=3584)
    ap.add_argument("--ram-max", type=int, default=16 * 1024)
    a = ap.parse_args()
    try:
        sz = section_sizes(a.size, a.elf)
        core = core_flash(a.map)
        frames, edges, files = load_callgraph(a.build)
    except (OSError, ValueError, subprocess.CalledProcessError) as e:
        print("budget: %s" % e, file=sys.stderr)
        return 2
    flash = sum(sz.get(s, 0) for s in FLASH_OUT)
    ram = sz.get(".data", 0) + sz.get(".bss", 0)
    stack_res = sz.get(".stack", 0)      # the thread stack (PSP): the step runs on it
    hstack_res = sz.get(".hstack", 0)    # the handler stack (MSP)
    ok_img, ok_core = True, True
    print("budget: flash %d B (%.1f KB) of %d B max" % (flash, flash / 1024, a.flash_max))
    ok_img &= flash <= a.flash_max
    for lib, cap in (("fusion", a.fusion_max), ("control", a.control_max)):
        print("budget: %s flash %d B (%.2f KB) of %d B max" % (lib, core[lib], core[lib] / 1024, cap))
        ok_core &= 0 < core[lib] <= cap
    print("budget: static RAM %d B (.data %d + .bss %d) of %d B max; + reserved stacks %d + %d (handlers) = %d B"
          % (ram, sz.get(".data", 0), sz.get(".bss", 0), a.ram_max, stack_res, hstack_res,
             ram + stack_res + hstack_res))
    ok_img &= ram <= a.ram_max
    if "fw_app_step" in frames:
        total, chain, unknown, dynamic = worst_stack("fw_app_step", frames, edges, files)
        print("budget: worst-case stack of fw_app_step %d B: %s" % (total, " -> ".join(chain)))
        if unknown:
            print("budget:   counted as 0 B (no call-graph info): %s" % ", ".join(unknown))
        if dynamic:
            print("budget:   unbounded dynamic frames: %s" % ", ".join(dynamic))
            ok_img = False
        ok_img &= total <= stack_res or stack_res == 0
    else:
        print("budget: no call graph for fw_app_step (build without -fcallgraph-info?)")
        ok_img = False
    if hstack_res:
        # The handler stack (MSP): every exception level that can nest, each
        # an exception frame with the FPU context (26 words) plus the deepest
        # of its handlers: SysTick (priority 4) < the hall EXTI handlers (1) <
        # the TIM1 break, any other interrupt and the configurable faults
        # (priority 0) < HardFault < NMI.
        def title(name):
            hits = [t for t in frames if t == name or t.endswith(":" + name)]
            return hits[0] if hits else None
        levels = [["SysTick_Handler"],
                  ["EXTI9_5_IRQHandler", "EXTI15_10_IRQHandler"],   # hall edges, priority 1
                  ["TIM1_BRK_TIM9_IRQHandler", "Default_Handler", "memmanage_handler", "busfault_handler",
                   "usagefault_handler"],
                  ["HardFault_Handler"], ["nmi_handler"]]
        need, parts, missing = 0, [], []
        for level in levels:
            best, who = 0, None
            for h in level:
                t = title(h)
                if t is None:
                    missing.append(h)
                    continue
                s, _, _, dyn = worst_stack(t, frames, edges, files)
                ok_img &= not dyn
                if s >= best:
                    best, who = s, h
            need += 104 + best
            parts.append("%s(104 + %d)" % (who, best))
        print("budget: worst-case handler stack %d B of %d: %s" % (need, hstack_res, " < ".join(parts)))
        if missing:
            print("budget:   no call-graph info for handlers: %s" % ", ".join(missing))
            ok_img = False
        ok_img &= need <= hstack_res
    calls, vsqrt = soft_float_calls(a.elf)
    core_soft = sorted({c for cs in calls.values() for c in cs if re.match(r"(fusion|ctl)_", c)})
    print("budget: vsqrt.f32 instructions %d; software double / libm calls: %s"
          % (vsqrt, "; ".join("%s from %s" % (k, ", ".join(sorted(v))) for k, v in sorted(calls.items()))
             or "none"))
    if core_soft or any(k.startswith("sqrt") for k in calls):
        print("budget:   fusion/control must not use software double or libm: %s" % ", ".join(core_soft))
        ok_img = False
    ok = {"all": ok_img and ok_core, "image": ok_img, "core": ok_core}[a.check]
    if not ok:
        print("budget: OVER BUDGET" if not a.report_only else "budget: over budget (report only)")
    return 0 if ok or a.report_only else 1


if __name__ == "__main__":
    sys.exit(main())
