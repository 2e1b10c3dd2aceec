#!/usr/bin/python3
"""Plots of a mimic recording, drawn from the CSV files mimic-report writes, and one index.html.

    report_plots.py --dir REPORT_DIR [--joints a,b,c] [--title TEXT]

Reads REPORT_DIR/{markers,body_pose,joint_command,plant_state,latency}.csv and summary.json; writes
  latency_cdf.png     CDF of every latency stage (stamps.idl), log time axis
  latency_series.png  every stage's latency over the run, with a rolling median
  residual.png        median marker residual per frame (the paper's Fig. 4) and its histogram
  iterations.png      solver iterations per frame (the paper's Fig. 5) and their histogram
  joints.png          joint targets (mimic/joint_command) against the plant's angles (mimic/plant_state)
  fidelity_joints.png the performer (mimic/body_pose, on its capture clock) against the robot
                      (mimic/plant_state, on its tick clock) per joint over time
  fidelity_cdf.png    the CDF of the robot's joint error (RMS over the mocap joints per PD tick) at lag 0
                      and at the best lag, the RMS against the lag, and the CDF of the marker error of the
                      robot's posture (from fidelity.json, fidelity_lag.csv, fidelity_cdf.csv: mimic-report)
  index.html          the figures, with tables of the recording, the fidelity figures, the latency
                      percentiles and the solver, and the clip mimic-report made (clip.json: clip.mp4, the
                      plant beside the performer, or why there is none)
A plot whose topic is not in the recording is left out and the page says so.
Needs Debian's python3-matplotlib (and python3-numpy, which it depends on); run with /usr/bin/python3.
"""

import argparse
import csv
import html
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# (label, column in the CSV files) in pipeline order, as stamps.idl defines the stages
STAGES = [
    ("capture->publish", "capture_publish_ms"),
    ("publish->ik start", "publish_ikstart_ms"),
    ("ik solve", "ik_solve_ms"),
    ("ik done->limiter done", "ik_limiter_ms"),
    ("limiter->plant receive", "limiter_plant_ms"),
    ("receive->PD apply", "receive_apply_ms"),
    ("end to end (capture->apply)", "end_to_end_ms"),
]
# where the stage columns come from, most downstream first: mimic/latency has the whole chain
STAGE_SOURCES = ["latency", "joint_command", "body_pose", "markers"]
POSE_FAILED = 3
POSE_REINITIALISED = 1
COMMAND_TRACKING = 0
COMMAND_HOLDING = 1
COMMAND_TRANSITION = 2


