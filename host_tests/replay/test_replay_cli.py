#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Command-line tests of upright-replay, upright-trace2bin and upright-bin2csv.

usage: test_replay_cli.py BIN_DIR DATA_DIR TMP_DIR CASE

Each CASE is one ctest test (label replay). They check bad input (exit 2,
"file:line: message", complete rows only, no output file left behind), NaN /
over-range samples and time going backwards (row kept, SAMPLE_REJECTED in
flags), gzip and stdin input, permuted columns, the configuration file, and
the binary trace converters. Inputs are built from the committed BROAD
excerpt, so the fusion is initialised when the damage is done.
"""
import gzip
import os
import subprocess
import sys

BIN, DATA, TMP, CASE = sys.argv[1:5]
REPLAY = os.path.join(BIN, "upright-replay")
T2B = os.path.join(BIN, "upright-trace2bin")
B2C = os.path.join(BIN, "upright-bin2csv")
EXCERPT = os.path.join(DATA, "broad_02_slow_rotation_excerpt.csv.gz")
HEADER = "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags"
F_SAMPLE_REJECTED = 8
F_INITIALISING = 1

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def tmp(name):
    return os.path.join(TMP, name)


def run(args, stdin=None):
    p = subprocess.run(args, input=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


def excerpt_lines(n=None):
    with gzip.open(EXCERPT, "rt") as f:
        lines = f.read().splitlines()
    return lines if n is None else lines[: n + 1]


def write(name, lines):
    p = tmp(name)
    with open(p, "w") as f:
        f.write("\n".join(lines) + "\n")
    return p


def rows_of(out):
    """Output text -> list of field lists (header checked)."""
    lines = out.split("\n")
    check(lines[0] == HEADER, "output header")
    check(out.endswith("\n"), "output ends with a complete line")
    body = [l for l in lines[1:] if l]
    for l in body:
        if len(l.split(",")) != 12:
            check(False, f"complete 12-field row: {l!r}")
            break
    return [l.split(",") for l in body]


def expect_bad(path, n_good, msg_part, lineno):
    """Replay of PATH stops with exit 2 and FILE:LINE: msg, stdout keeps the
    n_good complete rows before; with -o nothing is left behind."""
    rc, out, err = run([REPLAY, "--quiet", path])
    check(rc == 2, f"exit status 2 (got {rc}) for {path}")
    check(f"{path}:{lineno}: " in err, f"'{path}:{lineno}:' in message {err!r}")
    check(msg_part in err, f"'{msg_part}' in message {err!r}")
    rows = rows_of(out) if out else []
    check(len(rows) == n_good, f"{n_good} complete rows written before the error (got {len(rows)})")
    o = tmp("out.csv")
    with open(o, "w") as f:
        f.write("previous content\n")
    rc2, out2, err2 = run([REPLAY, "--quiet", path, "-o", o])
    check(rc2 == 2, f"exit 2 with -o (got {rc2})")
    check(open(o).read() == "previous content\n", "existing output file untouched on error")
    check(not os.path.exists(o + ".tmp") and leftovers(TMP) == [], "no temporary file left on error")
    os.unlink(o)
    rc3, _, _ = run([REPLAY, "--quiet", path, "-o", o])
    check(rc3 == 2 and not os.path.exists(o), "no output file created on error")


def case_bad_token():
    L = excerpt_lines(3000)
    f = L[2500].split(",")
    f[5] = "9.8e"  # acc_y
    L[2500] = ",".join(f)
    expect_bad(write("bad_token.csv", L), 2499, "bad number '9.8e' in column 'acc_y'", 2501)


def case_field_count():
    L = excerpt_lines(3000)
    L[2000] = L[2000].rsplit(",", 1)[0]
    expect_bad(write("field_count.csv", L), 1999, "wrong field count: 14 fields, the header has 15", 2001)


def case_missing_column():
    L = excerpt_lines(100)
    for col in ("t_s", "gyr_z", "acc_x"):
        hdr = L[0].split(",")
        i = hdr.index(col)
        M = [",".join(r.split(",")[:i] + r.split(",")[i + 1:]) for r in L]
        expect_bad(write(f"missing_{col}.csv", M), 0, f"missing required column '{col}'", 1)


def case_empty_file():
    expect_bad(write_raw("empty.csv", ""), 0, "empty file", 1)


def write_raw(name, text):
    p = tmp(name)
    with open(p, "w") as f:
        f.write(text)
    return p


def case_header_only():
    expect_bad(write("header_only.csv", excerpt_lines(0)), 0, "no data rows", 2)


def replay_rows(path, *opts):
    rc, out, err = run([REPLAY, "--quiet", *opts, path])
    check(rc == 0, f"replay {path} exit 0 (got {rc}: {err.strip()})")
    return out


def case_nan_overrange():
    L = excerpt_lines(4000)
    bad = {}
    hdr = L[0].split(",")

    def damage(row, col, val):
        f = L[row].split(",")
        f[hdr.index(col)] = val
        L[row] = ",".join(f)
        bad[row] = col

    damage(2500, "gyr_x", "nan")
    damage(2600, "acc_z", "inf")
    damage(2700, "gyr_y", "-nan")
    damage(2800, "acc_x", "1e6")    # over-range accelerometer
    damage(2900, "gyr_z", "1000")   # over-range gyro
    out = replay_rows(write("nan.csv", L))
    rows = rows_of(out)
    check(len(rows) == 4000, f"every row kept ({len(rows)} of 4000)")
    for r, col in bad.items():
        fl = int(rows[r - 1][11])
        check(fl & F_SAMPLE_REJECTED, f"row {r} ({col} damaged) flagged SAMPLE_REJECTED (flags {fl})")
        check(not fl & F_INITIALISING, f"filter initialised at row {r}")
        prev = int(rows[r - 2][11])
        check(not prev & F_SAMPLE_REJECTED, f"row {r - 1} (good) not rejected (flags {prev})")
    for i, r in enumerate(rows):
        if any(v in ("nan", "-nan", "inf", "-inf") for v in r[1:11]):
            check(False, f"output row {i + 1} finite: {r}")
            break
    clean = rows_of(replay_rows(write("clean.csv", excerpt_lines(4000))))
    check(clean[2400] == rows[2400], "rows before the damage identical to the clean run")


def case_time_backwards():
    L = excerpt_lines(3000)
    f = L[2500].split(",")
    f[0] = "1.0"  # far in the past
    L[2500] = ",".join(f)
    f = L[2600].split(",")
    f[0] = L[2599].split(",")[0]  # duplicate timestamp
    L[2600] = ",".join(f)
    rows = rows_of(replay_rows(write("back.csv", L)))
    check(len(rows) == 3000, "every row kept")
    check(rows[2499][0] == "1.000000", f"t_s passed on as given ({rows[2499][0]})")
    check(int(rows[2499][11]) & F_SAMPLE_REJECTED, f"time going backwards flagged ({rows[2499][11]})")
    check(int(rows[2599][11]) & F_SAMPLE_REJECTED, f"repeated timestamp flagged ({rows[2599][11]})")
    check(not int(rows[2500][11]) & (F_SAMPLE_REJECTED | F_INITIALISING),
          f"next good row accepted ({rows[2500][11]})")


def case_gzip_stdin():
    plain = write("plain.csv", excerpt_lines())
    ref = replay_rows(EXCERPT)
    check(len(rows_of(ref)) == len(excerpt_lines()) - 1, "one output row per input row")
    check(replay_rows(plain) == ref, "plain file == gz file")
    with open(EXCERPT, "rb") as f:
        gz = f.read()
    with open(plain, "rb") as f:
        txt = f.read()
    for name, data in (("gz on stdin", gz), ("plain on stdin", txt)):
        rc, out, err = run([REPLAY, "--quiet", "-"], stdin=data)
        check(rc == 0 and out == ref, f"{name} gives the same output ({rc} {err.strip()})")
    rc, out, err = run([REPLAY, "--quiet", "-", "-o", "-"], stdin=b"t_s,gyr_x\n")
    check(rc == 2 and "<stdin>:1: missing required column 'gyr_y'" in err, f"stdin named in errors: {err!r}")
    o = tmp("o.csv")
    rc, out, err = run([REPLAY, "--quiet", EXCERPT, "-o", o])
    check(rc == 0 and out == "" and open(o).read() == ref, "-o FILE holds the output")
    check(not os.path.exists(o + ".tmp") and leftovers(TMP) == [], "no temporary file left after success")
    # truncated gzip: an error, not a shorter trace
    cut = tmp("cut.csv.gz")
    with open(cut, "wb") as f:
        f.write(gz[: len(gz) // 2])
    rc, out, err = run([REPLAY, "--quiet", cut, "-o", tmp("cut.out")])
    check(rc == 2 and "gzip" in err and not os.path.exists(tmp("cut.out")), f"truncated gz refused: {err!r}")


def case_permuted():
    L = excerpt_lines()
    hdr = L[0].split(",")
    order = [14, 9, 3, 0, 12, 6, 1, 8, 4, 11, 2, 7, 5, 13, 10]
    assert sorted(order) == list(range(15))
    P = [",".join(r.split(",")[i] for i in order) for r in L]
    check(P[0].split(",")[3] == "t_s", "t_s moved")
    perm = write("perm.csv", P)
    # also drop the ground-truth columns (ignored anyway) and add a text column
    keep = [i for i, n in enumerate(hdr) if not n.startswith("gt_")]
    Q = [",".join([r.split(",")[i] for i in keep] + ["note" if k == 0 else "x y"]) for k, r in enumerate(L)]
    nogt = write("nogt.csv", Q)
    ref = replay_rows(EXCERPT)
    check(replay_rows(perm) == ref, "permuted columns: identical output")
    check(replay_rows(nogt) == ref, "extra/missing optional columns: identical output")
    ref6 = replay_rows(EXCERPT, "--6d")
    check(ref6 != ref, "--6d changes the output")
    nomag = write("nomag.csv", [",".join(r.split(",")[:7]) for r in L])
    check(replay_rows(nomag) == ref6, "a trace without mag columns runs 6D")


def case_config():
    ref = replay_rows(EXCERPT)
    rc, tmpl, _ = run([REPLAY, "--print-config"])
    check(rc == 0 and "acc_sigma =" in tmpl and "drift_tau_s =" in tmpl, "--print-config")
    # every field of fusion_settings_t (parsed from fusion.h) can be set in a config file
    import re
    hdr = open(os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "fusion", "fusion.h")).read()
    body = re.search(r"typedef struct fusion_settings \{(.*?)\} fusion_settings_t;", hdr, re.S).group(1)
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    fields = re.findall(r"\b(?:float|uint8_t|uint16_t|uint32_t|int)\s+([^;]+);", body)
    names = [n.strip().split("[")[0] for decl in fields for n in decl.split(",")]
    # the settings (rate_hz aside) are declared by the X-macro list FUSION_SETTINGS
    xlist = re.search(r"#define FUSION_SETTINGS\(X\)(.*?)\n\n", hdr, re.S).group(1)
    names += re.findall(r"\bX\((\w+),", xlist)
    check(len(names) >= 20, f"parsed fusion_settings_t fields: {names}")
    cfg_names = [l.lstrip("# ").split(" =")[0] for l in tmpl.splitlines() if " = " in l]
    for n in names:
        check(n in cfg_names, f"setting '{n}' of fusion_settings_t known to the config reader")
    check(set(cfg_names) <= set(names), f"config names all exist in fusion.h: {set(cfg_names) - set(names)}")
    c = write_raw("defaults.cfg", "# all defaults\n" + tmpl)
    check(replay_rows(EXCERPT, "--config", c) == ref, "config with the defaults: identical output")
    c = write_raw("changed.cfg", "acc_sigma = 0.05   # trust the accelerometer more\ndrift_tau_s = 100 200 300\n")
    check(replay_rows(EXCERPT, "--config", c) != ref, "a changed setting changes the output")
    c = write_raw("rate.cfg", "rate_hz = 285.714286\n")
    check(replay_rows(EXCERPT, "--config", c) == ref, "rate_hz from config == derived rate")
    check(replay_rows(EXCERPT, "--rate", "285.714286") == ref, "--rate == derived rate")
    check(replay_rows(EXCERPT, "--rate", "200") != ref, "--rate changes the output")
    bad = [("unknown.cfg", "acc_sigma = 0.1\n\nacc_sigmaa = 1\n", ":3: unknown setting 'acc_sigmaa'"),
           ("badval.cfg", "# c\nacc_sigma = 0.1x\n", ":2: acc_sigma: bad value '0.1x'"),
           ("nanval.cfg", "acc_sigma = nan\n", ":1: acc_sigma: bad value"),
           ("count.cfg", "drift_c1 = 1 2\n", ":1: drift_c1 takes three values"),
           ("noeq.cfg", "acc_sigma 0.1\n", ":1: expected 'name = value'"),
           ("u8.cfg", "use_mag = 2\n", ":1: use_mag must be 0 or 1"),
           ("range.cfg", "rate_hz = 1\n", "settings rejected by fusion_init"),
           ("nul.cfg", "acc_sigma = 0.1\n# c\nacc_sigma = 5\0 0.2\n", ":3: NUL byte"),
           ("long.cfg", "# " + "x" * 2000 + "\n", ":1: line too long")]
    for name, text, msg in bad:
        p = write_raw(name, text)
        o = tmp("cfg_out.csv")
        rc, out, err = run([REPLAY, "--quiet", "--config", p, EXCERPT, "-o", o])
        check(rc == 2, f"{name}: exit 2 (got {rc})")
        check(msg in err and p in err, f"{name}: message {err!r} has {p}{msg}")
        check(not os.path.exists(o), f"{name}: no output file")
    rc, out, err = run([REPLAY, "--bogus", EXCERPT])
    check(rc == 2 and "unknown option" in err, "unknown option: exit 2")
    rc, out, err = run([REPLAY, "--help"])
    check(rc == 0 and "usage: upright-replay" in out, "--help")
    rc, out, err = run([REPLAY, "--rate", "abc", EXCERPT])
    check(rc == 2 and "--rate" in err, "bad --rate: exit 2")


def case_binary():
    ref = replay_rows(EXCERPT)
    bi = tmp("in.bin")
    rc, _, err = run([T2B, EXCERPT, bi])
    n = len(excerpt_lines()) - 1
    check(rc == 0 and os.path.getsize(bi) == 16 + 44 * n, f"trace2bin: {n} UPTI records ({err.strip()})")
    back = tmp("back.csv")
    rc, _, err = run([B2C, bi, back])
    check(rc == 0, f"bin2csv UPTI ({err.strip()})")
    check(replay_rows(back) == ref, "trace -> UPTI -> CSV -> replay gives the same output")
    bo = tmp("out.bin")
    rc, out, err = run([REPLAY, "--quiet", EXCERPT, "--out-bin", bo])
    check(rc == 0 and out == ref and os.path.getsize(bo) == 16 + 52 * n, "replay --out-bin writes UPTO")
    rc, out, err = run([B2C, bo, "-"])
    check(rc == 0 and out == ref, "bin2csv of UPTO == replay CSV, byte for byte")
    data = bytearray(open(bo, "rb").read())
    data[100] ^= 0x40
    cor = tmp("corrupt.bin")
    open(cor, "wb").write(data)
    rc, out, err = run([B2C, cor, tmp("corrupt.csv")])
    check(rc == 2 and "CRC mismatch" in err and not os.path.exists(tmp("corrupt.csv")), f"corrupt bin refused {err!r}")
    L = excerpt_lines(100)
    L[50] = L[50].replace(",", ";", 1)
    rc, out, err = run([T2B, write("t2b_bad.csv", L), tmp("t2b.bin")])
    check(rc == 2 and "t2b_bad.csv:51:" in err and not os.path.exists(tmp("t2b.bin")), f"trace2bin bad input {err!r}")


def run_tty_stderr(args):
    """Runs ARGS with stderr on a pseudo-terminal; returns (rc, stderr text)."""
    import pty
    import select
    try:
        master, slave = pty.openpty()
    except OSError as e:
        print(f"skipped: no pseudo-terminal available ({e})")
        sys.exit(77)
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        r, _, _ = select.select([master], [], [], 30)
        if not r:
            break
        try:
            b = os.read(master, 4096)
        except OSError:
            break
        if not b:
            break
        chunks.append(b)
    rc = p.wait()
    os.close(master)
    return rc, b"".join(chunks).decode(errors="replace")


def case_progress():
    big = tmp("big.csv")
    L = excerpt_lines()
    rows = L[1:]
    # 3 x the excerpt (~31000 rows), t_s continued so the trace stays uniform
    out = [L[0]]
    for k in range(3):
        for r in rows:
            f = r.split(",")
            f[0] = "%.6f" % ((len(out) - 1) / 285.714286)
            out.append(",".join(f))
    write("big.csv", out)
    rc, err = run_tty_stderr([REPLAY, big, "-o", tmp("big.out")])
    check(rc == 0, f"long replay with a terminal: exit 0 ({rc})")
    check("rows" in err and "%" in err and "\r" in err, f"progress bar drawn on a terminal: {err[:200]!r}")
    check(err.endswith("\r\033[K"), "progress bar erased at the end")
    rc, err = run_tty_stderr([REPLAY, "--quiet", big, "-o", tmp("big.out")])
    check(rc == 0 and err == "", f"--quiet: no progress bar ({err[:100]!r})")
    rc, err = run_tty_stderr([REPLAY, EXCERPT, "-o", tmp("small.out")])
    check(rc == 0 and err == "", f"short trace (<= 20000 rows): no progress bar ({err[:100]!r})")
    rc, out, err = run([REPLAY, big, "-o", tmp("big.out")])
    check(rc == 0 and err == "", f"stderr not a terminal: no progress bar ({err[:100]!r})")


# ---------------------------------------------------------------- outputs
# What every tool that writes a file does (tools/common/out_file.h): never
# the input, never a node replaced, temporary files with unique names.

def leftovers(d):
    return sorted(n for n in os.listdir(d) if ".tmp-" in n)


def tool_runs(inp, out):
    """(name, argv) of every tool writing OUT from INP."""
    bi = tmp("safety_in.bin")
    if not os.path.exists(bi):
        run([T2B, EXCERPT, bi])
    return [("replay -o", [REPLAY, "--quiet", inp, "-o", out]),
            ("replay --out-bin", [REPLAY, "--quiet", inp, "-o", "-", "--out-bin", out]),
            ("trace2bin", [T2B, inp, out]),
            ("bin2csv", [B2C, bi if out != bi else bi, out])]


def case_output_safety():
    import shutil
    import signal
    import stat
    import time
    d = tmp("safety")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    src = os.path.join(d, "in.csv")
    write_raw(os.path.relpath(src, TMP), "\n".join(excerpt_lines(1500)) + "\n")
    orig = open(src, "rb").read()

    # the input itself, by any name: refused (exit 2), input intact
    os.link(src, os.path.join(d, "hard.csv"))
    os.symlink("in.csv", os.path.join(d, "link.csv"))
    for name in ("in.csv", "./in.csv", "hard.csv", "link.csv", "../" + os.path.basename(d) + "/in.csv"):
        out = os.path.join(d, name)
        for what, argv in tool_runs(src, out)[:3]:
            rc, _, err = run(argv)
            check(rc == 2 and "input" in err, f"{what} {name}: refused as the input ({rc} {err.strip()})")
            check(open(src, "rb").read() == orig, f"{what} {name}: input intact")
    bi = tmp("safety_in.bin")
    braw = open(bi, "rb").read()
    rc, _, err = run([B2C, bi, bi])
    check(rc == 2 and open(bi, "rb").read() == braw, f"bin2csv IN IN refused, input intact ({err.strip()})")
    # stdout appended to the input: `tool IN >> IN`
    with open(src, "ab") as f:
        p = subprocess.run([REPLAY, "--quiet", src], stdout=f, stderr=subprocess.PIPE)
    check(p.returncode == 2 and open(src, "rb").read() == orig, f"stdout == input refused ({p.stderr.decode().strip()})")

    # an input named OUT.tmp is read, never deleted
    t = os.path.join(d, "OUT.tmp")
    shutil.copy(src, t)
    rc, _, err = run([REPLAY, "--quiet", t, "-o", os.path.join(d, "OUT")])
    check(rc == 0 and open(t, "rb").read() == orig, f"input OUT.tmp kept ({rc} {err.strip()})")
    check(os.path.exists(os.path.join(d, "OUT")), "OUT written")
    ref = replay_rows(src)

    # replacing an existing file keeps its mode; the result is complete
    o = os.path.join(d, "old.csv")
    write_raw(os.path.relpath(o, TMP), "old\n")
    os.chmod(o, 0o640)
    rc, _, _ = run([REPLAY, "--quiet", src, "-o", o])
    check(rc == 0 and open(o).read() == ref and stat.S_IMODE(os.stat(o).st_mode) == 0o640,
          f"existing file replaced, mode kept ({oct(os.stat(o).st_mode)})")

    # a symlink to a file, to nothing: refused, link and target untouched
    tgt = os.path.join(d, "target.csv")
    write_raw(os.path.relpath(tgt, TMP), "target\n")
    os.symlink("target.csv", os.path.join(d, "out_link.csv"))
    os.symlink("nowhere.csv", os.path.join(d, "dangling.csv"))
    for name in ("out_link.csv", "dangling.csv"):
        for what, argv in tool_runs(src, os.path.join(d, name)):
            rc, _, err = run(argv)
            check(rc == 2 and "symbolic link" in err, f"{what} -> {name}: refused ({rc} {err.strip()})")
            check(os.path.islink(os.path.join(d, name)), f"{what}: {name} still a symlink")
    check(open(tgt).read() == "target\n" and not os.path.exists(os.path.join(d, "nowhere.csv")), "link targets untouched")

    # a directory, two outputs on one file: refused
    for what, argv in tool_runs(src, d):
        rc, _, err = run(argv)
        check(rc == 2 and "directory" in err, f"{what} -> directory refused ({rc} {err.strip()})")
    rc, _, err = run([REPLAY, "--quiet", src, "-o", os.path.join(d, "same"), "--out-bin", os.path.join(d, "same")])
    check(rc == 2 and "another output" in err and not os.path.exists(os.path.join(d, "same")), f"-o X --out-bin X ({err.strip()})")

    # a FIFO: written in place (a reader gets the rows), still a FIFO
    fifo = os.path.join(d, "fifo")
    os.mkfifo(fifo)
    got_path = os.path.join(d, "from_fifo.csv")
    with open(got_path, "wb") as gf:
        reader = subprocess.Popen(["cat", fifo], stdout=gf)
        rc, _, err = run([REPLAY, "--quiet", src, "-o", fifo])
        reader.wait(timeout=60)
    got = open(got_path).read()
    check(rc == 0 and got == ref, f"FIFO written in place ({rc} {err.strip()})")
    check(stat.S_ISFIFO(os.lstat(fifo).st_mode), "FIFO still a FIFO")

    # a character device (/dev/null) and a symlink to standard output
    # (/dev/stdout): in place. Never the system's own nodes: a regression
    # run as root would replace them for the whole machine. Root gets a
    # private null device (mknod 1:3), others /dev/null (not writable for
    # them anyway); the stdout link is a private one to /proc/self/fd/1,
    # which is what /dev/stdout is.
    if os.geteuid() == 0:
        null = os.path.join(d, "null")
        os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    else:
        null = "/dev/null"
    rc, out, err = run([REPLAY, "--quiet", src, "-o", null])
    check(rc == 0 and out == "" and stat.S_ISCHR(os.lstat(null).st_mode), f"-o {null} ({err.strip()})")
    stdout_link = os.path.join(d, "stdout")
    os.symlink("/proc/self/fd/1", stdout_link)
    rc, out, err = run([REPLAY, "--quiet", src, "-o", stdout_link])
    check(rc == 0 and out == ref and os.path.islink(stdout_link), f"-o a link to /proc/self/fd/1 on a pipe ({rc} {err.strip()})")
    so = os.path.join(d, "stdout.csv")
    with open(so, "w") as f:
        p = subprocess.run([REPLAY, "--quiet", src, "-o", stdout_link], stdout=f, stderr=subprocess.PIPE)
    check(p.returncode == 0 and open(so).read() == ref, f"-o the stdout link, redirected to a file ({p.stderr.decode().strip()})")
    rc, out, err = run([REPLAY, "--quiet", src, "-o", null, "--out-bin", null])
    check(rc == 2 and "another output" in err, f"two outputs on one device refused ({err.strip()})")

    # a device that fails: written in place, the error reported, the node
    # kept. As root on our own node (mknod: the /dev/full device, 1:7).
    if os.geteuid() == 0:
        full = os.path.join(d, "full")
        os.mknod(full, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
        for what, argv in tool_runs(src, full):
            rc, _, err = run(argv)
            check(rc == 1 and "No space left" in err, f"{what} -> full device: exit 1 ({rc} {err.strip()})")
            st = os.lstat(full)
            check(stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, 7), f"{what}: the device node is kept")
    else:
        print("not root: the character-device case is covered by /dev/null only")

    # a folder we cannot write: exit 1, nothing left (root may write anyway)
    ro = os.path.join(d, "ro")
    os.makedirs(ro)
    os.chmod(ro, 0o500)
    rc, _, err = run([REPLAY, "--quiet", src, "-o", os.path.join(ro, "x.csv")])
    if os.geteuid() != 0:
        check(rc == 1 and "temporary" in err and os.listdir(ro) == [], f"read-only folder: exit 1 ({err.strip()})")
    os.chmod(ro, 0o700)

    # stopped by a signal while writing: no temporary file left, the old
    # output kept. The input is a FIFO we hold open, so the replay is
    # mid-run when the signal comes (no timing involved).
    o = os.path.join(d, "sig.csv")
    write_raw(os.path.relpath(o, TMP), "previous\n")
    fin = os.path.join(d, "fifo_in")
    os.mkfifo(fin)
    p = subprocess.Popen([REPLAY, "--quiet", "--rate", "285.714286", fin, "-o", o], stderr=subprocess.PIPE)
    with open(fin, "w") as w:
        w.write("\n".join(excerpt_lines(100)) + "\n")
        w.flush()
        deadline = time.monotonic() + 60  # hang guard only
        while not leftovers(d) and time.monotonic() < deadline and p.poll() is None:
            time.sleep(0.01)
        check(len(leftovers(d)) == 1, f"temporary file while running: {leftovers(d)}")
        p.send_signal(signal.SIGTERM)
        p.wait(timeout=60)
    check(p.returncode == -signal.SIGTERM, f"ended by SIGTERM ({p.returncode})")
    check(open(o).read() == "previous\n", "old output kept after the signal")
    check(leftovers(d) == [], f"no temporary file left: {leftovers(d)}")
    check(leftovers(TMP) == [], f"no temporary file left anywhere: {leftovers(TMP)}")


def case_nul_byte():
    L = excerpt_lines(3000)
    data = ("\n".join(L[:2501]) + "\n").encode() + L[2501].encode() + b"\0,1,2\n" + ("\n".join(L[2502:]) + "\n").encode()
    p = tmp("nul.csv")
    open(p, "wb").write(data)
    rc, out, err = run([REPLAY, "--quiet", p])
    check(rc == 2 and f"{p}:2502: NUL byte" in err, f"NUL in a row: exit 2 at its line ({rc} {err.strip()})")
    check(len(rows_of(out)) == 2500, "the rows before it are written")


def case_gzip_no_program():
    """.gz is read by zlib inside the tool: no gzip program on PATH needed."""
    ref = replay_rows(EXCERPT)
    p = subprocess.run([REPLAY, "--quiet", EXCERPT], capture_output=True, env={"PATH": ""})
    check(p.returncode == 0 and p.stdout.decode() == ref, f"gz without gzip on PATH ({p.returncode} {p.stderr.decode().strip()})")
    with open(EXCERPT, "rb") as f:
        gz = f.read()
    p = subprocess.run([REPLAY, "--quiet", "-"], input=gz, capture_output=True, env={"PATH": ""})
    check(p.returncode == 0 and p.stdout.decode() == ref, "gz on stdin without gzip on PATH")


def case_long_trace():
    """A ride longer than 2^32 us (71.6 min) replays: t_us wraps as the IMU
    clock does, the filter keeps running across the wrap."""
    L = excerpt_lines(3000)
    body = []
    for k, r in enumerate(L[1:]):
        f = r.split(",")
        f[0] = "%.6f" % (4290.0 + k / 285.714286)
        body.append(",".join(f))
    rows = rows_of(replay_rows(write("long.csv", [L[0]] + body)))
    check(len(rows) == 3000, f"every row replayed ({len(rows)})")
    wrap = [i for i in range(1, len(rows)) if float(rows[i][0]) < float(rows[i - 1][0])]
    check(len(wrap) == 1, f"output t_s wraps once ({wrap[:3]})")
    after = [int(r[11]) for r in rows[wrap[0]:wrap[0] + 50]] if wrap else [1]
    check(all(not f & (F_SAMPLE_REJECTED | F_INITIALISING) for f in after), f"no rejection at the wrap ({after[:5]})")


def case_bin_reserved():
    """UPTO records: the reserved word is 0 in every record (as the MCU writes it)."""
    import struct
    bo = tmp("res.bin")
    rc, _, err = run([REPLAY, "--quiet", EXCERPT, "-o", "-", "--out-bin", bo])
    check(rc == 0, f"--out-bin ({err.strip()})")
    data = open(bo, "rb").read()
    n = struct.unpack_from("<I", data, 8)[0]
    bad = [k for k in range(n) if data[16 + 52 * k + 48:16 + 52 * k + 52] != b"\0\0\0\0"]
    check(n > 1000 and not bad, f"{len(bad)} of {n} records with reserved bytes != 0")
def case_vehicle():
    """--no-odometry, --mount and --imu-height, and a wheel_v column: an
    odometry column changes the output (bit 512: used) unless ignored; a
    NaN wheel_v is no reading; a mount turned 90 deg about z gives the same
    tilt as the vehicle sees it; bad values are refused with exit 2."""
    L = excerpt_lines(1500)
    odo = [L[0] + ",wheel_v"] + [l + (",nan" if i % 50 == 7 else ",0.0") for i, l in enumerate(L[1:])]
    p_odo = write("odo.csv", odo)
    ref = rows_of(replay_rows(write("plain.csv", L)))
    with_odo = rows_of(replay_rows(p_odo))
    no_odo = rows_of(replay_rows(p_odo, "--no-odometry"))
    check(no_odo == ref, "--no-odometry: the wheel_v column ignored, output as without it")
    used = [int(r[11]) & 512 for r in with_odo]
    check(sum(1 for u in used if u) > 1000, "wheel_v used (flag 512) on most rows")
    check(all(not (int(with_odo[i][11]) & 512) for i in range(1, 1500) if i % 50 == 7),
          "a NaN wheel_v is no reading (flag 512 clear)")
    check(with_odo != ref, "odometry changes the output")
    # a mount of +90 deg about z: vehicle x = IMU y; the IMU's roll is the vehicle's pitch
    rot = rows_of(replay_rows(write("plain2.csv", L), "--mount", "0,1,0,-1,0,0,0,0,1"))
    worst = max(abs(float(a[5]) + float(b[6])) + abs(float(a[6]) - float(b[5]))
                for a, b in zip(ref[-500:], rot[-500:]))
    check(worst < 0.05, f"--mount: the vehicle's roll/pitch are the IMU's pitch/-roll (worst {worst:.4f} deg)")
    for bad in (["--mount", "1,0,0,0,1,0,0,0"], ["--mount", "1,0,0,0,-1,0,0,0,1"], ["--mount", "2,0,0,0,1,0,0,0,1"],
                ["--mount", "nan,0,0,0,1,0,0,0,1"], ["--imu-height", "-0.1"], ["--imu-height", "3"],
                ["--imu-height", "x"], ["--mount"]):
        rc, out, err = run([REPLAY, "--quiet"] + bad + [p_odo])
        check(rc == 2 and "upright-replay:" in err and out == "", f"{bad} refused with exit 2 ({rc}, {err!r})")


CASES = {k[5:]: v for k, v in dict(globals()).items() if k.startswith("case_")}

if __name__ == "__main__":
    if CASE not in CASES:
        print("unknown case", CASE, "of", sorted(CASES))
        sys.exit(2)
    os.makedirs(TMP, exist_ok=True)
    CASES[CASE]()
    if failures:
        print(f"{CASE}: {len(failures)} check(s) failed")
        sys.exit(1)
    print(f"{CASE}: ok")
