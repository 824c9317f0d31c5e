"""The paper's values as data (docs/method.md §10) and the shipped paper scenarios against them."""

from __future__ import annotations

import math

import pytest

from sprayavoid.experiments import paper
from sprayavoid.mission.scenario import load_scenario, shipped_scenario_path
from sprayavoid.world.specs import BoxSpec, CylinderSpec

SEG3_OBSTACLES = [  # docs/method.md §10 / Table 5: type, centre, size, yaw
    ("cylinder", (0.0, -3.0), 0.2, None),
    ("box", (10.0, -3.0), (2.0, 2.0), 0.0),
    ("cylinder", (-10.0, -9.0), 0.75, None),
    ("box", (15.0, -9.0), (1.0, 0.4), -45.0),
]


# --- the paper's numbers -------------------------------------------------------------------
def test_table4_is_realigned_as_the_text_says():
    # largest y move 128.6 cm; the largest z fall happens at 25 %
    assert max(r.y_max_move_cm for r in paper.TABLE4.values()) == 128.6
    assert max(paper.TABLE4, key=lambda lv: paper.TABLE4[lv].z_max_fall_cm) == 0.25
    assert tuple(paper.TABLE4) == paper.SEGMENT1_LEVELS
    assert paper.TABLE4[1.00].roll_pos_deg is None and paper.TABLE4[1.00].roll_neg_deg is None
    assert [r.time_s for r in paper.TABLE4.values()] == [25.8, 25.5, 27.9, 36.5, 39.1, 43.3]


def test_fig10_timeline_is_ordered():
    tl = paper.FIG10_TIMELINE_S
    keys = ["forward", "slow_down", "sidestep", "pass", "return", "on_line", "total"]
    assert [tl[k] for k in keys] == sorted(tl[k] for k in keys)
    assert (tl["slow_down"], tl["sidestep"], tl["pass"], tl["return"], tl["on_line"]) == (9.4, 11.4, 12.9, 15.4, 16.6)


def test_table6_lengths_are_ideal_plus_increase():
    for (gap, _), row in paper.TABLE6.items():
        assert row.length_m - row.increase_m == pytest.approx(paper.SEGMENT3_GAPS[gap].ideal_length_m, abs=0.015)


def test_table6_has_fifteen_missions_and_eq30_areas():
    assert len(paper.TABLE6) == 15
    for gap, ms in paper.SEGMENT3_GAPS.items():
        assert ms.ideal_area_m2 == pytest.approx((40.0 + gap) * (12.0 + gap))  # Y_M = 12 m (docs/method.md §9 erratum)
    assert paper.TABLE6[(3.0, 0.50)].coverage_pct == 98.30
    assert paper.table6_mean_increase_m(4.0) == pytest.approx((2.13 + 2.67 + 2.84 + 3.12 + 2.13) / 5)


def test_segment4_values():
    assert paper.SEGMENT4_COVERAGE_PCT == {0.10: 95.41, 0.50: 94.87, 1.00: 95.35}
    assert paper.SEGMENT4_SAFE_DISTANCE_M == 2.0


# --- shipped scenarios against docs/method.md §10 ---------------------------------------------------
def _load(name: str, liquid: float | None = None):
    return load_scenario(shipped_scenario_path(name), liquid=liquid)


def test_segment1_scenario():
    sc = _load("paper/segment1")
    m = sc.mission()
    assert m.waypoints.tolist() == [[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]]
    assert m.speed_mps == 3.5 and m.takeoff_hold_s == 5.0
    (ob,) = sc.obstacles
    assert isinstance(ob, CylinderSpec) and ob.center_m == (0.0, 0.0) and ob.diameter_m == 0.2 and ob.height_m == 6.0
    assert sc.safe_distance_m == 1.0