def read_csv(path):
    """The columns of a CSV file as float arrays (NaN for empty or non-numeric fields); None if absent
    or without rows."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return None
    header, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(header):
        values = np.full(len(body), np.nan)
        for k, row in enumerate(body):
            if i < len(row) and row[i] != "":
                try:
                    values[k] = float(row[i])
                except ValueError:
                    pass
        cols[name] = values
    return cols


def percentile(values, p):
    """Nearest-rank percentile, as the dashboard computes it."""
    v = np.sort(values)
    k = int(math.ceil(p / 100.0 * len(v)))
    return v[min(max(k, 1), len(v)) - 1]


def stage_values(tables):
    """For each stage: (label, source table name, t_s array, ms array) from the most downstream table
    that has values for it; None when no table has."""
    out = []
    for label, col in STAGES:
        found = None
        for source in STAGE_SOURCES:
            t = tables.get(source)
            if t is None or col not in t:
                continue
            mask = ~np.isnan(t[col])
            if source == "joint_command" and "status" in t:
                mask &= t["status"] == COMMAND_TRACKING
            if mask.any():
                found = (label, source, t["t_s"][mask], t[col][mask])
                break
        out.append(found)
    return out


def rolling_median(y, n):
    if len(y) < n:
        return y
    pad = n // 2
    padded = np.pad(y, (pad, n - 1 - pad), mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, n)
    return np.median(windows, axis=1)


def rolling_mean(y, n):
    if len(y) < n:
        return y
    pad = n // 2
    padded = np.pad(y, (pad, n - 1 - pad), mode="edge")
    return np.convolve(padded, np.ones(n) / n, mode="valid")


def plot_latency_cdf(stages, path):
    fig, ax = plt.subplots(figsize=(9, 5.5))
    for s in stages:
        if s is None:
            continue
        label, source, _, ms = s
        v = np.sort(ms)
        positive = v[v > 0]
        if len(positive) == 0:
            continue
        frac = np.arange(1, len(v) + 1) / len(v)
        ax.step(np.maximum(v, positive[0]), frac, where="post",
                label=f"{label} (p50 {percentile(ms, 50):.3f}, p99 {percentile(ms, 99):.3f} ms)")
    ax.set_xscale("log")
    ax.set_xlabel("latency, ms (log scale)")
    ax.set_ylabel("fraction of frames")
    ax.set_ylim(0, 1.01)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("Latency per stage: cumulative distribution")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_latency_series(stages, path):
    present = [s for s in stages if s is not None]
    fig, axes = plt.subplots(len(present), 1, figsize=(10, 1.7 * len(present) + 0.8), sharex=True, squeeze=False)
    for ax, (label, source, t, ms) in zip(axes[:, 0], present):
        ax.plot(t, ms, ".", markersize=1.5, alpha=0.5, color="tab:blue")
        ax.plot(t, rolling_median(ms, 51), "-", linewidth=1, color="tab:red")
        top = percentile(ms, 99.5)
        ax.set_ylim(min(0.0, float(np.min(ms))), top * 1.15 if top > 0 else 1)
        ax.set_ylabel("ms", fontsize=8)
        ax.set_title(f"{label}  (from mimic/{source}; red: rolling median of 51)", fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time in the recording, s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_residual(pose, path):
    ok = pose["status"] != POSE_FAILED
    frame = pose["source_seq"][ok]
    res = pose["residual_median_mm"][ok]
    reinit = (pose["status"] == POSE_REINITIALISED)[ok]
    fig, (ax, axh) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 1]})
    ax.plot(frame, res, "-", linewidth=0.6, color="tab:blue")
    if reinit.any():
        ax.plot(frame[reinit], res[reinit], "v", color="tab:red", markersize=4, label="re-initialised")
        ax.legend(fontsize=8)
    ax.set_xlabel("frame (MarkerFrame.seq)")
    ax.set_ylabel("median marker residual, mm")
    ax.set_title("Per-frame median marker error (cf. the paper's Fig. 4)")
    ax.grid(True, alpha=0.3)
    axh.hist(res, bins=50, orientation="horizontal", color="tab:blue")
    axh.set_xlabel("frames")
    axh.set_title(f"median {np.median(res):.2f} mm", fontsize=9)
    axh.set_ylim(ax.get_ylim())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_iterations(pose, path):
    ok = pose["status"] != POSE_FAILED
    frame = pose["source_seq"][ok]
    it = pose["iterations"][ok]
    fig, (ax, axh) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 1]})
    # integer counts: one dot per frame (a line would fill the band), and the rolling mean
    ax.plot(frame, it, ".", markersize=2, alpha=0.4, color="tab:green", label="frame")
    ax.plot(frame, rolling_mean(it, 51), "-", linewidth=1, color="black", label="rolling mean of 51")
    ax.set_xlabel("frame (MarkerFrame.seq)")
    ax.set_ylabel("solver iterations")
    ax.set_title("Iterations per frame (cf. the paper's Fig. 5: median 7, mean 10)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    low = int(np.min(it)) if len(it) else 0
    top = int(np.max(it)) if len(it) else 1
    ax.set_ylim(low - 0.5, top + 0.5)
    ax.yaxis.get_major_locator().set_params(integer=True)
    axh.hist(it, bins=np.arange(low, top + 2) - 0.5, orientation="horizontal", color="tab:green")
    axh.set_xlabel("frames")
    axh.set_title(f"median {np.median(it):.0f}, mean {np.mean(it):.1f}", fontsize=9)
    axh.set_ylim(ax.get_ylim())
    axh.yaxis.get_major_locator().set_params(integer=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_joints(cmd, plant, joints, path):
    fig, axes = plt.subplots(len(joints), 1, figsize=(10, 2.2 * len(joints) + 0.6), sharex=True, squeeze=False)
    for ax, j in zip(axes[:, 0], joints):
        if plant is not None and f"position_{j}" in plant:
            ax.plot(plant["t_s"], np.degrees(plant[f"position_{j}"]), "-", linewidth=1.2, color="tab:orange",
                    label="plant angle (mimic/plant_state)")
        if cmd is not None and f"target_{j}" in cmd:
            ax.plot(cmd["t_s"], np.degrees(cmd[f"target_{j}"]), "-", linewidth=0.8, color="tab:blue",
                    label="target (mimic/joint_command)")
            if "status" in cmd:
                for status, colour, label in [(COMMAND_HOLDING, "tab:red", "held target"),
                                              (COMMAND_TRANSITION, "tab:purple", "planned transition")]:
                    mark = cmd["status"] == status
                    if mark.any():
                        ax.plot(cmd["t_s"][mark], np.degrees(cmd[f"target_{j}"][mark]), ".", markersize=2,
                                color=colour, label=label)
        ax.set_ylabel(f"{j}, deg", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[0, 0].set_title("Joint targets against the plant's angles")
    axes[-1, 0].set_xlabel("time in the recording, s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fidelity_joints(pose, plant, fid, joints, path):
    """The performer's angle (body poses at their capture instant) and the robot's (plant states at their
    tick), and the performer delayed by the best lag, over the span the figures were computed on."""
    t0 = fid["first_ns"]
    lag_ns = fid["lag_ms"] * 1e6
    fig, axes = plt.subplots(len(joints), 1, figsize=(10, 2.2 * len(joints) + 0.6), sharex=True, squeeze=False)
    by_name = {j["name"]: j for j in fid["joints"]}
    pmask = (pose["status"] != POSE_FAILED) & (pose["capture_ns"] > 0)
    tp = (pose["capture_ns"][pmask] - t0) * 1e-9
    tr = (plant["tick_ns"] - t0) * 1e-9
    span = (tr >= -fid["lag_max_ms"] * 1e-3) & (tr <= (fid["last_ns"] - t0) * 1e-9)
    for ax, j in zip(axes[:, 0], joints):
        if f"angle_{j}" in pose:
            ax.plot(tp, np.degrees(pose[f"angle_{j}"][pmask]), "-", linewidth=1.0, color="tab:blue",
                    label="performer (ik body pose)")
            ax.plot(tp + lag_ns * 1e-9, np.degrees(pose[f"angle_{j}"][pmask]), ":", linewidth=0.9, color="tab:green",
                    label=f"performer {fid['lag_ms']:.0f} ms later (best lag)")
        if f"position_{j}" in plant:
            ax.plot(tr[span], np.degrees(plant[f"position_{j}"][span]), "-", linewidth=1.0, color="tab:orange",
                    label="robot (plant state)")
        title = j
        if j in by_name:
            f = by_name[j]
            title += (f": RMS {f['rms0_deg']:.1f} deg at lag 0, {f['rms_best_deg']:.1f} deg at the best lag "
                      f"(max {f['max0_deg']:.0f} / {f['max_best_deg']:.0f})")
        else:
            title += " (not a mocap joint: not in the figures)"
        ax.set_title(title, fontsize=8, loc="left")
        ax.set_ylabel("deg", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("capture clock, s from the first sample compared")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fidelity_cdf(fid, lag, cdf, path):
    panels = 3 if cdf is not None and not np.all(np.isnan(cdf["marker_lag0_mm"])) else 2
    fig, axes = plt.subplots(1, panels, figsize=(4.8 * panels, 4.2))
    ax = axes[0]
    q = cdf["quantile"]
    ax.plot(cdf["joint_rms_lag0_deg"], q, "-", color="tab:red", label=f"lag 0 (RMS {fid['rms0_deg']:.2f} deg)")
    ax.plot(cdf["joint_rms_best_deg"], q, "-", color="tab:green",
            label=f"best lag {fid['lag_ms']:.1f} ms (RMS {fid['rms_best_deg']:.2f} deg)")
    ax.set_xlabel("robot - performer, RMS over the joints per tick, deg", fontsize=8)
    ax.set_ylabel("fraction of PD ticks")
    ax.set_title("Joint error: cumulative distribution", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax = axes[1]
    ax.plot(lag["lag_ms"], lag["rms_deg"], "-", color="tab:blue")
    ax.axvline(fid["lag_ms"], color="tab:green", linestyle=":")
    ax.set_xlabel("lag, ms (the performer that much earlier)", fontsize=8)
    ax.set_ylabel("RMS, deg")
    ax.set_title(f"RMS against the lag: best {fid['lag_ms']:.1f} ms", fontsize=9)
    ax.grid(True, alpha=0.3)
    if panels == 3:
        ax = axes[2]
        m = fid["markers"]
        ax.plot(cdf["marker_lag0_mm"], q, "-", color="tab:red", label=f"lag 0 (median {m['median0_mm']:.1f} mm)")
        ax.plot(cdf["marker_best_mm"], q, "-", color="tab:green",
                label=f"best lag (median {m['median_best_mm']:.1f} mm)")
        ax.axvline(m["ik_median_mm"], color="gray", linestyle=":", label=f"ik residual {m['ik_median_mm']:.2f} mm")
        ax.set_xscale("log")
        ax.set_xlabel("robot's posture: per-frame median marker error, mm", fontsize=8)
        ax.set_ylabel("fraction of frames")
        ax.set_title("Marker error: cumulative distribution", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(rows, header):
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", required=True, help="the report folder mimic-report wrote")
    ap.add_argument("--joints", default="l_shoulder_flex,l_elbow,r_hip_flex,r_knee", help="joints to plot")
    ap.add_argument("--title", default="", help="page title")
    args = ap.parse_args()
    d = args.dir
    joints = [j for j in args.joints.split(",") if j]

    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    tables = {name: read_csv(os.path.join(d, name + ".csv"))
              for name in ["markers", "body_pose", "joint_command", "plant_state", "latency"]}
    title = args.title or summary.get("title", "mimic recording")

    figures, missing = [], []
    stages = stage_values(tables)
    if any(s is not None for s in stages):
        plot_latency_cdf(stages, os.path.join(d, "latency_cdf.png"))
        plot_latency_series(stages, os.path.join(d, "latency_series.png"))
        src = sorted({f"mimic/{s[1]}" for s in stages if s is not None})
        figures.append(("latency_cdf.png", "Latency per stage, cumulative distribution. Stage values from "
                        + ", ".join(src) + "."))
        figures.append(("latency_series.png", "Latency per stage over the run (blue: every frame; red: rolling "
                        "median)."))
    else:
        missing.append("latency plots: no stage stamps in the recording")
    pose = tables["body_pose"]
    if pose is not None:
        plot_residual(pose, os.path.join(d, "residual.png"))
        plot_iterations(pose, os.path.join(d, "iterations.png"))
        figures.append(("residual.png", "Median marker residual per frame (paper Fig. 4); red marks frames the "
                        "solver re-initialised."))
        figures.append(("iterations.png", "Solver iterations per frame (paper Fig. 5)."))
    else:
        missing.append("residual and iterations: no mimic/body_pose in the recording")
    cmd, plant = tables["joint_command"], tables["plant_state"]
    if cmd is not None or plant is not None:
        plot_joints(cmd, plant, joints, os.path.join(d, "joints.png"))
        figures.append(("joints.png", "Joint targets after the limiter (red: held, purple: planned transition) "
                        "against the simulated DB's angles: "
                        + ", ".join(joints) + "."))
    else:
        missing.append("joints: neither mimic/joint_command nor mimic/plant_state in the recording")

    fid = None
    fid_path = os.path.join(d, "fidelity.json")
    if os.path.exists(fid_path):
        with open(fid_path) as f:
            fid = json.load(f)
    if fid is not None and fid.get("available"):
        if pose is not None and plant is not None:
            plot_fidelity_joints(pose, plant, fid, joints, os.path.join(d, "fidelity_joints.png"))
            figures.insert(0, ("fidelity_joints.png", "The performer (ik body poses, at their capture instant) against "
                               "the robot (the plant's measured angles, at their PD tick) and the performer delayed "
                               "by the best lag: " + ", ".join(joints) + "."))
        plot_fidelity_cdf(fid, read_csv(os.path.join(d, "fidelity_lag.csv")),
                          read_csv(os.path.join(d, "fidelity_cdf.csv")), os.path.join(d, "fidelity_cdf.png"))
        figures.insert(1, ("fidelity_cdf.png", "Fidelity: the robot's joint error per PD tick (RMS over the mocap "
                           "joints) at lag 0 and at the best lag, the RMS against the lag, and the marker error of "
                           "the robot's posture per frame."))
    else:
        missing.append("fidelity: " + (fid.get("reason", "no fidelity.json") if fid else "no fidelity.json"))

    # tables for the page
    sessions = [(i, s["start"], s["host"], f'{s["domain"]} {s["transport"]}', s["command"])
                for i, s in enumerate(summary["sessions"])]
    def seq_gaps(csv_name):
        """Sequence numbers missing in each run of a topic's publisher (a session, cut where the numbers
        start again: a restart): lost on the way to the recorder, or never published."""
        t = tables.get(csv_name[:-4]) if csv_name.endswith(".csv") else None
        if t is None or "seq" not in t:
            return ""
        gaps = 0
        for session in np.unique(t["session"]):
            seq = t["seq"][t["session"] == session]  # in arrival order
            for run in np.split(seq, np.where(np.diff(seq) < -64)[0] + 1):
                run = np.unique(run)
                gaps += int(run[-1] - run[0] + 1 - len(run))
        return gaps

    topics = [(t["topic"], t["type"], t["samples"], seq_gaps(t["csv"]), t["csv"]) for t in summary["topics"]]
    lat_rows = []
    for s in stages:
        if s is None:
            continue
        label, source, _, ms = s
        lat_rows.append((label, f"mimic/{source}", len(ms), f"{percentile(ms, 50):.3f}", f"{percentile(ms, 99):.3f}",
                         f"{np.max(ms):.3f}"))
    solver_rows = []
    if pose is not None:
        ok = pose["status"] != POSE_FAILED
        solver_rows = [
            ("poses", len(pose["seq"])),
            ("failed", int(np.sum(~ok))),
            ("re-initialised", int(np.sum(pose["status"] == POSE_REINITIALISED))),
            ("iterations median / mean", f'{np.median(pose["iterations"][ok]):.0f} / '
                                         f'{np.mean(pose["iterations"][ok]):.1f}'),
            ("median marker residual, median over frames, mm", f'{np.median(pose["residual_median_mm"][ok]):.3f}'),
            ("solve time p50 / p99, ms", f'{percentile(pose["solve_ms"][ok], 50):.3f} / '
                                         f'{percentile(pose["solve_ms"][ok], 99):.3f}'),
        ]
    plant_rows = []
    if plant is not None:
        err = plant["tracking_error_rms"]
        plant_rows = [
            ("PD ticks recorded", len(err)),
            ("tracking error RMS p50 / max, deg", f"{np.degrees(np.median(err)):.3f} / {np.degrees(np.max(err)):.3f}"),
            ("missed deadlines (last)", int(plant["missed_deadlines"][-1])),
            ("ticks holding", int(np.sum(plant["holding"] > 0))),
            ("ticks in a planned transition / transitions begun",
             f'{int(np.sum(plant["transition"] > 0))} / {int(plant["transitions"][-1])}'),
        ]

    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1150px;margin:1em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;padding:3px 8px;"
        "font-size:90%;text-align:left}img{max-width:100%;border:1px solid #eee}figure{margin:1em 0 2em}"
        "figcaption{color:#444}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>Recording <code>{html.escape(summary['recording'])}</code>: {summary['file_size']} bytes, "
        f"{summary['records']} records, {summary['duration_s']:.1f} s of samples.",
    ]
    if summary["ignored_bytes"]:
        parts.append(f" Ignored {summary['ignored_bytes']} bytes of a partial last record (the recorder stopped "
                     "while writing it).")
    parts.append("</p><p>Timestamps are CLOCK_MONOTONIC of the hosts that took them: across hosts the latency "
                 "figures need synchronised clocks (PTP/chrony).</p>")
    if fid is not None and fid.get("available"):
        rows = [("lag 0: RMS / max, deg", f"{fid['rms0_deg']:.2f} / {fid['max0_deg']:.1f}"),
                ("best lag, ms (the delay a viewer sees)",
                 f"{fid['lag_ms']:.1f}" + (" (the end of the search)" if fid["best_at_limit"] else "")),
                ("at the best lag: RMS / max, deg", f"{fid['rms_best_deg']:.2f} / {fid['max_best_deg']:.1f}"),
                ("PD ticks compared", fid["compared"])]
        m = fid.get("markers")
        if m:
            rows.append(("marker error of the robot's posture, per-frame median, median / p95, mm: lag 0",
                         f"{m['median0_mm']:.1f} / {m['p95_0_mm']:.1f}"))
            rows.append(("... at the best lag", f"{m['median_best_mm']:.1f} / {m['p95_best_mm']:.1f}"))
            rows.append(("the ik's own residual, median, mm", f"{m['ik_median_mm']:.2f}"))
        else:
            rows.append(("marker error", "not computed: " + fid.get("markers_missing", "")))
        worst = sorted(fid["joints"], key=lambda j: -j["rms_best_deg"])
        joint_rows = [(j["name"], f"{j['rms0_deg']:.2f}", f"{j['max0_deg']:.1f}", f"{j['rms_best_deg']:.2f}",
                       f"{j['max_best_deg']:.1f}") for j in worst]
        parts += ["<h2>Fidelity: the robot against the performer</h2>",
                  "<p>The plant's measured joint angles against the ik's body poses on the capture clock, over the "
                  "mocap joints; the best lag minimises the RMS (robot compared with the performer that much "
                  "earlier).</p>", table(rows, ["", ""]),
                  table(joint_rows, ["joint (worst first)", "RMS lag 0, deg", "max lag 0, deg", "RMS best lag, deg",
                                     "max best lag, deg"])]
    clip_path = os.path.join(d, "clip.json")
    clip = json.load(open(clip_path)) if os.path.exists(clip_path) else {"available": False, "reason": "no clip.json"}
    parts.append("<h2>Clip: the robot beside the performer</h2>")
    if clip.get("available"):
        parts.append(f"<figure><video src='{html.escape(clip['file'])}' controls loop muted autoplay playsinline "
                     "style='max-width:100%'></video><figcaption>The recording's first "
                     f"{clip['seconds']:g} s: DB at the plant's measured angles (right) beside DB at the performer's "
                     "(mimic/body_pose, left, orange), on the recording's clock (mimic-render)</figcaption></figure>")
    else:
        parts.append(f"<p><em>No clip: {html.escape(clip.get('reason', ''))}.</em></p>")
    parts += ["<h2>Sessions</h2>", table(sessions, ["#", "started", "host", "domain", "command"]),
              "<h2>Topics</h2>", table(topics, ["topic", "type", "samples", "gaps in seq", "CSV"])]
    if lat_rows:
        parts += ["<h2>Latency, ms</h2>", table(lat_rows, ["stage", "from", "n", "p50", "p99", "max"])]
    if solver_rows:
        parts += ["<h2>Solver</h2>", table(solver_rows, ["", ""])]
    if plant_rows:
        parts += ["<h2>Plant</h2>", table(plant_rows, ["", ""])]
    parts.append("<h2>Figures</h2>")
    for name, caption in figures:
        parts.append(f"<figure><img src='{name}' alt='{html.escape(name)}'><figcaption>{html.escape(caption)}"
                     "</figcaption></figure>")
    for m in missing:
        parts.append(f"<p><em>Not drawn: {html.escape(m)}.</em></p>")
    parts.append("</body></html>")
    with open(os.path.join(d, "index.html"), "w") as f:
        f.write("\n".join(parts) + "\n")
    print(f"report_plots: {len(figures)} figures in {d}" + (f", {len(missing)} not drawn" if missing else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
