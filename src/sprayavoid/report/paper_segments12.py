"""The paper's figures of Segments 1 and 2 (Figs. 10–13 and the lateral-offset sweep), from saved results.

Segment 1 (the pole at six liquid levels): paths, the sensor time series, the flight history and
the travel times; Segment 2 (the tilted box): the three approaches and the sweep. Listed in
:data:`sprayavoid.report.paper_figures.FIGURES`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .figures import sensor_time_series  # noqa: E402
from .paper_draw import SIDE_COLOURS, _level_colours, _obstacles  # noqa: E402
from .paper_results import footprints, load_document, load_record, load_ticks, load_trajectory  # noqa: E402


# --- Segment 1 ---------------------------------------------------------------------------
def segment1_paths(out_dir: Path):
    """Top view of every level's path with the pole, its d_s ring and the ideal lateral move."""
    doc = load_document(out_dir, 1)
    levels = [r["params"]["liquid_level"] for r in doc["rows"]]
    colours = _level_colours(levels)
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 6.6), gridspec_kw={"height_ratios": [1, 1.6]})
    rec0 = load_record(out_dir, 1, doc["rows"][0]["run_id"])
    fps = footprints(rec0)
    ds = rec0["safe_distance_m"]
    ideal = -doc["setup"]["ideal_y_move_cm"] / 100.0
    for ax in (ax0, ax1):
        _obstacles(ax, fps, ds)
        wp = np.asarray(rec0["waypoints_m"])
        ax.plot(wp[1:, 0], wp[1:, 1], "k--", linewidth=0.6)
        ax.axhline(ideal, color="0.4", linestyle="-.", linewidth=0.7)
    for r in doc["rows"]:
        tr = load_trajectory(out_dir, 1, r["run_id"])
        lv = r["params"]["liquid_level"]
        label = f"{100 * lv:.0f} %: y max {r['ours']['y_max_move_cm']:.0f} cm (paper {r['paper']['y_max_move_cm']:.0f})"
        for ax in (ax0, ax1):
            ax.plot(tr["x"], tr["y"], color=colours[lv], linewidth=1.1, label=label if ax is ax1 else None)
    ax0.set_xlim(-21, 21)
    ax0.set_ylim(-2.2, 1.2)
    ax0.set_title("Segment 1: paths at six liquid levels (top view, like Figs. 10a and 12)")
    ax1.set_xlim(-5, 7)
    ax1.set_ylim(-2.0, 1.3)
    ax1.set_aspect("equal")
    ax1.text(6.9, ideal - 0.05, f"ideal lateral move r + d_s = {-ideal:.2f} m", ha="right", va="top", fontsize=8, color="0.3")
    ax1.legend(fontsize=7.5, loc="upper left", ncol=2)
    for ax in (ax0, ax1):
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    ax1.set_title(f"zoom: pole (black), d_s = {ds:g} m ring (dotted), path line (dashed)", fontsize=9)
    fig.tight_layout()
    return fig


def segment1_timeseries(out_dir: Path, run_id: str = "level_010"):
    """Fig. 10c: radar d_b/d_c, lasers d1–d4 and the velocity commands with the state changes; the
    paper's event times (points a–g) are marked on the command axis."""
    doc = load_document(out_dir, 1)
    row = next(r for r in doc["rows"] if r["run_id"] == run_id)
    ticks = load_ticks(out_dir, 1, run_id)
    lv = row["params"]["liquid_level"]
    fig = sensor_time_series(ticks, title=f"Segment 1 at {100 * lv:.0f} %: sensors, commands and states (like Fig. 10c)")
    ax = fig.axes[-1]
    paper_tl = row["paper"].get("timeline_s", {})
    letters = {"forward": "a", "slow_down": "b", "sidestep": "d", "pass": "e", "return": "f", "on_line": "g"}
    y = ax.get_ylim()[0]
    for k, letter in letters.items():
        if k in paper_tl:
            ax.plot([paper_tl[k]], [y], marker="^", color="k", markersize=6, clip_on=False)
            ax.annotate(letter, (paper_tl[k], y), textcoords="offset points", xytext=(0, 6), ha="center", fontsize=7)
    ax.plot([], [], "k^", label="paper's points a–g")
    ax.legend(fontsize=8, loc="upper right")
    return fig


def segment1_levels(out_dir: Path):
    """Fig. 11a–c: x, y, z; vx, vy, vz; roll, pitch, yaw over time for every level."""
    doc = load_document(out_dir, 1)
    levels = [r["params"]["liquid_level"] for r in doc["rows"]]
    colours = _level_colours(levels)
    fig, axes = plt.subplots(3, 3, figsize=(12, 8), sharex=True)
    names = [
        ("x", "x (m)"),
        ("y", "y (m)"),
        ("z", "z (m)"),
        ("vx", "v_x (m/s)"),
        ("vy", "v_y (m/s)"),
        ("vz", "v_z (m/s)"),
        ("roll_deg", "roll (°)"),
        ("pitch_deg", "pitch (°)"),
        ("yaw_deg", "yaw (°)"),
    ]
    for r in doc["rows"]:
        tr = load_trajectory(out_dir, 1, r["run_id"])
        lv = r["params"]["liquid_level"]
        for ax, (k, _) in zip(axes.flat, names, strict=True):
            ax.plot(tr["t"], tr[k], color=colours[lv], linewidth=0.9, label=f"{100 * lv:.0f} %")
    for ax, (_, label) in zip(axes.flat, names, strict=True):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=7.5, loc="lower right")
    fig.suptitle("Segment 1: flight history at six liquid levels (like Fig. 11a–c)")
    fig.tight_layout()
    return fig


