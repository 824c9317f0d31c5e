"""The collision shield (control/shield.py): the limited request's predicted path keeps clear,
only the component toward an obstacle is removed, and a hover when nothing is safe."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.control.shield import (
    SH_HOVER,
    SH_NONE,
    SH_SLIDE,
    predicted_path,
    shield_velocity,
    stop_distance,
    stop_enters,
)

T_R, A = 0.5, 3.0  # lag s, braking m/s²


def disc(x, y, R):
    return np.array([[x, y, R]], dtype=float)


def test_stop_distance_is_lag_plus_braking():
    assert stop_distance(2.0, 0.5, 4.0) == pytest.approx(2.0 * 0.5 + 4.0 / 8.0)


def test_no_obstacle_leaves_the_request_alone():
    vx, vy, kind, row = shield_velocity(0.0, 0.0, 3.0, 0.5, 3.0, 0.5, np.zeros((0, 3)), T_R, A)
    assert (vx, vy, kind, row) == (3.0, 0.5, SH_NONE, -1)


def test_far_obstacle_leaves_the_request_alone():
    vx, vy, kind, _ = shield_velocity(0.0, 0.0, 3.0, 0.0, 3.0, 0.0, disc(30.0, 0.0, 1.0), T_R, A)
    assert (vx, vy, kind) == (3.0, 0.0, SH_NONE)


def test_head_on_obstacle_within_the_stop_is_slowed_not_steered():
    # 3 m/s toward a disc whose edge is 2 m ahead: the stop needs 1.5 + 1.5 = 3 m
    vx, vy, kind, row = shield_velocity(0.0, 0.0, 3.0, 0.0, 3.0, 0.0, disc(3.0, 0.0, 1.0), T_R, A)
    assert kind != SH_NONE and row == 0
    assert vx < 3.0 and abs(vy) < 1e-9  # head on: no sideways component is invented


def test_tangent_pass_outside_the_disc_is_untouched():
    # flying along y = 1.5 past a disc of R = 1.2 at the origin
    vx, vy, kind, _ = shield_velocity(-3.0, 1.5, 1.0, 0.0, 1.0, 0.0, disc(0.0, 0.0, 1.2), T_R, A)
    assert (vx, vy, kind) == (1.0, 0.0, SH_NONE)


def test_slide_keeps_the_component_along_the_obstacle():
    # request diagonally toward a disc just ahead-left: the approach is cut, the pass goes on
    p = (0.0, 0.0)
    assert stop_enters(*p, 1.0, 1.0, 1.0, 1.0, 0.0, 1.4, 1.0, T_R, A)  # unlimited, it would enter
    vx, vy, kind, row = shield_velocity(*p, 1.0, 1.0, 1.0, 1.0, disc(0.0, 1.4, 1.0), T_R, A)
    assert kind == SH_SLIDE and row == 0
    assert vx == pytest.approx(1.0)  # the component along the obstacle (x) is kept
    assert vy < 1.0
    assert not stop_enters(*p, 1.0, 1.0, vx, vy, 0.0, 1.4, 1.0, T_R, A)


def test_inside_the_disc_it_may_slide_out_but_never_in():
    # already 0.6 m from the centre of a disc of R = 1: moving toward it is removed
    vx, vy, kind, _ = shield_velocity(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, disc(0.0, 0.6, 1.0), T_R, A)
    assert kind == SH_SLIDE and vy < 0.1  # what is left moves it less than a millimetre closer
    end = predicted_path(0.0, 0.0, 0.0, 0.0, vx, vy, T_R, A)[4]
    assert 0.6 - math.hypot(end[0], end[1] - 0.6) < 1e-3
    # moving away is left alone
    vx, vy, kind, _ = shield_velocity(0.0, 0.0, 0.0, -1.0, 0.0, -1.0, disc(0.0, 0.6, 1.0), T_R, A)
    assert kind == SH_NONE and vy == -1.0


def test_boxed_in_it_hovers():
    # discs all around, the vehicle moving fast: no request keeps clear
    ring = np.array([[1.6 * math.cos(a), 1.6 * math.sin(a), 1.0] for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)])
    vx, vy, kind, _ = shield_velocity(0.0, 0.0, 2.0, 0.0, 2.0, 0.0, ring, T_R, A)
    assert kind == SH_HOVER and (vx, vy) == (0.0, 0.0)  # outside every disc: a plain hover


def test_hover_inside_a_disc_retreats_slowly():
    # inside one disc, boxed in by others: the hover pushes away from the one it is inside
    obs = np.array([[0.0, 0.8, 1.0], [2.0, 0.0, 1.0], [-2.0, 0.0, 1.0], [0.0, -2.2, 1.0]])
    vx, vy, kind, _ = shield_velocity(0.0, 0.0, 2.0, 2.0, 2.0, 2.0, obs, T_R, A)
    assert kind == SH_HOVER
    assert vy < 0.0 and abs(vx) < 1e-9 and math.hypot(vx, vy) <= 0.15 + 1e-12


def test_the_retreat_never_moves_toward_another_disc():
    """Deep inside a (phantom) disc behind, a second disc just ahead-right: the retreat from the
    first must not push toward the second — its component toward it is removed."""
    from sprayavoid.control.shield import retreat_velocity

    obs = np.array([[-0.3, 0.3, 1.0], [0.6, -1.0, 1.0]])  # inside both: 0.42 and 1.17 from their centres
    vx, vy = retreat_velocity(0.0, 0.0, obs)
    to_second = np.array([0.6, -1.0]) / math.hypot(0.6, -1.0)
    assert vx * to_second[0] + vy * to_second[1] <= 1e-12
    assert math.hypot(vx, vy) <= 0.15 + 1e-12
    # boxed in on opposite sides: no direction is left, the retreat stops
    both = np.array([[-0.5, 0.0, 1.0], [0.5, 0.0, 1.0], [0.0, 0.6, 1.0], [0.0, -0.6, 1.0]])
    assert retreat_velocity(0.05, 0.02, both) == (0.0, 0.0)


def test_predicted_path_ends_at_the_stop():
    pts = predicted_path(0.0, 0.0, 2.0, 0.0, 2.0, 0.0, T_R, A)
    # lag at 2 m/s, no change, then the stop from 2 m/s
    assert pts[1] == pytest.approx((1.0, 0.0))
    assert pts[4] == pytest.approx((1.0 + 4.0 / (2 * A), 0.0))


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3),
    st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(0.3, 1.5)), min_size=1, max_size=5),
)
def test_a_limited_request_keeps_every_path_clear(vx, vy, cvx, cvy, discs):
    """Property: unless the shield hovers (no safe motion) or the vehicle is already late, the
    limited request's predicted path enters no disc."""
    obs = np.array(discs, dtype=float)
    d = np.hypot(obs[:, 0], obs[:, 1]) - obs[:, 2]
    if (d < 0.05).any():
        return  # starting inside or on a disc: covered by the inside test
    ox, oy, kind, _ = shield_velocity(0.0, 0.0, vx, vy, cvx, cvy, obs, T_R, A)
    assert math.isfinite(ox) and math.isfinite(oy)
    if kind == SH_HOVER:
        assert math.hypot(ox, oy) <= 0.15 + 1e-12  # at most the slow retreat
        return
    late = any(stop_enters(0.0, 0.0, cvx, cvy, 0.0, 0.0, x, y, R, T_R, A) for x, y, R in discs)
    if late:
        return  # the current motion alone already reaches a disc: best effort, not a guarantee
    for x, y, R in discs:
        assert not stop_enters(0.0, 0.0, cvx, cvy, ox, oy, x, y, R, T_R, A)
    # the shield never speeds the vehicle up
    assert math.hypot(ox, oy) <= max(math.hypot(vx, vy), math.hypot(cvx, cvy), 0.5) + 1e-9