@pytest.mark.parametrize(("side", "line_y"), [("left", -0.4), ("centre", 0.0), ("right", 0.4)])
def test_segment2_scenarios(side, line_y):
    sc = _load(f"paper/segment2_{side}")
    m = sc.mission()
    assert m.waypoints.tolist() == [[-20.0, line_y, 0.0], [-20.0, line_y, 3.0], [20.0, line_y, 3.0]]
    assert m.speed_mps == 3.5 and sc.liquid_level == paper.SEGMENT2_LEVEL and sc.safe_distance_m == 1.0
    (ob,) = sc.obstacles
    assert isinstance(ob, BoxSpec)
    assert (ob.center_m, ob.length_m, ob.width_m, ob.height_m, ob.yaw_deg) == ((0.0, 0.0), 1.0, 0.4, 6.0, -45.0)


def _check_seg3_obstacles(sc):
    assert len(sc.obstacles) == 4
    for ob, (kind, centre, size, yaw) in zip(sc.obstacles, SEG3_OBSTACLES, strict=True):
        assert ob.type == kind and ob.center_m == centre and ob.height_m == 6.0
        if kind == "cylinder":
            assert ob.diameter_m == size
        else:
            assert (ob.length_m, ob.width_m, ob.yaw_deg) == (*size, yaw)


@pytest.mark.parametrize("gap", [4.0, 3.0, 2.0])
def test_segment3_scenarios(gap):
    sc = _load(f"paper/segment3_gap{gap:g}")
    m = sc.mission()
    ms = paper.SEGMENT3_GAPS[gap]
    assert m.speed_mps == ms.speed_mps and m.path_gap_m == gap
    assert m.n_waypoints == ms.n_waypoints and m.ideal_length_m == pytest.approx(ms.ideal_length_m)
    wp = m.waypoints
    assert wp[0].tolist() == [-20.0, 0.0, 0.0] and wp[1].tolist() == [-20.0, 0.0, 3.0]
    assert set(wp[1:, 2]) == {3.0}
    assert wp[:, 0].min() == -20.0 and wp[:, 0].max() == 20.0 and wp[:, 1].min() == -12.0 and wp[:, 1].max() == 0.0
    assert sc.safe_distance_m == 1.0
    _check_seg3_obstacles(sc)


def test_segment4_scenario():
    sc = _load("paper/segment4")
    ref = _load("paper/segment3_gap3")
    assert sc.safe_distance_m == paper.SEGMENT4_SAFE_DISTANCE_M
    assert sc.avoidance.safe_distance_multiplier == 4.0
    assert sc.mission().speed_mps == 3.5 and sc.mission().path_gap_m == 3.0
    assert sc.mission().waypoints.tolist() == ref.mission().waypoints.tolist()
    _check_seg3_obstacles(sc)
    # d_DR stays below d_DRmax = d_s − l_DA cos α
    assert sc.avoidance.drift_m < sc.safe_distance_m - sc.vehicle.frame.arm_length_m * math.cos(math.pi / 4)


def test_experiment_specs_use_the_paper_levels_and_scenarios():
    from sprayavoid.experiments import segment1, segment3, segment4
    from sprayavoid.experiments.patch_columns import PATCH_OVERRIDES, SUFFIX

    def paper_runs(specs):
        return [s for s in specs if not s.params.get("patch")]

    assert [s.liquid_level for s in segment1.specs()] == list(paper.SEGMENT1_LEVELS)
    assert {(s.params["path_gap_m"], s.liquid_level) for s in paper_runs(segment3.specs())} == set(paper.TABLE6)
    assert [s.liquid_level for s in paper_runs(segment4.specs())] == list(paper.SEGMENT4_LEVELS)
    for s in segment1.specs() + paper_runs(segment3.specs()) + paper_runs(segment4.specs()):
        assert s.scenario_path().is_file() and not s.overrides
    # each spray mission has one patch twin: the same run with the patch route and the real sprayer
    for mod in (segment3, segment4):
        runs, twins = paper_runs(mod.specs()), [s for s in mod.specs() if s.params.get("patch")]
        assert [t.run_id for t in twins] == [s.run_id + SUFFIX for s in runs]
        assert all(t.overrides == PATCH_OVERRIDES and t.scenario == s.scenario and t.liquid_level == s.liquid_level
                   for s, t in zip(runs, twins, strict=True))
