"""summary.json metrics: keys, JSON safety, ideal obstacle-free paper missions, scenario helper."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

from sprayavoid.metrics.summary import SUMMARY_KEYS, compute_metrics, scenario_metrics
from sprayavoid.metrics.trajectory import Trajectory, ideal_trajectory
from sprayavoid.mission.scenario import load_scenario, shipped_scenario_path

ISSUE5_KEYS = [
    "mission_time_s",
    "actual_length_m",
    "ideal_length_m",
    "increased_length_m",
    "coverage_pct",
    "coverage_area_m2",
    "ideal_area_m2",
    "avg_z_fall_cm",
    "max_z_fall_cm",
    "y_max_move_cm",
    "roll_max_pos_deg",
    "roll_max_neg_deg",
    "min_clearance_m",
    "collisions",
    "safe_distance_shortfall_m",
    "avoidances",
    "avoidance_sides",
]


#: keys added by issue 15 (whole-body contact and clearance), after the issue-5 keys
ISSUE15_KEYS = [
    "contact_part",
    "contact_obstacle",
    "min_body_clearance_m",
    "min_body_clearance_part",
    "min_body_clearance_obstacle",
    "min_clearance_obstacle",
]


def test_keys_are_the_issue5_keys_then_issue15() -> None:
    assert list(SUMMARY_KEYS) == ISSUE5_KEYS + ISSUE15_KEYS


@pytest.mark.parametrize(("gap", "length", "area"), [(4, 175.0, 704.0), (3, 215.0, 645.0), (2, 295.0, 588.0)])
def test_obstacle_free_paper_missions(gap: int, length: float, area: float) -> None:
    sc = load_scenario(shipped_scenario_path(f"paper/segment3_gap{gap}"), overrides=["obstacles=[]"])
    assert sc.obstacles == ()
    traj = ideal_trajectory(sc.mission(), rate_hz=1000.0)
    out = scenario_metrics(traj, sc)
    assert tuple(out) == SUMMARY_KEYS
    assert out["coverage_pct"] == pytest.approx(100.0, abs=1e-9)
    assert out["ideal_area_m2"] == pytest.approx(area, abs=1e-9)
    assert out["coverage_area_m2"] == pytest.approx(area, abs=1e-6)
    assert out["ideal_length_m"] == length
    assert out["actual_length_m"] == pytest.approx(length, abs=1e-9)
    assert abs(out["increased_length_m"]) < 1e-9
    assert out["avg_z_fall_cm"] == 0.0 and out["max_z_fall_cm"] == 0.0 and out["y_max_move_cm"] < 1e-9
    assert out["min_clearance_m"] is None  # no obstacles: null, not inf
    assert out["collisions"] == 0 and out["safe_distance_shortfall_m"] == 0.0
    assert out["avoidances"] == 0 and out["avoidance_sides"] == []
    json.dumps(out, allow_nan=False)


def test_flying_through_the_obstacles_is_reported() -> None:
    # the ideal route of the 4 m mission runs through obstacle 2 (box at (10, -3), y ∈ [-4, -2])
    sc = load_scenario(shipped_scenario_path("paper/segment3_gap4"))
    out = scenario_metrics(ideal_trajectory(sc.mission(), rate_hz=200.0), sc)
    assert out["collisions"] >= 1
    assert out["min_clearance_m"] == 0.0
    assert out["safe_distance_shortfall_m"] == 1.0


def test_segment1_like_avoidance() -> None:
    # a synthetic Segment 1 flight: right sidestep of 1.2 m around the pole at (0, 0)
    sc = load_scenario(shipped_scenario_path("paper/segment1"))
    corners = np.array([(-20, 0), (-2.5, 0), (-2.5, -1.2), (1.5, -1.2), (1.5, 0), (20, 0)], float)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(corners, axis=0).T))))
    ss = np.union1d(np.linspace(0, s[-1], 4001), s)  # corners sampled exactly
    xy = np.column_stack((np.interp(ss, s, corners[:, 0]), np.interp(ss, s, corners[:, 1])))
    n = len(xy)
    t = 8.0 + ss / 3.0
    climb = np.linspace(0.0, 3.0, 31)
    pos = np.vstack((np.column_stack((np.full(31, -20.0), np.zeros(31), climb)), np.column_stack((xy, np.full(n, 3.0)))))
    tt = np.concatenate((np.linspace(0.0, 3.0, 31), t))
    roll = np.zeros(len(tt))
    roll[40] = math.radians(10.8)
    roll[50] = -math.radians(10.8)
    traj = Trajectory(
        tt,
        pos,
        np.column_stack((roll, np.zeros_like(roll), np.zeros_like(roll))),
        np.concatenate((np.zeros(31, bool), np.ones(n, bool))),
        np.concatenate((np.zeros(31, int), np.ones(n, int))),
    )
    states = ["q0"] * 10 + ["q1"] * 3 + ["q3"] * 3 + ["q5"] + ["q6"] * 5 + ["q8"] + ["q9"] * 3 + ["q0"] * 10
    out = scenario_metrics(traj, sc, states=states)
    assert out["avoidances"] == 1 and out["avoidance_sides"] == ["right"]
    assert out["y_max_move_cm"] == pytest.approx(120.0)
    assert out["min_clearance_m"] == pytest.approx(1.1, abs=1e-3)  # 1.2 m minus the 0.1 m radius
    assert out["safe_distance_shortfall_m"] == 0.0 and out["collisions"] == 0
    assert out["increased_length_m"] == pytest.approx(2.4, abs=1e-9)
    assert out["roll_max_pos_deg"] == pytest.approx(10.8) and out["roll_max_neg_deg"] == pytest.approx(10.8)
    assert out["mission_time_s"] == pytest.approx(tt[-1])
    # 3 m swath (d = 1.5): the lateral legs at x = -2.5 and 1.5 cover x ∈ [-4, -1] and [0, 3],
    # the offset pass covers y up to 0.3, so x ∈ [-1, 0] × y ∈ [0.3, 1.5] stays unsprayed
    assert out["coverage_area_m2"] == pytest.approx(43.0 * 3.0 - 1.0 * 1.2, abs=1e-6)


def test_end_time_ignores_later_samples() -> None:
    sc = load_scenario(shipped_scenario_path("demo"), overrides=["obstacles=[]"])
    traj = ideal_trajectory(sc.mission(), rate_hz=100.0)
    t_done = float(traj.t[-1])
    # append 10 s of drifting after completion: must not count
    extra_t = t_done + np.arange(1, 1001) * 0.01
    extra_pos = np.column_stack((np.full(1000, 20.0), np.linspace(0, 5, 1000), np.full(1000, 2.0)))
    traj2 = Trajectory(
        np.concatenate((traj.t, extra_t)),
        np.vstack((traj.pos, extra_pos)),
        np.vstack((traj.euler, np.zeros((1000, 3)))),
        np.concatenate((traj.spraying, np.ones(1000, bool))),
        np.concatenate((traj.leg, np.full(1000, -1))),
    )
    a = scenario_metrics(traj2, sc, end_time_s=t_done)
    b = scenario_metrics(traj, sc)
    assert a == b
    c = scenario_metrics(traj2, sc)
    assert c["actual_length_m"] > b["actual_length_m"] + 4.0


def test_compute_metrics_with_explicit_geometry() -> None:
    sc = load_scenario(shipped_scenario_path("demo"))
    traj = ideal_trajectory(sc.mission(), rate_hz=100.0)
    out = compute_metrics(
        traj, sc.mission(), [(shapely.box(5, 5, 6, 6), 6.0)], arm_length_m=0.5, safe_distance_m=1.0, states=None
    )
    assert out["min_clearance_m"] == pytest.approx(5.0)
    assert out["collisions"] == 0
