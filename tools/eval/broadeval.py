# SPDX-License-Identifier: Apache-2.0
"""broadeval — shared code of upright-eval, upright-plot and upright-bench.

Loads trace CSVs (plain or .gz), runs the built upright-replay, and computes
the BROAD error metric exactly as ../shared/broad/README.md states it (the
formulas of BROAD's example_code/broad_utils.py):

    q_e   = normalise(q_est (x) q_gt^-1) = (w, x, y, z)    (earth frame)
    e_tot = 2 acos(clip(|w|, 0, 1))
    e_head = 2 atan(|z / w|)
    e_inc = 2 acos(clip(sqrt(w^2 + z^2), 0, 1))
    RMSE_k = (180/pi) sqrt(nanmean over moving == 1 of e_k^2)   [deg]

Quaternions: Hamilton, scalar first, body-to-earth, ENU.
"""
import gzip
import io
import os
import shutil
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def _find_repo(start):
    """The source tree: the first parent folder holding fusion/fusion.h (works
    from tools/eval and from a copy in build/<preset>/bin)."""
    d = start
    while True:
        if os.path.isfile(os.path.join(d, "fusion", "fusion.h")):
            return d
        up = os.path.dirname(d)
        if up == d:
            return os.path.dirname(os.path.dirname(start))
        d = up


REPO = _find_repo(HERE)


def default_broad_dir():
    return os.path.normpath(os.path.join(REPO, "..", "shared", "broad"))


def find_replay(explicit=None):
    """Path of upright-replay: explicit, $UPRIGHT_REPLAY, next to the running
    script (build/<x>/bin), <repo>/build/host/bin, or PATH."""
    cands = []
    if explicit:
        cands.append(explicit)
    if os.environ.get("UPRIGHT_REPLAY"):
        cands.append(os.environ["UPRIGHT_REPLAY"])
    cands.append(os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "upright-replay"))
    cands.append(os.path.join(REPO, "build", "host", "bin", "upright-replay"))
    for c in cands:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    w = shutil.which("upright-replay")
    if w:
        return w
    raise SystemExit("upright-replay not found (build it: cmake --workflow --preset host, "
                     "or give --replay PATH)")


def _open_text(path):
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return io.TextIOWrapper(gzip.open(path, "rb"))
    return open(path, "r")


def load_csv(path):
    """A CSV with a header line -> dict column name -> float64 array."""
    with _open_text(path) as f:
        header = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    if data.shape[0] == 0:
        data = np.zeros((0, len(header)))
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns, header has {len(header)}")
    return {name.strip(): data[:, i] for i, name in enumerate(header)}


def run_replay(replay, trace, six_d=False, config=None, extra_args=()):
    """Runs upright-replay on TRACE; returns its output as a dict of arrays."""
    cmd = [replay, "--quiet"]
    if six_d:
        cmd.append("--6d")
    if config:
        cmd += ["--config", config]
    cmd += list(extra_args)
    cmd.append(trace)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.decode().strip()}")
    lines = p.stdout.decode()
    header = lines[: lines.index("\n")].split(",")
    data = np.loadtxt(io.StringIO(lines), delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def quat_mul(a, b):
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_inv(q):
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1) / np.sum(q * q, axis=-1, keepdims=True)


def normalise(q):
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def errors(q_est, q_gt):
    """Per-sample total, heading, inclination error [rad] (NaN where gt is NaN)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        qe = normalise(quat_mul(normalise(q_est), quat_inv(normalise(q_gt))))
        w, z = qe[:, 0], qe[:, 3]
        e_tot = 2.0 * np.arccos(np.clip(np.abs(w), 0.0, 1.0))
        e_head = 2.0 * np.arctan(np.abs(z / w))
        e_inc = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return e_tot, e_head, e_inc


def rmse_deg(e, mask):
    sel = e[mask]
    if sel.size == 0 or np.all(np.isnan(sel)):
        return float("nan")
    return float(np.degrees(np.sqrt(np.nanmean(sel * sel))))


def metrics(trace_cols, out_cols):
    """BROAD RMSEs [deg] of a replay output against the trace's ground truth."""
    for c in ("gt_qw", "gt_qx", "gt_qy", "gt_qz", "moving"):
        if c not in trace_cols:
            raise ValueError(f"trace has no '{c}' column: no ground truth to evaluate against")
    n = len(trace_cols["moving"])
    if len(out_cols["qw"]) != n:
        raise ValueError(f"replay gave {len(out_cols['qw'])} rows for {n} trace rows")
    q_gt = np.stack([trace_cols[c] for c in ("gt_qw", "gt_qx", "gt_qy", "gt_qz")], axis=1)
    q_est = np.stack([out_cols[c] for c in ("qw", "qx", "qy", "qz")], axis=1)
    mask = trace_cols["moving"] == 1
    e_tot, e_head, e_inc = errors(q_est, q_gt)
    return {"total": rmse_deg(e_tot, mask), "heading": rmse_deg(e_head, mask),
            "inclination": rmse_deg(e_inc, mask), "moving_samples": int(mask.sum()),
            "moving_gt_nan": int(np.sum(mask & np.isnan(q_gt[:, 0])))}


def trials_in(paths):
    """Expands folders into their *.csv / *.csv.gz files (sorted)."""
    out = []
    for p in paths:
        if os.path.isdir(p):
            out += sorted(os.path.join(p, f) for f in os.listdir(p)
                          if f.endswith(".csv.gz") or f.endswith(".csv"))
        else:
            out.append(p)
    return out


def trial_name(path):
    b = os.path.basename(path)
    for suf in (".csv.gz", ".csv"):
        if b.endswith(suf):
            return b[: -len(suf)]
    return b


def evaluate(replay, trace, modes=("9d", "6d"), config=None):
    """{'9d': metrics, '6d': metrics} for one trace."""
    cols = load_csv(trace)
    res = {}
    for m in modes:
        out = run_replay(replay, trace, six_d=(m == "6d"), config=config)
        r = metrics(cols, out)
        if m == "6d":  # heading of a 6D filter is arbitrary: only inclination means anything
            r = {"inclination": r["inclination"], "moving_samples": r["moving_samples"],
                 "moving_gt_nan": r["moving_gt_nan"]}
        res[m] = r
    return res
