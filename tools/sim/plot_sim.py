#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""plot_sim.py DIR — renders the CSV files upright-sim wrote (--csv-dir/--png DIR)
into one PNG per scenario: DIR/<scenario>.png with pitch (true pitch for every
pitch source in the loop, the firmware's estimate and set-point), the motor
commands and the supervisor state over time."""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STATES = ["DISARMED", "ARMING", "BALANCING", "STOPPED", "FAULT"]
SOURCES = ["fused", "true", "gyro", "accel"]
COLORS = {"fused": "C0", "true": "k", "gyro": "C1", "accel": "C3"}


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: plot_sim.py DIR\n")
        return 2
    d = sys.argv[1]
    files = sorted(glob.glob(os.path.join(d, "*_*.csv")))
    if not files:
        sys.stderr.write(f"plot_sim.py: no CSV files in {d}\n")
        return 1
    scen = {}
    for p in files:
        base = os.path.basename(p)[:-4]
        name, src = base.rsplit("_", 1)
        if src in SOURCES:
            scen.setdefault(name, {})[src] = load(p)
    for name, runs in sorted(scen.items()):
        fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True,
                               gridspec_kw={"height_ratios": [3, 2, 1]})
        ylim = 0.0
        for src in SOURCES:
            if src not in runs:
                continue
            r = runs[src]
            ax[0].plot(r["t"], r["pitch_true_deg"], color=COLORS[src], lw=1.0,
                       label=f"true pitch, {src} in the loop")
            ylim = max(ylim, max(abs(v) for v in r["pitch_true_deg"]))
        main_src = "fused" if "fused" in runs else next(iter(runs))
        r = runs[main_src]
        ax[0].plot(r["t"], r["pitch_est_deg"], color="C2", lw=0.8, ls="--", label=f"estimate ({main_src})")
        ax[0].plot(r["t"], r["setpoint_deg"], color="C4", lw=0.8, ls=":", label="set-point")
        ax[0].set_ylabel("pitch [deg]")
        ax[0].set_ylim(-min(ylim, 30.0) * 1.1 - 0.5, min(ylim, 30.0) * 1.1 + 0.5)
        ax[0].legend(fontsize=7, loc="upper right")
        ax[0].grid(True, alpha=0.3)
        ax[0].set_title(f"upright-sim: {name}")
        ax[1].plot(r["t"], r["duty_l"], lw=0.8, label="duty left")
        ax[1].plot(r["t"], r["duty_r"], lw=0.8, label="duty right")
        ax[1].set_ylabel(f"command ({main_src})")
        ax[1].set_ylim(-1.05, 1.05)
        ax[1].legend(fontsize=7, loc="upper right")
        ax[1].grid(True, alpha=0.3)
        ax[2].step(r["t"], r["state"], where="post", color="k", lw=1.0)
        ax[2].set_yticks(range(len(STATES)))
        ax[2].set_yticklabels(STATES, fontsize=7)
        ax[2].set_ylabel("state")
        ax[2].set_xlabel("time [s]")
        ax[2].grid(True, alpha=0.3)
        fig.tight_layout()
        out = os.path.join(d, f"{name}.png")
        fig.savefig(out, dpi=90)
        plt.close(fig)
        print(f"plot_sim.py: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