def _enters_by_path(px, py, cvx, cvy, vx, vy, cx, cy, R, t_r, a):
    """Reference of stop_enters over predicted_path's corner points (plain Python)."""
    d2 = (cx - px) ** 2 + (cy - py) ** 2
    lim2 = R * R
    if d2 < lim2:
        d = math.sqrt(d2) - 1e-3
        lim2 = d * d if d > 0.0 else 0.0
    pts = predicted_path(px, py, cvx, cvy, vx, vy, t_r, a)
    for j in range(4):
        (ax, ay), (bx, by) = pts[j], pts[j + 1]
        L2 = (bx - ax) ** 2 + (by - ay) ** 2
        u = 0.0 if L2 <= 1e-18 else min(1.0, max(0.0, ((cx - ax) * (bx - ax) + (cy - ay) * (by - ay)) / L2))
        if (ax + u * (bx - ax) - cx) ** 2 + (ay + u * (by - ay) - cy) ** 2 < lim2:
            return True
    return False


vel = st.floats(-4.0, 4.0)


@settings(max_examples=300, deadline=None)
@given(vel, vel, vel, vel, st.floats(-8.0, 8.0), st.floats(-8.0, 8.0), st.floats(0.1, 3.0))
def test_stop_enters_is_the_predicted_path_test(cvx, cvy, vx, vy, cx, cy, R):
    """The compiled test (corners in scalars, no array) agrees with the path's corner points."""
    assert stop_enters(0.0, 0.0, cvx, cvy, vx, vy, cx, cy, R, T_R, A) == _enters_by_path(
        0.0, 0.0, cvx, cvy, vx, vy, cx, cy, R, T_R, A
    )

