"""Flight metrics on synthetic trajectories with hand-computed answers (docs/method.md §9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.metrics.flight import flight_metrics, path_length, sample_weights
from sprayavoid.metrics.trajectory import Trajectory, ideal_trajectory
from sprayavoid.mission import Mission, boustrophedon_mission, rectangle

# takeoff (0,0,0) → (0,0,3), leg 1 (0,0,3) → (10,0,3), leg 2 (10,0,3) → (10,-5,3)
MISSION = Mission([(0, 0, 0), (0, 0, 3), (10, 0, 3), (10, -5, 3)], speed_mps=1.0, path_gap_m=2.0)


def synthetic() -> Trajectory:
    rows = []  # t, x, y, z, roll, spraying, leg
    for k in range(4):  # climb, 1 m/s, leg 0, sprayer off
        rows.append((float(k), 0.0, 0.0, float(k), 0.0, False, 0))
    for i in range(11):  # leg 1 along x at 1 m/s, t = 4 … 14
        x = float(i)
        y = 0.3 if i == 5 else 0.0  # one sample 30 cm left
        z = 2.8 if i == 5 else 3.0  # and 20 cm low
        roll = 0.1 if i == 5 else (-0.05 if i == 7 else 0.0)
        rows.append((4.0 + i, x, y, z, roll, True, 1))
    for j in (1, 2, 3):  # leg 2 along -y, one sample 40 cm off the leg line (to the left: +x)
        rows.append((14.0 + j, 10.4 if j == 2 else 10.0, -float(j), 3.0, 0.0, True, 2))
    a = np.array(rows, dtype=float)
    return Trajectory.from_columns(
        a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], np.zeros(len(a)), np.zeros(len(a)), a[:, 5].astype(bool), a[:, 6].astype(int)
    )


def test_hand_computed_metrics() -> None:
    fm = flight_metrics(synthetic(), MISSION)
    assert fm.mission_time_s == 17.0
    bump = math.sqrt(1.0 + 0.3**2 + 0.2**2)  # (4,0,3) → (5,0.3,2.8) → (6,0,3)
    leg2 = 2 * math.sqrt(0.4**2 + 1.0)  # (10,-1) → (10.4,-2) → (10,-3)
    expected_length = 3.0 + 8.0 + 2 * bump + 1.0 + leg2
    assert fm.actual_length_m == pytest.approx(expected_length, abs=1e-12)
    assert fm.ideal_length_m == 18.0
    assert fm.increased_length_m == pytest.approx(expected_length - 18.0, abs=1e-12)
    # z fall: 0.2 m at one spraying sample; spraying samples t = 4 … 17 (uniform 1 s) weigh
    # 0.5 at both ends and 1 inside → total 13 s; the fall sample weighs 1 s → 0.2/13 m
    assert fm.avg_z_fall_cm == pytest.approx(100.0 * 0.2 / 13.0, abs=1e-9)
    assert fm.max_z_fall_cm == pytest.approx(20.0, abs=1e-9)
    # cross-track: 30 cm on leg 1; 40 cm on leg 2, measured from leg 2's own line (x = 10)
    assert fm.y_max_move_cm == pytest.approx(40.0, abs=1e-9)
    assert fm.roll_max_pos_deg == pytest.approx(math.degrees(0.1))
    assert fm.roll_max_neg_deg == pytest.approx(math.degrees(0.05))


def test_end_time_cuts_the_trajectory() -> None:
    fm = flight_metrics(synthetic(), MISSION, end_time_s=10.0)
    assert fm.mission_time_s == 10.0
    bump = math.sqrt(1.0 + 0.3**2 + 0.2**2)
    assert fm.actual_length_m == pytest.approx(3.0 + 4.0 + 2 * bump, abs=1e-12)  # up to x = 6
    assert fm.y_max_move_cm == pytest.approx(30.0)


def test_z_above_reference_is_not_a_fall() -> None:
    tr = synthetic()
    pos = np.array(tr.pos)
    pos[4:15, 2] = 3.5  # flying high everywhere on leg 1
    tr2 = Trajectory(tr.t, pos, tr.euler, tr.spraying, tr.leg)
    fm = flight_metrics(tr2, MISSION)
    assert fm.avg_z_fall_cm == 0.0 and fm.max_z_fall_cm == 0.0


def test_falls_while_not_spraying_do_not_count() -> None:
    tr = synthetic()
    spraying = np.array(tr.spraying)
    spraying[9] = False  # the 20 cm low sample (t = 9)
    fm = flight_metrics(Trajectory(tr.t, tr.pos, tr.euler, spraying, tr.leg), MISSION)
    assert fm.max_z_fall_cm == 0.0


def test_time_weighting_with_uneven_samples() -> None:
    # constant 10 cm fall on the first half (dense samples) and 0 on the second half (sparse):
    # the time-weighted mean is 5 cm whatever the sampling density
    t = np.concatenate((np.linspace(0, 5, 501), np.linspace(5.5, 10, 10)))
    x = t.copy()
    z = np.where(t <= 5.0, 2.9, 3.0)
    m = Mission([(0, 0, 0), (0, 0, 3), (10, 0, 3)], 1.0, 2.0)
    tr = Trajectory.from_columns(t, x, 0 * t, z, 0 * t, 0 * t, 0 * t, np.ones_like(t, bool), np.ones_like(t, int))
    fm = flight_metrics(tr, m)
    assert fm.avg_z_fall_cm == pytest.approx(100.0 * 0.1 * 5.25 / 10.0, rel=1e-9)  # ramp between samples: half of 0.5 s
    assert np.sum(sample_weights(t)) == pytest.approx(10.0)


@pytest.mark.parametrize("gap", [4.0, 3.0, 2.0])
def test_ideal_flight_has_no_errors(gap: float) -> None:
    m = boustrophedon_mission(rectangle(-20, 20, -12, 0), gap, 3.5, altitude_m=3.0)
    tr = ideal_trajectory(m, rate_hz=100.0)
    fm = flight_metrics(tr, m)
    assert fm.increased_length_m == pytest.approx(0.0, abs=1e-9)
    assert fm.actual_length_m == pytest.approx({4.0: 175.0, 3.0: 215.0, 2.0: 295.0}[gap], abs=1e-9)
    assert fm.avg_z_fall_cm == 0.0 and fm.max_z_fall_cm == 0.0 and fm.y_max_move_cm < 1e-9
    assert fm.mission_time_s == pytest.approx(3.0 + 5.0 + m.legs_length_m / 3.5, abs=1e-9)


def test_path_length() -> None:
    assert path_length(np.array([[0, 0, 0], [3, 4, 0], [3, 4, 12]])) == 17.0
    assert path_length(np.zeros((1, 3))) == 0.0


def test_trajectory_validation() -> None:
    with pytest.raises(ValueError, match="non-decreasing"):
        Trajectory(np.array([0.0, -1.0]), np.zeros((2, 3)), np.zeros((2, 3)), np.ones(2, bool), np.ones(2, int))
    with pytest.raises(ValueError, match=r"\(2, 3\)"):
        Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)), np.zeros((2, 3)), np.ones(2, bool), np.ones(2, int))
    with pytest.raises(ValueError, match="integer"):
        Trajectory(np.array([0.0, 1.0]), np.zeros((2, 3)), np.zeros((2, 3)), np.ones(2, bool), np.array([0.5, 1.0]))
