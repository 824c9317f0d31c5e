"""The figures of one run, drawn from the files the run wrote (``trajectory.parquet``,
``log.parquet``) and its scenario: a top view (like the paper's Figs. 10a/15) and the sensor
and command time series (like Fig. 10c)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..io.tables import read_table
from ..metrics.coverage import coverage
from ..mission.scenario import Scenario
from .figures import draw_geometry, draw_plan, drawable, save, sensor_time_series, top_view


def top_view_figure(scenario: Scenario, trajectory: Mapping[str, np.ndarray]):
    """The top view of a run (like the paper's Figs. 10a/15): path, obstacles with their d_s
    rings, waypoints, sprayed and missed areas; ``trajectory`` as in ``trajectory.parquet``
    (columns ``x``, ``y``, ``phase``, ``leg`` and, since issue 11, ``pump`` and ``patch``).

    With a patch route the missed area is drawn twice: what the lines left and the patch then
    sprayed (blue, "patched"), and what is still missed after it (red); the patch legs' path is
    drawn apart (orange). Returns the matplotlib figure."""
    from ..metrics.coverage import sprayed_region
    from ..metrics.missed import sprayable_region

    mission = scenario.mission()
    xy = np.column_stack([trajectory["x"], trajectory["y"]])
    if "pump" in trajectory:
        spraying = np.asarray(trajectory["pump"], dtype=bool)
    else:
        spraying = mission.spraying(trajectory["phase"], trajectory["leg"])
    on_patch = np.asarray(trajectory["patch"], dtype=bool) if "patch" in trajectory else np.zeros(len(xy), dtype=bool)
    cov = coverage(mission, xy, spraying)
    fps = [fp for fp, _ in scenario.obstacle_footprints()]
    sprayable = sprayable_region(cov.ideal, fps)
    missed_after = sprayable.difference(cov.sprayed)
    plan = scenario.coverage_plan()
    fig, ax = plt.subplots(figsize=(12, 5) if plan is None else (11, 8))
    lines_xy = xy[~on_patch] if on_patch.any() else xy
    top_view(
        ax, lines_xy, fps, scenario.safe_distance_m,
        waypoints=np.asarray(mission.waypoints) if plan is None else None, ideal=cov.ideal, sprayed=cov.sprayed,
        uncovered=None,
    )
    title = f"{scenario.name}: liquid {100 * scenario.liquid_level:.0f} %, ACP {cov.coverage_pct:.2f} %"
    s_after = 100.0 * (1.0 - missed_after.area / sprayable.area) if sprayable.area > 0 else float("nan")
    if on_patch.any():
        sprayed_before = sprayed_region(xy[~on_patch], spraying[~on_patch], mission.path_gap_m)
        missed_before = sprayable.difference(sprayed_before)
        patched = missed_before.difference(missed_after)
        s_before = 100.0 * (1.0 - missed_before.area / sprayable.area) if sprayable.area > 0 else float("nan")
        draw_geometry(ax, patched, facecolor="#2c7bb6", edgecolor="#2c7bb6", alpha=0.8)
        ax.plot(xy[on_patch, 0], xy[on_patch, 1], color="#f46d43", linewidth=1.0, label="patch path")
        ax.fill([], [], color="#2c7bb6", alpha=0.8, label=f"missed by the lines, patched ({patched.area:.1f} m²)")
        title += f", sprayable {s_before:.2f} % → {s_after:.2f} % with the patch"
    else:
        title += f", sprayable {s_after:.2f} %"
    draw_geometry(ax, missed_after, facecolor="#d7191c", edgecolor="#d7191c", alpha=0.9)
    ax.fill([], [], color="#b8e186", alpha=0.6, label="sprayed")
    ax.fill([], [], color="#d7191c", alpha=0.9, label=f"missed ({missed_after.area:.1f} m²)")
    ax.fill([], [], color="0.2", label="obstacles")
    ax.plot([], [], color="#fdae61", linestyle=":", label="d_s rings")
    if plan is not None:
        draw_plan(ax, plan, scenario.keep_out_polygons())
    ax.set_title(drawable(title), fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig


def timeseries_figure(scenario: Scenario, ticks: Mapping[str, np.ndarray]):
    """Sensors, commands and states over time (like Fig. 10c) from the tick log (``log.parquet``)."""
    return sensor_time_series(ticks, title=f"{scenario.name}: sensors, commands and states")


def run_figures(run_dir: Path, scenario: Scenario) -> dict[str, Path]:
    """Draw ``top_view.png`` and ``timeseries.png`` into ``run_dir`` from its saved tables."""
    traj = read_table(run_dir / "trajectory.parquet")
    ticks = read_table(run_dir / "log.parquet")
    out = {"top_view": save(top_view_figure(scenario, traj), run_dir / "top_view.png")}
    out["timeseries"] = save(timeseries_figure(scenario, ticks), run_dir / "timeseries.png")
    return out
