"""Drawing pieces the paper's figures share: colours, obstacles with their d_s rings, the
field boundary and the coverage maps (Figs. 15 and 16), all from saved results.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .figures import draw_geometry  # noqa: E402
from .paper_results import footprints, load_coverage, load_record, load_trajectory  # noqa: E402

SIDE_COLOURS = {"right": "#d7301f", "left": "#2b8cbe", "none": "0.5"}
OBSTACLE_COLOUR = "#fec44f"  # the paper's yellow blocks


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


def _field(ax, rec: dict[str, Any]) -> None:
    ring = np.asarray(rec["field_m"] + rec["field_m"][:1])
    ax.plot(ring[:, 0], ring[:, 1], "k:", linewidth=0.9)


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
