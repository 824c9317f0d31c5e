"""Replays of synthetic perception sequences: a point vehicle flies past poles with the machine in
the loop (geometry in test_avoidance_support); the state sequences must match docs/method.md §6.3."""

from __future__ import annotations

import pytest
from test_avoidance_support import L_DA, Pole, replay

from sprayavoid.avoidance.config import AvoidanceConfig, default_config
from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.avoidance.velocity import PAPER_REFERENCE
from sprayavoid.vehicle.params import default_vehicle

CENTRED = ["q0", "q1", "q2", "q3", "q5", "q6", "q8", "q9", "q0"]
MIRROR = ["q0", "q1", "q2", "q4", "q5", "q7", "q8", "q10", "q0"]
TAU_DRIFT = 0.59 / 0.92  # first-order lag whose stopping distance from v_A is d_DR


@pytest.mark.parametrize("tau", [0.0, TAU_DRIFT])
@pytest.mark.parametrize("with_ids", [True, False])
def test_centred_pole_replay(tau, with_ids):
    r = replay((Pole(0.0, 0.0),), tau_s=tau, with_ids=with_ids)
    assert r.states == CENTRED
    assert r.min_arm_tip_clearance_m > 0.0  # no collision (docs/method.md §9)
    if tau > 0.0:  # with the drift the design assumes, the centre keeps more than an arm length
        assert r.min_clearance_m > L_DA
    # back on the line and flying on
    t, x, y, dec, mem = r.ticks[-1]
    assert dec.state == "q0" and x > 5.0 and abs(y) < 0.05


@pytest.mark.parametrize("tau", [0.0, TAU_DRIFT])
def test_pole_slightly_right_replay_mirrors(tau):
    r = replay((Pole(0.0, -0.05),), tau_s=tau)
    assert r.states == MIRROR


def test_pole_slightly_left_replay_goes_right():
    assert replay((Pole(0.0, 0.05),)).states == CENTRED


@pytest.mark.parametrize("dt", [0.02, 0.05, 0.1])
def test_replay_return_time_equals_outbound_lateral_time(dt):
    r = replay((Pole(0.0, 0.0),), dt=dt)
    assert r.states == CENTRED
    outbound = r.time_in("q3", "q5", dt=dt)
    back = r.time_in("q9", dt=dt)
    assert back == pytest.approx(outbound, abs=dt + 1e-9)
    # instantaneous vehicle: it ends on the line within one tick of lateral motion
    assert abs(r.ticks[-1][2]) <= 0.92 * dt + 1e-9


def test_replay_with_position_recovery_ends_on_the_line():
    cfg = AvoidanceConfig.from_vehicle(
        default_vehicle(), AvoidanceOptions(recovery="position", recovery_tolerance_m=0.05), PAPER_REFERENCE
    )
    r = replay((Pole(0.0, 0.0),), config=cfg, tau_s=TAU_DRIFT)
    assert r.states == CENTRED
    # at the q9 → q0 tick the cross-track error was within tolerance
    end = next(d for (_, _, _, d, _) in r.ticks if d.transition == "q9_on_line")
    y_end = next(y for (_, _, y, d, _) in r.ticks if d is end)
    assert y_end >= -0.05


def test_pole_outside_the_corridor_is_ignored():
    r = replay((Pole(0.0, 1.2),))  # surface at 1.1 m > d_s from the path
    assert r.states == ["q0"]


def test_two_poles_in_a_row_are_avoided_one_after_the_other():
    r = replay((Pole(0.0, 0.0, track_id=1), Pole(12.0, 0.0, track_id=2)), duration_s=40.0, tau_s=TAU_DRIFT)
    assert r.states[:9] == CENTRED
    # the lagging vehicle is still settling onto the line when the second pole comes: either side is right
    assert r.states[9:] in (CENTRED[1:], MIRROR[1:])
    assert r.min_clearance_m > L_DA


def test_second_pole_appearing_during_the_manoeuvre_triggers_the_safety_stop():
    # a second pole right-ahead of the first: after the sidestep right it is a new close threat
    poles = (Pole(0.0, 0.0, track_id=1), Pole(2.5, -1.0, track_id=2))
    r = replay(poles, duration_s=40.0, tau_s=TAU_DRIFT)
    assert r.states == ["q0", "q1", "q2", "q3", "q5", "q6", "q2", "q4", "q5", "q7", "q8", "q9", "q0"]
    stops = [d for (_, _, _, d, _) in r.ticks if d.transition == "q6_new_threat_stop"]
    assert len(stops) == 1 and (stops[0].command.forward_mps, stops[0].command.lateral_mps) == (0.0, 0.0)
    assert r.min_clearance_m > L_DA
    assert abs(r.ticks[-1][2]) < 0.05  # back on the original line
    strict = AvoidanceConfig.from_vehicle(default_vehicle(), AvoidanceOptions(safety_layer=False), PAPER_REFERENCE)
    r_strict = replay(poles, config=strict, duration_s=40.0, tau_s=TAU_DRIFT)
    assert not any(d.transition and "new_threat" in d.transition for (_, _, _, d, _) in r_strict.ticks)
    assert r_strict.states[:9] == CENTRED  # the paper passes the first pole, then avoids the second from q0


def test_default_config_is_the_paper_config():
    cfg = default_config()
    assert cfg.safety_layer and cfg.recovery == "timer" and cfg.corridor_half_width_m == cfg.safe_distance_m == 1.0
