"""Lasers S1–S4: mount points, directions, max without a return, tilt (docs/method.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.sensors.laser import Lasers, laser_mounts
from sprayavoid.vehicle.sensor_specs import LaserConfig
from sprayavoid.world.obstacles import Box
from sprayavoid.world.world import World

L = 0.5  # l_DA, m
ALPHA = math.pi / 4
LX = L * math.cos(ALPHA)
LY = L * math.sin(ALPHA)
P0 = np.array([1.0, 2.0, 3.0])


def rot_z(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@pytest.fixture(scope="module")
def lasers() -> Lasers:
    return Lasers(LaserConfig(), L, ALPHA)


def wall(x0: float, x1: float, y0: float, y1: float, h: float = 6.0) -> Box:
    return Box((0.5 * (x0 + x1), 0.5 * (y0 + y1)), x1 - x0, y1 - y0, h)


def test_mount_points_and_directions_follow_the_spec():
    pos, dirs = laser_mounts(L, ALPHA)
    np.testing.assert_allclose(pos, [[LX, LY, 0], [-LX, LY, 0], [LX, -LY, 0], [-LX, -LY, 0]])  # S1, S2, S3, S4
    np.testing.assert_array_equal(dirs, [[1, 0, 0], [0, 1, 0], [1, 0, 0], [0, -1, 0]])


def test_no_return_reads_exactly_max(lasers):
    frame = lasers.read(World(), P0, np.eye(3), 0.7)
    assert (frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m) == (5.0, 5.0, 5.0, 5.0)
    assert frame.max_range_m == 5.0 and frame.t_s == 0.7 and frame.valid
    assert all(frame.is_max(i) for i in (1, 2, 3, 4))
    # a wall just beyond range is no return either
    far = World([wall(P0[0] + LX + 5.001, P0[0] + LX + 6.0, -10.0, 10.0)])
    assert lasers.read(far, P0, np.eye(3), 0.0).d1_m == 5.0


def test_front_wall_is_read_by_s1_and_s3(lasers):
    world = World([wall(P0[0] + 3.0, P0[0] + 4.0, -10.0, 10.0)])
    f = lasers.read(world, P0, np.eye(3), 0.0)
    assert f.d1_m == pytest.approx(3.0 - LX, abs=1e-12)
    assert f.d3_m == pytest.approx(3.0 - LX, abs=1e-12)
    assert f.is_max(2) and f.is_max(4)


def test_front_wall_on_one_side_only(lasers):
    # a wall ahead that covers only the left half: S1 reads it, S3 does not
    world = World([wall(P0[0] + 2.0, P0[0] + 2.5, P0[1] + 0.1, P0[1] + 3.0)])
    f = lasers.read(world, P0, np.eye(3), 0.0)
    assert f.d1_m == pytest.approx(2.0 - LX) and f.is_max(3)


def test_left_wall_is_read_by_s2_right_wall_by_s4(lasers):
    left = World([wall(P0[0] - 3.0, P0[0] + 3.0, P0[1] + 1.5, P0[1] + 2.0)])
    f = lasers.read(left, P0, np.eye(3), 0.0)
    assert f.d2_m == pytest.approx(1.5 - LY, abs=1e-12)
    assert f.is_max(1) and f.is_max(3) and f.is_max(4)
    right = World([wall(P0[0] - 3.0, P0[0] + 3.0, P0[1] - 2.5, P0[1] - 1.2)])
    f = lasers.read(right, P0, np.eye(3), 0.0)
    assert f.d4_m == pytest.approx(1.2 - LY, abs=1e-12)
    assert f.is_max(1) and f.is_max(2) and f.is_max(3)


def test_a_wall_in_each_direction_at_once(lasers):
    world = World(
        [
            wall(P0[0] + 4.0, P0[0] + 5.0, P0[1] - 4.0, P0[1] + 4.0),  # front
            wall(P0[0] - 1.5, P0[0] + 0.5, P0[1] + 2.0, P0[1] + 2.5),  # left, beside S2
            wall(P0[0] - 1.5, P0[0] + 0.5, P0[1] - 3.5, P0[1] - 3.0),  # right, beside S4
        ]
    )
    f = lasers.read(world, P0, np.eye(3), 0.0)
    assert (f.d1_m, f.d2_m, f.d3_m, f.d4_m) == pytest.approx((4.0 - LX, 2.0 - LY, 4.0 - LX, 3.0 - LY), abs=1e-12)


def test_beams_turn_with_heading(lasers):
    # heading north: S1/S3 face north, S2 faces west, S4 east
    world = World([wall(-10.0, 10.0, P0[1] + 2.0, P0[1] + 3.0), wall(P0[0] + 1.0, P0[0] + 2.0, -10.0, P0[1] - 0.2)])
    f = lasers.read(world, P0, rot_z(math.pi / 2), 0.0)
    assert f.d1_m == pytest.approx(2.0 - LX) and f.d3_m == pytest.approx(2.0 - LX)
    # S4 (back-right, now at world (+LY, −LX) from the centre) looks east at the second wall
    assert f.d4_m == pytest.approx(1.0 - LY)
    assert f.is_max(2)


def test_beams_tilt_with_pitch(lasers):
    # a 2.5 m wall 3 m ahead of a drone at 3 m: level beams pass over, nose-down beams hit it
    world = World([wall(P0[0] + 3.0, P0[0] + 3.5, -10.0, 10.0, h=2.5)])
    assert lasers.read(world, P0, np.eye(3), 0.0).is_max(1)
    theta = math.radians(20.0)
    f = lasers.read(world, P0, rot_y(theta), 0.0)
    expected = (3.0 - LX * math.cos(theta)) / math.cos(theta)  # the S1 beam runs at 20° down
    assert f.d1_m == pytest.approx(expected, abs=1e-9)


def test_mount_inside_an_obstacle_reads_zero(lasers):
    world = World([wall(P0[0] + 0.2, P0[0] + 1.0, P0[1] + 0.1, P0[1] + 1.0)])  # contains S1's mount
    f = lasers.read(world, P0, np.eye(3), 0.0)
    assert f.d1_m == 0.0 and not f.is_max(1)


def test_from_vehicle_uses_arm_geometry_and_range(vehicle):
    las = Lasers.from_vehicle(vehicle)
    np.testing.assert_allclose(las.positions_body_m[0], [LX, LY, 0.0])
    assert las.max_range_m == vehicle.sensors.lasers.range_m == 5.0
    assert las.period_s == pytest.approx(0.1)
    short = Lasers(LaserConfig(range_m=2.0), 1.0, math.radians(30.0))
    np.testing.assert_allclose(short.positions_body_m[3], [-math.cos(math.radians(30.0)), -0.5, 0.0])
    assert short.read(World(), P0, np.eye(3), 0.0).d2_m == 2.0
