"""Mission structure: takeoff, legs, ideal length, along/cross-track geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.mission import Mission

SEG1 = [(-20.0, 0.0, 0.0), (-20.0, 0.0, 3.0), (20.0, 0.0, 3.0)]


def test_segment1_structure() -> None:
    m = Mission(SEG1, speed_mps=3.5, path_gap_m=3.0)
    assert m.takeoff_hold_s == 5.0  # docs/method.md §8 default
    assert m.altitude_m == 3.0
    assert m.ideal_length_m == 43.0  # 3 m climb + 40 m leg
    assert m.legs_length_m == 40.0
    assert [leg.index for leg in m.legs] == [1]
    leg = m.leg(1)
    assert leg.start == (-20.0, 0.0, 3.0) and leg.end == (20.0, 0.0, 3.0)
    assert leg.heading_rad == 0.0
    assert np.array_equal(m.spray_path_xy, [[-20.0, 0.0], [20.0, 0.0]])


def test_waypoints_are_read_only_copy() -> None:
    wp = np.array(SEG1)
    m = Mission(wp, 3.5, 3.0)
    wp[2, 0] = 99.0
    assert m.waypoints[2, 0] == 20.0
    with pytest.raises(ValueError):
        m.waypoints[0, 0] = 1.0


def test_leg_indices_match_waypoint_numbers() -> None:
    wp = [(0, 0, 0), (0, 0, 3), (10, 0, 3), (10, -4, 3), (0, -4, 3)]
    m = Mission(wp, 2.0, 4.0)
    assert [leg.index for leg in m.legs] == [1, 2, 3]
    assert m.leg(2).start == (10.0, 0.0, 3.0) and m.leg(2).end == (10.0, -4.0, 3.0)
    assert m.leg(2).heading_rad == pytest.approx(-math.pi / 2)
    with pytest.raises(IndexError):
        m.leg(0)
    with pytest.raises(IndexError):
        m.leg(4)


def test_cross_and_along_track() -> None:
    m = Mission([(0, 0, 0), (0, 0, 3), (10, 0, 3), (10, -4, 3)], 2.0, 4.0)
    leg1, leg2 = m.legs
    pts = np.array([[5.0, 0.5], [5.0, -0.25]])
    assert np.allclose(leg1.cross_track(pts), [0.5, -0.25])  # positive left of +x
    assert np.allclose(leg1.along_track(pts), [5.0, 5.0])
    # leg 2 flies -y: its left is +x
    assert np.allclose(leg2.cross_track(np.array([[10.3, -2.0]])), [0.3])
    assert np.allclose(leg2.along_track(np.array([[10.3, -2.0]])), [2.0])


def test_reference_z_interpolates_along_leg() -> None:
    m = Mission([(0, 0, 0), (0, 0, 2), (10, 0, 4)], 2.0, 3.0)
    leg = m.leg(1)
    assert np.allclose(leg.reference_z(np.array([[0, 0], [5, 1], [10, 0], [12, 0], [-3, 0]])), [2, 3, 4, 4, 2])


def test_takeoff_only_mission_has_no_legs() -> None:
    m = Mission([(0, 0, 0), (0, 0, 3)], 2.0, 3.0)
    assert m.legs == ()
    assert m.ideal_length_m == 3.0


@pytest.mark.parametrize(
    ("wp", "msg"),
    [
        ([(0, 0, 0)], "at least 2"),
        ([(0, 0, 0), (1, 0, 3), (5, 0, 3)], "directly above"),
        ([(0, 0, 3), (0, 0, 3), (5, 0, 3)], "above waypoint 0"),
        ([(0, 0, 0), (0, 0, 3), (0, 0, 5)], "no horizontal extent"),
        ([(0, 0, 0), (0, 0, math.nan)], "finite"),
        ([(0, 0), (0, 0)], r"\(N, 3\)"),
    ],
)
def test_malformed_missions(wp: list, msg: str) -> None:
    with pytest.raises(ValueError, match=msg):
        Mission(wp, 2.0, 3.0)


@pytest.mark.parametrize(("speed", "gap", "hold"), [(0.0, 3.0, 5.0), (2.0, 0.0, 5.0), (2.0, -1.0, 5.0), (2.0, 3.0, -1.0)])
def test_bad_scalars(speed: float, gap: float, hold: float) -> None:
    with pytest.raises(ValueError):
        Mission(SEG1, speed, gap, hold)


@pytest.mark.parametrize("module", ["waypoints", "boustrophedon", "scenario"])
def test_docstring_examples_run(module: str) -> None:
    import doctest
    import importlib

    mod = importlib.import_module(f"sprayavoid.mission.{module}")
    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
