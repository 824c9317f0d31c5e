"""What the avoidance machine is shown near a leg's end (sim.leg_end, beyond the paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.app.run import run_scenario
from sprayavoid.control.guidance import GP_SH_LAG, GS_LEG, GS_PHASE, PH_TRACK
from sprayavoid.messages import RadarFrame, RadarTarget
from sprayavoid.mission.scenario import load_scenario
from sprayavoid.sim.flight import Flight
from sprayavoid.sim.leg_end import frame_within, leg_end_view, leg_progress
from sprayavoid.sim.run_up import along_track_acceleration
from sprayavoid.vehicle.params import default_vehicle

WP = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0], [10.0, 3.0, 3.0]])


def _flight(level: float = 1.0) -> Flight:
    f = Flight(default_vehicle(), level, WP, 3.5)
    f.gs[GS_PHASE], f.gs[GS_LEG] = PH_TRACK, 1
    return f


def _nav(x: float, vx: float) -> np.ndarray:
    nav = np.zeros(13)
    nav[0], nav[2], nav[3], nav[6] = x, 3.0, vx, 1.0
    return nav


def _target(forward: float, lateral: float = 0.0) -> RadarTarget:
    return RadarTarget(math.hypot(forward, lateral), math.atan2(lateral, forward), lateral, forward, abs(lateral))


def test_leg_progress_reads_the_leg_and_the_level():
    f = _flight()
    p = leg_progress(f, 1, _nav(4.0, 2.0))
    assert p.remaining_m == pytest.approx(6.0) and p.speed_mps == pytest.approx(2.0)
    assert p.accel_mps2 == pytest.approx(along_track_acceleration(f.gp, f.model)) and p.accel_mps2 > 0.0
    assert p.lag_s == pytest.approx(float(f.gp[GP_SH_LAG]))
    assert p.stop_m() == pytest.approx(2.0 * p.lag_s + 4.0 / (2.0 * p.accel_mps2))
    past = leg_progress(f, 1, _nav(12.0, -0.5))  # past the end, backing: nothing left, no speed along
    assert past.remaining_m == 0.0 and past.speed_mps == 0.0 and past.stop_m() == 0.0


def test_targets_past_the_stop_plus_the_clearance_are_not_shown():
    f, mount, clearance = _flight(), 0.3, 2.1
    nav = _nav(4.0, 0.0)  # hovering 6 m before the end: it stops at the end
    near, edge, past = _target(6.0 + clearance - mount - 0.01), _target(6.0 + clearance - mount + 0.01), _target(13.0)
    frame = RadarFrame(1.0, (near, edge, past))
    shown = leg_end_view(frame, f, 1, nav, mount, clearance)
    assert shown.targets == (near,) and shown.t_s == 1.0 and shown.valid
    # nothing to drop: the same frame object
    assert leg_end_view(RadarFrame(1.0, (near,)), f, 1, nav, mount, clearance).targets == (near,)
    kept = RadarFrame(1.0, (near,))
    assert leg_end_view(kept, f, 1, nav, mount, clearance) is kept


def test_a_vehicle_too_fast_to_stop_at_the_end_is_shown_its_stop():
    f, clearance = _flight(), 2.1
    nav = _nav(9.0, 3.5)  # 1 m before the end at full speed (full tank: braking ≈ 0.7 m/s²)
    p = leg_progress(f, 1, nav)
    assert p.stop_m() > 5.0 > p.remaining_m
    reach = p.stop_m() + clearance
    inside, outside = _target(reach - 0.1), _target(reach + 0.1)
    shown = leg_end_view(RadarFrame(2.0, (inside, outside)), f, 1, nav, 0.0, clearance)
    assert shown.targets == (inside,)


def test_frames_without_targets_and_the_takeoff_leg_are_unchanged():
    f = _flight()
    empty = RadarFrame(0.0, ())
    assert leg_end_view(empty, f, 1, _nav(0.0, 0.0), 0.3, 2.1) is empty
    assert leg_end_view(None, f, 1, _nav(0.0, 0.0), 0.3, 2.1) is None
    far = RadarFrame(0.0, (_target(30.0),))
    assert leg_end_view(far, f, 0, _nav(0.0, 0.0), 0.3, 2.1) is far  # the climb: no leg to end
    invalid = RadarFrame(0.0, (_target(30.0),), valid=False)
    assert frame_within(invalid, 5.0, 0.0).valid is False


SEG1 = "scenarios/paper/segment1.toml"
#: a 3 m leg joining two lines, with a tall pole 9 m past its end on its line: at full tank the
#: paper's trigger (d_SD + d_S1 + v t_r ≈ 13 m) sees it from the leg's start
ROUTE = "mission.waypoints_m=[[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [3.0, 0.0, 3.0], [3.0, 20.0, 3.0]]"
POLE = 'obstacles=[{type="cylinder", center_m=[12.0, 0.0], diameter_m=0.3, height_m=6.0}]'


def _fly(*overrides: str):
    return run_scenario(load_scenario(SEG1, overrides=[ROUTE, POLE, *overrides], liquid=1.0), overlap=False).summary


def test_an_obstacle_past_a_short_legs_end_starts_no_avoidance():
    on = _fly()
    assert on["status"] == "completed" and on["collisions"] == 0
    assert on["avoidances"] == 0 and on["transitions"] == []
    assert on["min_clearance_m"] >= 1.0
    # shown the whole frame (the paper), the machine slows to v_A and crawls past the leg's end
    off = _fly("avoidance.leg_end_view=false")
    assert off["status"] == "completed" and off["collisions"] == 0
    assert off["transitions"] and off["transitions"][0]["to"] == "q1"
    assert on["mission_time_s"] < off["mission_time_s"]
