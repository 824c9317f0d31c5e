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
from .figures import draw_plan, save, sensor_time_series, top_view


def top_view_figure(scenario: Scenario, trajectory: Mapping[str, np.ndarray]):
    """The top view of a run (like the paper's Figs. 10a/15): path, obstacles with their d_s
    rings, waypoints, sprayed and uncovered areas; ``trajectory`` as in ``trajectory.parquet``
    (columns ``x``, ``y``, ``phase``). Returns the matplotlib figure."""
    mission = scenario.mission()
    xy = np.column_stack([trajectory["x"], trajectory["y"]])
    spraying = mission.spraying(trajectory["phase"], trajectory["leg"])
    cov = coverage(mission, xy, spraying)
    plan = scenario.coverage_plan()
    fig, ax = plt.subplots(figsize=(10, 5) if plan is None else (9, 8))
    top_view(
        ax, xy, [fp for fp, _ in scenario.obstacle_footprints()], scenario.safe_distance_m,
        waypoints=np.asarray(mission.waypoints) if plan is None else None, ideal=cov.ideal, sprayed=cov.sprayed,
        uncovered=cov.uncovered,
    )
    if plan is not None:
        draw_plan(ax, plan, scenario.keep_out_polygons())
    ax.set_title(f"{scenario.name}: liquid {100 * scenario.liquid_level:.0f} %, coverage {cov.coverage_pct:.2f} % "
                 f"(uncovered in red)")
    ax.legend(fontsize=8, loc="best")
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
