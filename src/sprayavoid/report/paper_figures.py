"""The paper's figures, redrawn from a reproduction's saved results (``sprayavoid reproduce``).

Every function reads only what the reproduction wrote into its output folder: the segment
documents (``segmentN.json``) and, per run, ``runs/segmentN/<run>/record.json``,
``trajectory.parquet`` (20 Hz), ``ticks.parquet`` (10 Hz tick log) and ``coverage.json`` (the
ideal, sprayed and uncovered regions). Nothing here simulates.

========================== ===================================================== ==========
file (in ``figures/``)     content                                               paper
========================== ===================================================== ==========
segment1_paths.png         top view of every level with the pole and its d_s     Figs. 10a, 12
segment1_timeseries.png    radar, lasers, commands and state changes at 10 %     Fig. 10c
segment1_levels.png        position, velocity and attitude of every level        Fig. 11a–c
segment1_times.png         travel time per level, ours and the paper's           Fig. 11d
segment2_approaches.png    the left, centre and right approaches to the box      Fig. 13
segment2_sweep.png         lateral-offset sweep: paths, side, min clearance      (docs/method.md §10)
segment3_paths.png         every flight path per path gap with the obstacles     Fig. 14
segment3_coverage.png      coverage map of the 2 m gap mission at 10 %           Fig. 15
segment4_coverage.png      coverage maps at 10, 50, 100 % with d_s = 2 m         Fig. 16
========================== ===================================================== ==========
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ..io.files import atomic_write  # noqa: E402
from ..io.tables import read_table  # noqa: E402
from .figures import draw_geometry, sensor_time_series  # noqa: E402

SIDE_COLOURS = {"right": "#d7301f", "left": "#2b8cbe", "none": "0.5"}
OBSTACLE_COLOUR = "#fec44f"  # the paper's yellow blocks
DPI = 100


# --- reading saved results ---------------------------------------------------------------
def load_document(out_dir: Path, segment: int) -> dict[str, Any]:
    """``segmentN.json`` of a reproduction."""
    return json.loads((Path(out_dir) / f"segment{segment}.json").read_text())


def run_dir(out_dir: Path, segment: int, run_id: str) -> Path:
    return Path(out_dir) / "runs" / f"segment{segment}" / run_id


@lru_cache(maxsize=512)
def _record(path: str, mtime: float) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def load_record(out_dir: Path, segment: int, run_id: str) -> dict[str, Any]:
    p = run_dir(out_dir, segment, run_id) / "record.json"
    return _record(str(p), p.stat().st_mtime)


def load_trajectory(out_dir: Path, segment: int, run_id: str) -> dict[str, np.ndarray]:
    return read_table(run_dir(out_dir, segment, run_id) / "trajectory.parquet")


def load_ticks(out_dir: Path, segment: int, run_id: str) -> dict[str, np.ndarray]:
    return read_table(run_dir(out_dir, segment, run_id) / "ticks.parquet")


def load_coverage(out_dir: Path, segment: int, run_id: str) -> dict[str, Any]:
    """The coverage geometries of a run (shapely) and its coverage percentage."""
    raw = json.loads((run_dir(out_dir, segment, run_id) / "coverage.json").read_text())
    return {k: (shapely.from_wkt(v) if k != "coverage_pct" else v) for k, v in raw.items()}


def footprints(record: dict[str, Any]) -> list:
    return [shapely.from_wkt(w) for w in record["obstacle_footprints_wkt"]]


def _level_colours(levels: list[float]) -> dict[float, Any]:
    cmap = plt.get_cmap("viridis")
    n = max(1, len(levels) - 1)
    return {lv: cmap(0.05 + 0.85 * i / n) for i, lv in enumerate(levels)}


def _obstacles(ax, fps, safe_distance_m: float | None, colour: str = "0.2") -> None:
    for fp in fps:
        if safe_distance_m:
            draw_geometry(ax, fp.buffer(safe_distance_m), facecolor="none", edgecolor="#fd8d3c", linestyle=":", linewidth=1.0)
        draw_geometry(ax, fp, facecolor=colour, edgecolor="0.1", linewidth=0.6)


def _spray_xy(traj: dict[str, np.ndarray]) -> np.ndarray:
    return np.column_stack([traj["x"], traj["y"]])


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


# --- Segments 3 and 4 --------------------------------------------------------------------
def _field(ax, rec: dict[str, Any]) -> None:
    ring = np.asarray(rec["field_m"] + rec["field_m"][:1])
    ax.plot(ring[:, 0], ring[:, 1], "k:", linewidth=0.9)


def segment3_paths(out_dir: Path):
    """Fig. 14: every level's path per path gap, with the obstacles and the field boundary."""
    doc = load_document(out_dir, 3)
    gaps = sorted({r["params"]["path_gap_m"] for r in doc["rows"]}, reverse=True)
    levels = sorted({r["params"]["liquid_level"] for r in doc["rows"]})
    colours = _level_colours(levels)
    fig, axes = plt.subplots(len(gaps), 1, figsize=(10, 3.6 * len(gaps)), squeeze=False)
    for ax, gap in zip(axes[:, 0], gaps, strict=True):
        rows = [r for r in doc["rows"] if r["params"]["path_gap_m"] == gap]
        rec0 = load_record(out_dir, 3, rows[0]["run_id"])
        _field(ax, rec0)
        for r in rows:
            tr = load_trajectory(out_dir, 3, r["run_id"])
            lv = r["params"]["liquid_level"]
            ax.plot(tr["x"], tr["y"], color=colours[lv], linewidth=0.8, label=f"{100 * lv:.0f} %")
        _obstacles(ax, footprints(rec0), None, colour=OBSTACLE_COLOUR)
        ax.set_aspect("equal")
        ax.set_xlim(-23, 23)
        ax.set_ylim(-14.5, 2.5)
        ax.set_ylabel("y (m)")
        ax.set_title(f"{gap:g} m path gap at {rows[0]['params']['speed_mps']:g} m/s", fontsize=10)
        ax.legend(fontsize=7.5, loc="center left", bbox_to_anchor=(1.0, 0.5))
    axes[-1, 0].set_xlabel("x (m)")
    fig.suptitle("Segment 3: flight paths at five liquid levels (like Fig. 14)")
    fig.tight_layout()
    return fig


