"""The paper's figures of Segments 3 and 4 (Figs. 14–16: field missions), from saved results.

Every level's path per path gap, and the coverage maps. Listed in
:data:`sprayavoid.report.paper_figures.FIGURES`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .paper_draw import OBSTACLE_COLOUR, _coverage_legend, _coverage_map, _field, _level_colours, _obstacles  # noqa: E402
from .paper_results import footprints, load_document, load_record, load_trajectory  # noqa: E402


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
