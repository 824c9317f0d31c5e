"""The example fields under scenarios/fields/ flown closed loop: coverage, holes, connections, figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from matplotlib.figure import Figure

from sprayavoid.app.run import run_scenario, write_outcome
from sprayavoid.metrics.coverage import coverage, ideal_region
from sprayavoid.mission.scenario import load_scenario, shipped_scenario_path
from sprayavoid.report.figures import draw_plan

FIELDS = ["fields/l_paddock", "fields/u_meadow", "fields/wedge_orchard"]


@pytest.fixture(scope="module")
def outcomes():
    return {name: run_scenario(load_scenario(shipped_scenario_path(name))) for name in FIELDS}


@pytest.mark.parametrize("name", FIELDS)
def test_example_field_flown(outcomes, name: str) -> None:
    out = outcomes[name]
    sc = out.scenario
    s = out.summary
    assert s["status"] == "completed", s["reason"]
    assert s["collisions"] == 0
    assert s["coverage_pct"] >= 98.0
    m = sc.mission()
    gap = m.path_gap_m
    field = sc.field_polygon()
    zones = shapely.union_all(sc.keep_out_polygons())
    # the ideal region is the spraying legs' swath minus the keep-out zones
    ideal = ideal_region(m)
    assert ideal.intersection(zones).area < 1e-6
    assert ideal.area == pytest.approx(s["ideal_area_m2"])
    # the flight stays in the field (within half a swath) and away from the keep-out zones
    traj = out.trajectory
    xy = traj.xy[traj.leg >= 1]
    pts = shapely.points(xy)
    assert float(np.max(shapely.distance(field, pts))) <= 0.5 * gap
    assert float(np.min(shapely.distance(zones, pts))) >= 0.5 * sc.safe_distance_m
    # the connections do not spray: no spraying sample on a connection leg
    conn_legs = [k for k in range(1, len(m.legs) + 1) if not m.sprays(k)]
    assert conn_legs
    assert not np.any(traj.spraying & np.isin(traj.leg, conn_legs))
    # the planned field (minus keep-out zones) is nearly all sprayed too
    sprayable = field.difference(zones.buffer(sc.safe_distance_m))
    cov = coverage(m, traj.xy, traj.spraying)
    assert cov.sprayed.intersection(sprayable).area / sprayable.area >= 0.98


def test_example_field_figure(outcomes, tmp_path: Path) -> None:
    out = outcomes["fields/u_meadow"]
    paths = write_outcome(out, tmp_path / "u_meadow")
    assert paths["top_view"].stat().st_size > 10_000
    plan = out.scenario.coverage_plan()
    fig = Figure()
    ax = fig.add_subplot()
    draw_plan(ax, plan, out.scenario.keep_out_polygons())
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels.count("spray lines") == 1 and labels.count("connections (no spray)") == 1
    n_lines = len(plan.lines) + len(plan.connections()) + len(plan.transit.interiors)
    assert len(ax.get_lines()) == n_lines
    assert len(ax.patches) == len(plan.cells) + 1 + len(out.scenario.keep_out_polygons())
    assert [t.get_text() for t in ax.texts] == [str(i) for i in range(len(plan.cells))]