def _coverage_map(ax, out_dir: Path, segment: int, run_id: str, title: str) -> None:
    rec = load_record(out_dir, segment, run_id)
    cov = load_coverage(out_dir, segment, run_id)
    tr = load_trajectory(out_dir, segment, run_id)
    draw_geometry(ax, cov["ideal"], facecolor="none", edgecolor="0.3", linestyle="--", linewidth=0.8)
    draw_geometry(ax, cov["sprayed"].intersection(cov["ideal"]), facecolor="#a6d96a", edgecolor="none", alpha=0.8)
    draw_geometry(ax, cov["uncovered"], facecolor="#d7191c", edgecolor="#d7191c", linewidth=0.3)
    _obstacles(ax, footprints(rec), rec["safe_distance_m"], colour=OBSTACLE_COLOUR)
    ax.plot(tr["x"], tr["y"], color="0.15", linewidth=0.5)
    m = rec["metrics"]
    ax.set_aspect("equal")
    b = cov["ideal"].bounds
    ax.set_xlim(b[0] - 1, b[2] + 1)
    ax.set_ylim(b[1] - 1, b[3] + 1)
    ax.set_title(
        f"{title}: coverage {m['coverage_pct']:.2f} % ({m['coverage_area_m2']:.1f} of {m['ideal_area_m2']:.0f} m²)", fontsize=9.5
    )
    ax.set_ylabel("y (m)")


def _coverage_legend(ax) -> None:
    handles = [
        Line2D([], [], color="#a6d96a", linewidth=6, label="sprayed (A_C)"),
        Line2D([], [], color="#d7191c", linewidth=6, label="not sprayed"),
        Line2D([], [], color="0.3", linestyle="--", label="ideal region (A_CI)"),
        Line2D([], [], color="0.15", linewidth=0.8, label="flown path"),
        Line2D([], [], color=OBSTACLE_COLOUR, linewidth=6, label="obstacle"),
        Line2D([], [], color="#fd8d3c", linestyle=":", label="d_s ring"),
    ]
    ax.legend(handles=handles, fontsize=7.5, loc="center left", bbox_to_anchor=(1.0, 0.5))


def segment3_coverage(out_dir: Path, run_id: str = "gap2_level_010"):
    """Fig. 15: the coverage map of one Segment 3 mission (default: 2 m gap, 10 %)."""
    doc = load_document(out_dir, 3)
    row = next(r for r in doc["rows"] if r["run_id"] == run_id)
    fig, ax = plt.subplots(figsize=(11, 4.4))
    _coverage_map(
        ax,
        out_dir,
        3,
        run_id,
        f"{row['params']['path_gap_m']:g} m gap, "
        f"{100 * row['params']['liquid_level']:.0f} % (paper {row['paper']['coverage_pct']:.2f} %)",
    )
    ax.set_xlabel("x (m)")
    _coverage_legend(ax)
    fig.suptitle("Segment 3: spray coverage (like Fig. 15)")
    fig.tight_layout()
    return fig


def segment4_coverage(out_dir: Path):
    """Fig. 16: coverage maps of the d_s = 2 m missions."""
    doc = load_document(out_dir, 4)
    fig, axes = plt.subplots(len(doc["rows"]), 1, figsize=(11, 3.9 * len(doc["rows"])), squeeze=False)
    for ax, r in zip(axes[:, 0], doc["rows"], strict=True):
        _coverage_map(
            ax, out_dir, 4, r["run_id"], f"{100 * r['params']['liquid_level']:.0f} % (paper {r['paper']['coverage_pct']:.2f} %)"
        )
        _coverage_legend(ax)
    axes[-1, 0].set_xlabel("x (m)")
    fig.suptitle("Segment 4: coverage with d_s = 2 m, 3 m gap at 3.5 m/s (like Fig. 16)")
    fig.tight_layout()
    return fig


FIGURES = {
    1: {
        "segment1_paths": segment1_paths,
        "segment1_timeseries": segment1_timeseries,
        "segment1_levels": segment1_levels,
        "segment1_times": segment1_times,
    },
    2: {"segment2_approaches": segment2_approaches, "segment2_sweep": segment2_sweep},
    3: {"segment3_paths": segment3_paths, "segment3_coverage": segment3_coverage},
    4: {"segment4_coverage": segment4_coverage},
}


def segment_figures(segment: int, out_dir: Path) -> dict[str, Path]:
    """Draw a segment's figures into ``out_dir/figures/`` from the saved results; name → path."""
    out = {}
    for name, fn in FIGURES[segment].items():
        out[name] = save_png(fn(Path(out_dir)), Path(out_dir) / "figures" / f"{name}.png")
    return out


def save_png(fig, path: Path, dpi: int = DPI) -> Path:
    """Save a figure as PNG atomically (temporary file + rename) and close it."""
    try:
        atomic_write(Path(path), lambda p: fig.savefig(p, dpi=dpi, format="png"))
    finally:
        plt.close(fig)
    return Path(path)
