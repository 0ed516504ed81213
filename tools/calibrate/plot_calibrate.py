#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Plots of upright-calibrate (called by it with --plot DIR).

usage: plot_calibrate.py drift|imu DIR

drift: DIR/drift_blocks.csv -> DIR/drift_fit.png (block means, the eq. 17 fit
       and the model written, per axis); DIR/allan.csv -> DIR/allan.png
       (log-log Allan deviation with the slope -1/2 line of the angle random
       walk and the bias instability level).
imu:   DIR/imu_segments.csv, DIR/imu_mag.csv -> DIR/imu.png (specific-force
       norm per still period before/after; magnetometer readings before and
       after in the three planes).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    head, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    return {h: data[:, i] for i, h in enumerate(head)}


def drift(d):
    b = read_csv(os.path.join(d, "drift_blocks.csv"))
    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    still = b["still"] > 0.5
    for k, ax in enumerate("xyz"):
        a = axs[k]
        a.plot(b["t_s"][still], b["y_" + ax][still], ".", ms=2, color="0.55", label="1-block means (still)")
        if (~still).any():
            a.plot(b["t_s"][~still], b["y_" + ax][~still], ".", ms=2, color="tab:red", label="not still (unused)")
        a.plot(b["t_s"], b["fit_" + ax], "-", color="tab:blue", label="eq. 17 fit")
        a.plot(b["t_s"], b["use_" + ax], "--", color="tab:orange", label="model written")
        a.set_ylabel(f"gyro {ax} [rad/s]")
        a.grid(alpha=0.3)
    axs[0].legend(loc="best", fontsize=8)
    axs[-1].set_xlabel("t [s]")
    fig.suptitle("upright-calibrate drift: C1 (1 - exp(-t/T)) + C2 per axis")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "drift_fit.png"), dpi=110)
    p = os.path.join(d, "allan.csv")
    if not os.path.exists(p):
        return
    al = read_csv(p)
    extra = {}
    with open(p) as f:
        for line in f:
            if line.startswith("# "):
                k, *v = line[2:].strip().split(",")
                extra[k] = [float(x) for x in v]
    fig, a = plt.subplots(figsize=(7, 5))
    for k, ax in enumerate("xyz"):
        (ln,) = a.loglog(al["tau_s"], al["res_" + ax], "o-", ms=3, label=f"{ax} after the drift model")
        a.loglog(al["tau_s"], al["adev_" + ax], "-", lw=0.8, color=ln.get_color(), alpha=0.6,
                 label=f"{ax} as recorded")
        tau = al["tau_s"]
        if "arw" in extra:
            a.loglog(tau, extra["arw"][k] / np.sqrt(tau), ":", color=ln.get_color(), lw=1)
        if "bi" in extra:
            a.axhline(0.664 * extra["bi"][k], color=ln.get_color(), lw=0.8, ls="--")
    a.set_xlabel("tau [s]")
    a.set_ylabel("Allan deviation [rad/s]")
    a.set_title("overlapping Allan deviation; dotted: ARW (slope -1/2), dashed: 0.664 x bias instability\n"
                "(both after the drift model)")
    a.title.set_fontsize(9)
    a.grid(which="both", alpha=0.3)
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "allan.png"), dpi=110)


def imu(d):
    s = read_csv(os.path.join(d, "imu_segments.csv"))
    m = read_csv(os.path.join(d, "imu_mag.csv"))
    fig, axs = plt.subplots(1, 4, figsize=(15, 4))
    i = np.arange(len(s["norm_raw"]))
    axs[0].plot(i, s["norm_raw"] / 9.80665, "o", label="raw")
    axs[0].plot(i, s["norm_cal"] / 9.80665, "s", label="calibrated")
    axs[0].set_xlabel("still period")
    axs[0].set_ylabel("|f| [g]")
    axs[0].legend()
    axs[0].grid(alpha=0.3)
    for k, (u, v) in enumerate([("x", "y"), ("x", "z"), ("y", "z")]):
        a = axs[k + 1]
        a.plot(m["m" + u], m["m" + v], ".", ms=1, label="raw")
        a.plot(m["c" + u], m["c" + v], ".", ms=1, label="calibrated")
        a.set_aspect("equal")
        a.set_xlabel(f"m{u} [uT]")
        a.set_ylabel(f"m{v} [uT]")
        a.grid(alpha=0.3)
    axs[1].legend(markerscale=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "imu.png"), dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("drift", "imu"):
        sys.exit(__doc__)
    {"drift": drift, "imu": imu}[sys.argv[1]](sys.argv[2])