def segment1_times(out_dir: Path):
    """Fig. 11d: travel time per level, ours beside the paper's (with the ±25 % band)."""
    doc = load_document(out_dir, 1)
    lv = np.array([r["params"]["liquid_level"] for r in doc["rows"]])
    ours = np.array([r["ours"]["mission_time_s"] or np.nan for r in doc["rows"]])
    pap = np.array([r["paper"]["mission_time_s"] for r in doc["rows"]])
    x = np.arange(len(lv))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.bar(x - 0.2, ours, 0.4, label="ours", color="C0")
    ax.bar(x + 0.2, pap, 0.4, label="paper (Table 4)", color="0.6")
    ax.errorbar(x + 0.2, pap, yerr=0.25 * pap, fmt="none", ecolor="k", capsize=3, linewidth=0.8, label="paper ± 25 %")
    ax.set_xticks(x, [f"{100 * v:.0f} %" for v in lv])
    ax.set_xlabel("liquid level")
    ax.set_ylabel("travel time (s)")
    ax.set_title("Segment 1: travel time (like Fig. 11d)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


# --- Segment 2 ---------------------------------------------------------------------------
def segment2_approaches(out_dir: Path):
    """Fig. 13: the left-, centre- and right-appearing approaches to the tilted box."""
    doc = load_document(out_dir, 2)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.4), sharey=True)
    for ax, r in zip(axes, doc["approaches"], strict=False):
        rec = load_record(out_dir, 2, r["run_id"])
        tr = load_trajectory(out_dir, 2, r["run_id"])
        _obstacles(ax, footprints(rec), rec["safe_distance_m"])
        y0 = r["params"]["line_y_m"]
        ax.axhline(y0, color="k", linestyle="--", linewidth=0.6)
        side = r["ours"]["side"]
        ax.plot(tr["x"], tr["y"], color=SIDE_COLOURS.get(side, "C0"), linewidth=1.3)
        ax.set_xlim(-4, 6)
        ax.set_ylim(-2.6, 2.6)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        exp = r["expected_side"] or "–"
        ax.set_title(
            f"{r['params']['approach']}-appearing (line y = {y0:+.1f} m)\nours: {side}, paper: "
            f"{r['paper']['side']}, expected: {exp}",
            fontsize=9,
        )
    axes[0].set_ylabel("y (m)")
    fig.suptitle("Segment 2: corner cases with the box 1 × 0.4 m at yaw −45°, 10 % (like Fig. 13)")
    fig.tight_layout()
    return fig


def segment2_sweep(out_dir: Path):
    """The fine lateral-offset sweep: every path (coloured by the side taken) and the minimum
    clearance against the obstacle's lateral offset, marking runs that took the longer side."""
    doc = load_document(out_dir, 2)
    obstacles = [s["obstacle"] for s in doc["sweep_summary"]]
    fig, axes = plt.subplots(
        len(obstacles), 2, figsize=(12, 4.2 * len(obstacles)), squeeze=False, gridspec_kw={"width_ratios": [1.15, 1]}
    )
    ds = doc["setup"]["safe_distance_m"]
    for row_axes, name in zip(axes, obstacles, strict=True):
        runs = [r for r in doc["sweep"] if r["params"]["obstacle"] == name]
        ax = row_axes[0]
        rec0 = load_record(out_dir, 2, runs[0]["run_id"])
        for r in runs:
            tr = load_trajectory(out_dir, 2, r["run_id"])
            ax.plot(tr["x"], tr["y"], color=SIDE_COLOURS.get(r["ours"]["side"], "C0"), linewidth=0.6, alpha=0.8)
        _obstacles(ax, footprints(rec0), ds)
        ax.set_xlim(-5, 8)
        ax.set_ylim(-3.6, 3.6)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{name}: {len(runs)} lines, 0.05 m apart (red: avoided right, blue: left)", fontsize=9)
        ax = row_axes[1]
        lat = np.array([r["params"]["obstacle_lateral_m"] for r in runs])
        cl = np.array([r["ours"]["min_clearance_m"] if r["ours"]["min_clearance_m"] is not None else np.nan for r in runs])
        for side, c in SIDE_COLOURS.items():
            sel = np.array([r["ours"]["side"] == side for r in runs])
            if sel.any():
                ax.plot(lat[sel], cl[sel], "o", color=c, markersize=4, label=f"avoided {side}")
        bad = np.array([r["ours"]["shorter_chosen"] is False for r in runs])
        if bad.any():
            ax.plot(lat[bad], cl[bad], "kx", markersize=8, label="longer side taken")
        ax.axhline(ds, color="0.3", linestyle="--", linewidth=0.8, label="d_s")
        ax.axhline(0.9 * ds, color="#d7301f", linestyle=":", linewidth=0.8, label="0.9 d_s")
        ax.set_xlabel("obstacle centre's lateral offset from the line (m, + left)")
        ax.set_ylabel("min clearance (m)")
        ax.set_ylim(0, max(2.5, np.nanmax(cl) + 0.2) if np.isfinite(cl).any() else 2.5)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower center", ncol=3)
    fig.suptitle("Segment 2: lateral-offset sweep across the avoid region, 10 %")
    fig.tight_layout()
    return fig
