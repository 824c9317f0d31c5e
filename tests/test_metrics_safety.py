"""Safety metrics: arm-tip collisions, clearance against shapely, d_s shortfall, avoidance events."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from sprayavoid.metrics.safety import (
    arm_tips,
    avoidance_events,
    clearance,
    contact,
    footprint_distance,
    rotation_matrices,
    safety_metrics,
)

ARM = 0.5
BOX = (shapely.box(-0.5, -0.5, 0.5, 0.5), 6.0)  # 1 x 1 x 6 m box at the origin
POLE = (Point(0.0, 0.0).buffer(0.1, quad_segs=32), 6.0)


def one(pos, euler=(0.0, 0.0, 0.0)):
    return np.array([pos], float), np.array([euler], float)


def test_rotation_matrix_conventions() -> None:
    R = rotation_matrices(np.array([[0.0, 0.0, math.pi / 2]]))[0]
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0])  # yaw 90°: body x points north
    R = rotation_matrices(np.array([[0.3, -0.2, 1.1]]))[0]
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    R = rotation_matrices(np.array([[math.radians(30), 0.0, 0.0]]))[0]
    assert (R @ [0, 1, 0])[2] > 0  # positive roll lifts the left (+y) side: right wing down


def test_arm_tips_level() -> None:
    tips = arm_tips(np.array([[1.0, 2.0, 3.0]]), np.zeros((1, 3)), 0.5)[0]
    s = 0.5 * math.sqrt(0.5)
    assert np.allclose(tips, [[1 + s, 2 + s, 3], [1 - s, 2 + s, 3], [1 - s, 2 - s, 3], [1 + s, 2 - s, 3]])


def test_arm_tip_inside_box_is_a_collision() -> None:
    # centre 0.8 m west of the box centre: front tips at x = -0.8 + 0.354 = -0.446 > -0.5
    pos, eul = one((-0.8, 0.0, 3.0))
    assert contact(pos, eul, [BOX], ARM)[0, 0]
    # 0.9 m away the tips (x = -0.546) stay outside
    pos, eul = one((-0.9, 0.0, 3.0))
    assert not contact(pos, eul, [BOX], ARM)[0, 0]
    # ... unless the vehicle yaws 45°: an arm then points straight at the box (tip x = -0.4)
    pos, eul = one((-0.9, 0.0, 3.0), (0.0, 0.0, math.radians(45)))
    assert contact(pos, eul, [BOX], ARM)[0, 0]


def test_tilt_brings_a_tip_into_a_low_obstacle() -> None:
    low = (shapely.box(-0.5, -0.5, 0.5, 0.5), 3.0)
    # hovering 0.2 m above the top, centred over the box edge
    pos = np.array([[-0.6, 0.0, 3.2]])
    assert not contact(pos, np.zeros((1, 3)), [low], ARM)[0, 0]
    # pitch nose-down 40°: the front tips drop by 0.354 sin 40° = 0.23 m below the top, and
    # their x moves in to -0.6 + 0.354 cos 40° = -0.33 (inside the footprint)
    eul = np.array([[0.0, math.radians(40), 0.0]])
    assert contact(pos, eul, [low], ARM)[0, 0]


def test_thin_pole_between_the_arms_is_a_collision() -> None:
    pos, eul = one((0.0, 0.0, 3.0))  # centre on the pole, all four tips outside it
    tips = arm_tips(pos, eul, ARM)[0]
    assert not np.any(shapely.intersects_xy(POLE[0], tips[:, 0], tips[:, 1]))
    assert contact(pos, eul, [POLE], ARM)[0, 0]


def test_above_the_obstacle_is_no_collision() -> None:
    pos, eul = one((0.0, 0.0, 6.5))
    assert not contact(pos, eul, [BOX], ARM)[0, 0]


def test_collision_episodes_counted() -> None:
    # fly along x through the box twice (out and back), at y = 0
    x = np.concatenate((np.linspace(-5, 5, 1001), np.linspace(5, -5, 1001)))
    t = np.arange(len(x)) * 0.01
    pos = np.column_stack((x, np.zeros_like(x), np.full_like(x, 3.0)))
    r = safety_metrics(t, pos, np.zeros_like(pos), [BOX, POLE], arm_length_m=ARM, safe_distance_m=1.0)
    assert r.collisions == 2  # out and back; box and pole overlap → one contact per pass
    # first contact when the front arm tips (0.354 m ahead at yaw 0) reach the face x = -0.5
    assert r.collided and r.first_collision_t_s == pytest.approx(t[np.argmax(x >= -0.5 - ARM * math.sqrt(0.5))], abs=0.011)
    assert r.collision_obstacles == (0, 1)
    assert r.min_clearance_m == 0.0
    assert r.safe_distance_shortfall_m == 1.0


def test_clearance_and_shortfall_passing_a_pole() -> None:
    # straight pass at y = 0.8 past a 0.2 m pole: closest centre distance 0.7 m
    x = np.linspace(-5, 5, 2001)
    pos = np.column_stack((x, np.full_like(x, 0.8), np.full_like(x, 3.0)))
    t = np.arange(len(x)) * 0.005
    r = safety_metrics(t, pos, np.zeros_like(pos), [POLE], arm_length_m=ARM, safe_distance_m=1.0)
    assert r.collisions == 0 and r.first_collision_t_s is None
    assert r.min_clearance_m == pytest.approx(0.7, abs=1e-6)
    assert r.min_clearance_t_s == pytest.approx(t[1000], abs=1e-9)
    assert r.safe_distance_shortfall_m == pytest.approx(0.3, abs=1e-6)
    # time inside d_s: |x| < sqrt(1.1² - 0.8²), flown at 1 m/s (10 m in 10 s)
    assert r.safe_distance_violation_s == pytest.approx(2 * math.sqrt(1.1**2 - 0.8**2), abs=0.01)
    # with d_s = 0.5 m there is no shortfall
    r = safety_metrics(t, pos, np.zeros_like(pos), [POLE], arm_length_m=ARM, safe_distance_m=0.5)
    assert r.safe_distance_shortfall_m == 0.0 and r.safe_distance_violation_s == 0.0


def test_clearance_over_the_top_is_3d() -> None:
    pos = np.array([[0.0, 0.0, 7.0], [2.5, 0.0, 6.0], [2.5, 0.0, 10.0]])
    d = clearance(pos, [BOX])
    assert np.allclose(d, [1.0, 2.0, math.hypot(2.0, 4.0)])


def test_no_obstacles() -> None:
    pos = np.zeros((3, 3))
    r = safety_metrics(np.arange(3.0), pos, pos, [], arm_length_m=ARM, safe_distance_m=1.0)
    assert r.min_clearance_m == math.inf and r.collisions == 0 and r.safe_distance_shortfall_m == 0.0


polygons = st.sampled_from(
    [
        shapely.box(-0.5, -0.5, 0.5, 0.5),
        Point(1.0, -2.0).buffer(0.375, quad_segs=32),
        Polygon([(3, 3), (5, 3.5), (4, 5)]),
        shapely.affinity.rotate(shapely.box(14.5, -9.2, 15.5, -8.8), -45, origin=(15, -9)),
    ]
)


@settings(max_examples=60, deadline=None)
@given(
    poly=polygons,
    pts=st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(0, 8)), min_size=1, max_size=40),
)
def test_clearance_agrees_with_shapely(poly: Polygon, pts: list) -> None:
    p = np.array(pts, float)
    h = 6.0
    dh = shapely.distance(poly, shapely.points(p[:, :2]))
    expected = np.hypot(dh, np.maximum(0.0, p[:, 2] - h))
    assert np.allclose(footprint_distance(poly, p[:, :2]), dh, atol=1e-9)
    assert np.allclose(clearance(p, [(poly, h)]), expected, atol=1e-9)
    r = safety_metrics(np.arange(len(p), dtype=float), p, np.zeros_like(p), [(poly, h)], arm_length_m=ARM, safe_distance_m=1.0)
    assert r.min_clearance_m == pytest.approx(float(expected.min()), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-2, 2),
    y=st.floats(-2, 2),
    yaw=st.floats(-math.pi, math.pi),
    roll=st.floats(-0.5, 0.5),
    pitch=st.floats(-0.5, 0.5),
)
def test_tip_inside_always_detected(x: float, y: float, yaw: float, roll: float, pitch: float) -> None:
    pos, eul = one((x, y, 3.0), (roll, pitch, yaw))
    tips = arm_tips(pos, eul, ARM)[0]
    tip_in = np.any(shapely.intersects_xy(BOX[0], tips[:, 0], tips[:, 1]) & (tips[:, 2] <= 6.0))
    centre_in = shapely.intersects_xy(BOX[0], x, y)
    hit = contact(pos, eul, [BOX], ARM)[0, 0]
    if tip_in or centre_in:
        assert hit
    if hit:  # some arm point must be within the footprint
        seg = shapely.linestrings(np.stack([np.repeat(pos[0, :2][None], 4, 0), tips[:, :2]], axis=1))
        assert np.any(shapely.intersects(BOX[0], seg))


# --- avoidance events ---------------------------------------------------------------------
def test_segment1_sequence_is_one_right_avoidance() -> None:
    log = ["q0"] * 5 + ["q1"] * 3 + ["q3"] * 4 + ["q5"] * 2 + ["q6"] * 6 + ["q8"] * 2 + ["q9"] * 4 + ["q0"] * 5
    assert avoidance_events(log) == (1, ["right"])


def test_two_avoidances_with_sides() -> None:
    log = ["q0", "q1", "q2", "q4", "q5", "q7", "q8", "q10", "q0", "q0", "q1", "q3", "q5", "q6", "q8", "q9", "q0"]
    assert avoidance_events(log) == (2, ["left", "right"])


@given(st.lists(st.sampled_from([f"q{i}" for i in range(11)]), max_size=60), st.booleans())
def test_a_log_array_counts_as_its_list(states, numbers) -> None:
    """The tick log's state column (an array: only its changes are visited) counts as the list."""
    seq = [int(q[1:]) for q in states] if numbers else states
    assert avoidance_events(np.array(seq)) == avoidance_events(list(seq))


def test_redecision_inside_one_avoidance_counts_once() -> None:
    # the safety layer stops in q6 and re-enters q2, choosing the other side: still one avoidance
    log = ["q0", "q1", "q3", "q5", "q6", "q2", "q4", "q5", "q7", "q8", "q10", "q0"]
    assert avoidance_events(log) == (1, ["right"])


def test_slowdown_without_sidestep_is_not_an_avoidance() -> None:
    assert avoidance_events(["q0", "q1", "q1", "q0"]) == (0, [])


def test_unfinished_avoidance_still_counts() -> None:
    assert avoidance_events(["q0", "q1", "q4", "q5"]) == (1, ["left"])


def test_state_formats() -> None:
    assert avoidance_events([0, 1, 3, 5, 6, 8, 9, 0]) == (1, ["right"])
    assert avoidance_events(np.array([0, 4, 0, 3, 0])) == (2, ["left", "right"])
    assert avoidance_events(["q0_follow", "q4_fly_left", "q0"]) == (1, ["left"])
    with pytest.raises(ValueError, match="unrecognised"):
        avoidance_events(["hover"])
