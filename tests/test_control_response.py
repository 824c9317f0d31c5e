"""Closed-loop responses of the default controller (issue 2): well damped at every level."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.control.guidance import MODE_VELOCITY
from sprayavoid.sim.flight import Flight
from sprayavoid.vehicle.quat import euler_from_quat
from sprayavoid.vehicle.tank import effective_tilt_limit_rad

LINE = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 3.0], [5000.0, 0.0, 3.0]])


def velocity_step(vehicle, level, forward=3.5, lateral=0.0, seconds=25.0):
    f = Flight(vehicle, level, LINE, 3.5, max_time_s=seconds + 1)
    f.start_track(1)
    f.mode = MODE_VELOCITY
    f.cmd[:] = (forward, lateral)
    f.advance(seconds)
    return f.log_array()


@pytest.mark.parametrize("level", [0.1, 1.0])
def test_velocity_step_settles_without_large_overshoot(vehicle, level):
    log = velocity_step(vehicle, level)
    vx = log[:, 4]
    assert vx.max() <= 3.5 * 1.15
    assert vx.max() >= 3.5 * 0.99  # it does get there
    tail = vx[log[:, 0] > 15.0]
    assert np.all(np.abs(tail - 3.5) < 0.05)
    # no oscillation: after first reaching 90 %, the error changes sign at most twice
    i90 = int(np.argmax(vx >= 0.9 * 3.5))
    err = vx[i90:] - 3.5
    big = err[np.abs(err) > 0.02]
    assert np.count_nonzero(np.diff(np.sign(big)) != 0) <= 2


@pytest.mark.parametrize("level", [0.0, 0.25, 0.5, 0.75, 1.0])
def test_altitude_loss_on_velocity_step_below_30cm(vehicle, level):
    log = velocity_step(vehicle, level, seconds=12.0)
    assert 3.0 - log[:, 3].min() < 0.3
    assert log[:, 3].max() - 3.0 < 0.3


@pytest.mark.parametrize("level", [0.0, 0.5, 1.0])
def test_tilt_never_exceeds_the_limit(vehicle, level):
    log = velocity_step(vehicle, level, forward=3.0, lateral=2.0, seconds=10.0)
    e = euler_from_quat(log[:, 7:11])
    tilt = np.arccos(np.clip(np.cos(e[:, 0]) * np.cos(e[:, 1]), -1, 1))
    assert tilt.max() <= effective_tilt_limit_rad(vehicle, level) + math.radians(1.5)


def test_heavier_is_slower_to_accelerate(vehicle):
    light = velocity_step(vehicle, 0.1, seconds=8.0)
    heavy = velocity_step(vehicle, 1.0, seconds=8.0)
    t90 = [log[int(np.argmax(log[:, 4] >= 0.9 * 3.5)), 0] for log in (light, heavy)]
    assert t90[1] > 2 * t90[0]


def test_takeoff_climbs_and_holds(vehicle):
    wp = np.array([[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0]])
    f = Flight(vehicle, 0.5, wp, 3.5, max_time_s=10)
    f.advance(4.9)
    nav = f.nav()
    assert nav[2] == pytest.approx(3.0, abs=0.1)
    assert abs(nav[0] + 20.0) < 0.05 and abs(nav[1]) < 0.05
    assert f.gs[0] == 0  # still holding: the main flight starts after 5 s


@pytest.mark.parametrize("level", [0.1, 1.0])
@pytest.mark.parametrize("turn_deg", [100.0, 179.0])
def test_a_heading_turn_at_a_leg_start_does_not_overshoot(vehicle, level, turn_deg):
    """At full tank hover takes 96 % of the rotors' thrust, so the mixer can give yaw little
    torque; the yaw-rate integrator must not wind up meanwhile (it did: 40° of overshoot on a
    179° turn, and a limit cycle of ±130° in a planned join that held a field mission for 200 s)."""
    a = math.radians(turn_deg)
    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0], [10.0 + 10 * math.cos(a), 10 * math.sin(a), 3.0]])
    f = Flight(vehicle, level, wp, 3.5, max_time_s=60)
    f.advance(50.0)
    log = f.log_array()
    yaw = np.degrees(np.unwrap(euler_from_quat(log[:, 7:11])[..., 2]))
    turn = yaw[log[:, 15] == 2]  # the second leg: its alignment turns, then it is flown
    assert len(turn) and abs(turn[-1] - turn_deg) < 1.0  # it gets there
    assert turn.max() - turn_deg < 5.0  # and does not swing past


def test_a_yaw_hold_keeps_the_heading_and_backs_out_of_the_discs_before_the_turn(vehicle):
    """While the outer loop holds the yaw (an obstacle within the body's reach,
    sim.shield_input.hold_yaw), the alignment to a leg 90° to the left does not turn, and backs
    slowly out of the disc of what is that close; released, it turns and flies the leg."""
    from sprayavoid.control.guidance import GP_SH_ON, GS_YAW_HOLD, GS_YAW_HOLD_ON, PH_ALIGN

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0], [10.0, 10.0, 3.0]])
    f = Flight(vehicle, 0.5, wp, 3.5, max_time_s=80)
    f.gp[GP_SH_ON] = 1.0  # the shield on: its rows are what the retreat backs out of
    while not (int(f.gs[1]) == 2 and int(f.gs[0]) == PH_ALIGN):
        f.advance(0.1)
    x0 = f.nav()
    f.shield_obstacles = np.array([[x0[0] + 0.6, x0[1], 1.2]])  # a disc the vehicle is deep inside
    f.gs[GS_YAW_HOLD_ON], f.gs[GS_YAW_HOLD] = 1.0, 0.0
    f.advance(3.0)
    log = f.log_array()
    yaw = np.degrees(euler_from_quat(log[-300:, 7:11])[..., 2])
    assert np.abs(yaw).max() < 2.0  # no turn toward the leg's 90°
    assert f.nav()[0] < x0[0] - 0.2  # backed away from the disc's centre
    f.gs[GS_YAW_HOLD_ON] = 0.0
    f.shield_obstacles = np.zeros((0, 3))
    f.advance(20.0)
    assert int(f.gs[1]) >= 2 and f.nav()[1] > 1.0  # turned and flew the leg
