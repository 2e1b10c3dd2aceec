#!/usr/bin/env python3
"""Plots the per-frame series mimic-convert writes (ik_series.csv): the median marker residual per
frame (the paper's Fig. 4) and the solver iterations per frame (Fig. 5), as PNG files in OUT_DIR."""
import csv
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_ik_series: matplotlib is not installed (Debian: python3-matplotlib)\n")
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        sys.stderr.write("usage: plot_ik_series.py ik_series.csv OUT_DIR\n")
        return 2
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.stderr.write(f"plot_ik_series: {sys.argv[1]}: no frames\n")
        return 1
    t = [float(r["time"]) for r in rows]
    solved = [r["status"] in ("ok", "reinitialised") for r in rows]
    med = [float(r["residual_median_mm"]) if s else float("nan") for r, s in zip(rows, solved)]
    it = [int(r["iterations"]) for r in rows]
    out = sys.argv[2]

    fig, ax = plt.subplots(figsize=(9, 3.2))
    ax.plot(t, med, lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("median marker residual (mm)")
    ax.set_title("Measured vs. model markers per frame (cf. paper Fig. 4)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "residual.png"), dpi=110)

    fig, ax = plt.subplots(figsize=(9, 3.2))
    ax.plot(t, it, lw=0.6, drawstyle="steps-mid")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("iterations")
    ax.set_title("Solver iterations per frame (cf. paper Fig. 5)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "iterations.png"), dpi=110)
    print(f"wrote {os.path.join(out, 'residual.png')} and {os.path.join(out, 'iterations.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
