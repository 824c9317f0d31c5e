"""The figures of one run, drawn from the files the run wrote (``trajectory.parquet``,
``log.parquet``) and its scenario: a top view (like the paper's Figs. 10a/15) and the sensor
and command time series (like Fig. 10c)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..metrics.coverage import coverage
from ..mission.scenario import Scenario
from ..sim.outputs import read_table
from .figures import draw_plan, save, sensor_time_series, top_view


def run_figures(run_dir: Path, scenario: Scenario) -> dict[str, Path]:
    """Draw ``top_view.png`` and ``timeseries.png`` into ``run_dir`` from its saved tables."""
    traj = read_table(run_dir / "trajectory.parquet")
    ticks = read_table(run_dir / "log.parquet")
    mission = scenario.mission()
    xy = np.column_stack([traj["x"], traj["y"]])
    spraying = (traj["phase"] == 1) | (traj["phase"] == 2)
    if mission.spray_legs is not None:  # a cell route: the connections do not spray
        spraying &= mission.spray_mask(traj["leg"])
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
    out = {"top_view": save(fig, run_dir / "top_view.png")}
    out["timeseries"] = save(sensor_time_series(ticks, title=f"{scenario.name}: sensors, commands and states"),
                             run_dir / "timeseries.png")
    return out
