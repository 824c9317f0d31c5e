"""Segment 2's sweep definition: offsets across the whole avoid region, the geometric shorter side."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import Point

from sprayavoid.experiments import segment2
from sprayavoid.mission.scenario import load_scenario, obstacle_footprint, shipped_scenario_path

BOX = obstacle_footprint(load_scenario(shipped_scenario_path("paper/segment2_centre")).obstacles[0])
POLE = obstacle_footprint(load_scenario(shipped_scenario_path("paper/segment1")).obstacles[0])


def test_box_lateral_half_extent():
    ys = [y for _, y in BOX.exterior.coords]
    assert max(ys) == pytest.approx(0.495, abs=1e-3) and min(ys) == pytest.approx(-0.495, abs=1e-3)


@pytest.mark.parametrize(("fp", "half"), [(BOX, 0.495), (POLE, 0.1)])
def test_sweep_covers_the_whole_avoid_region_in_5_cm_steps(fp, half):
    ys = [y for _, y in fp.exterior.coords]
    reach = 1.0 + (max(ys) - min(ys)) / 2
    offs = segment2.sweep_offsets((max(ys) - min(ys)) / 2)
    assert offs == sorted(offs) and offs == [-o for o in reversed(offs)]
    assert all(abs(b - a - 0.05) < 1e-9 for a, b in zip(offs, offs[1:], strict=False))
    assert max(offs) < reach <= max(offs) + 0.05 + 1e-9  # strictly inside, and the next step would be outside
    assert 0.0 in offs
    # every swept line passes within d_s of the footprint (the obstacle is a threat on every line)
    for y in offs:
        lat_min = min(abs(yy - y) for yy in ys) if not (min(ys) <= y <= max(ys)) else 0.0
        assert lat_min < 1.0


def test_sweep_sizes():
    specs = segment2.specs()
    assert sum(s.params.get("sweep") == "box" for s in specs) == 59
    assert sum(s.params.get("sweep") == "pole" for s in specs) == 43
    assert [s.run_id for s in specs[:3]] == ["approach_left", "approach_centre", "approach_right"]
    assert len({s.run_id for s in specs}) == len(specs)


@pytest.mark.parametrize(
    ("line_y", "expected", "right", "left"),
    [
        (-0.4, "right", 0.095, 0.895),  # box mostly on the drone's left → the short way is right
        (0.4, "left", 0.895, 0.095),
        (0.0, "either", 0.495, 0.495),
        (-1.2, "right", 0.0, 1.695),  # the whole box already on the left
        (1.2, "left", 1.695, 0.0),
    ],
)
def test_shorter_side_of_the_box(line_y, expected, right, left):
    r, lft = segment2.lateral_moves(BOX, (-20.0, line_y), 0.0)
    assert (r, lft) == pytest.approx((right, left), abs=2e-3)
    assert segment2.shorter_side(BOX, (-20.0, line_y), 0.0) == expected


def test_shorter_side_follows_the_heading():
    # flying west (heading π) mirrors left and right
    assert segment2.shorter_side(BOX, (20.0, -0.4), math.pi) == "left"
    # flying north along x = 0.3 past a pole at the origin: the pole is on the left → go right
    assert segment2.shorter_side(Point(0, 0).buffer(0.1), (0.3, -20.0), math.pi / 2) == "right"
    assert segment2.shorter_side(Point(0, 0).buffer(0.1), (-0.05, -20.0), math.pi / 2) == "left"


def test_sweep_overrides_move_the_flight_line():
    spec = next(s for s in segment2.specs() if s.run_id == segment2.sweep_run_id("box", -0.35))
    sc = load_scenario(spec.scenario_path(), overrides=list(spec.overrides), liquid=spec.liquid_level)
    assert sc.mission().waypoints[:, 1].tolist() == [-0.35, -0.35, -0.35]
    assert spec.params == {"sweep": "box", "line_y_m": -0.35, "obstacle_lateral_m": 0.35}
