"""The layered safety of the closed loop, end to end: the shield in every phase, joins around
remembered obstacles at leg ends, close obstacles, a clean ``blocked`` stop, the strict paper
machine, and vertical safety (issue 15's obstacles under a line at 3 m)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sprayavoid.app.run import run_scenario
from sprayavoid.mission.scenario import load_scenario

SEG1 = "scenarios/paper/segment1.toml"
SEG3 = "scenarios/paper/segment3_gap3.toml"
STRICT = (
    "avoidance.steady_sidestep=false", "avoidance.braking_gate=false", "avoidance.edge_trigger=false",
    "avoidance.safety_layer=false", "avoidance.obstacle_memory=false", "avoidance.shield=false",
    "avoidance.plan_joins=false", "avoidance.leg_end_view=false", "avoidance.reaction_time_s=0",
)


def fly(path: str, *overrides: str, liquid: float | None = None):
    return run_scenario(load_scenario(path, overrides=list(overrides), liquid=liquid)).summary


def obstacles(*specs: dict) -> str:
    return "obstacles=" + json.dumps(list(specs)).replace('"type"', "type").replace(": ", "=").replace(
        '"center_m"', "center_m").replace('"diameter_m"', "diameter_m").replace('"height_m"', "height_m").replace(
        '"length_m"', "length_m").replace('"width_m"', "width_m").replace('"yaw_deg"', "yaw_deg")


def pole(x: float, y: float, d: float = 0.2, h: float = 6.0) -> dict:
    return {"type": "cylinder", "center_m": [x, y], "diameter_m": d, "height_m": h}


def test_strict_paper_machine_still_flies_segment1():
    s = fly(SEG1, *STRICT)
    assert s["status"] == "completed" and s["collisions"] == 0 and s["avoidances"] == 1
    assert s["shield_interventions"] == 0


@pytest.mark.parametrize("level", [0.1, 1.0])
def test_pole_just_past_a_line_end_and_on_the_connecting_leg(level):
    """Segment 3's field with poles at a line's end and on the connecting leg: the avoidance that
    carries the vehicle past the leg's end must not fly back through the pole."""
    s = fly(SEG3, obstacles(pole(20.6, 0.2), pole(20.0, -1.5), pole(-20.3, -3.3)), liquid=level)
    assert s["collisions"] == 0, s["reason"]
    assert s["status"] in ("completed", "blocked")
    assert s["min_clearance_m"] >= 0.5


@pytest.mark.parametrize("gap", [2.0, 3.0])
def test_two_close_poles_on_one_line(gap):
    s = fly(SEG1, obstacles(pole(0.0, 0.0), pole(gap, 0.1)))
    assert s["status"] == "completed" and s["collisions"] == 0
    assert s["min_clearance_m"] >= 0.5


def test_three_poles_in_a_triangle():
    s = fly(SEG1, obstacles(pole(0.0, 0.0), pole(2.2, 1.2), pole(2.2, -1.2)))
    assert s["collisions"] == 0 and s["status"] in ("completed", "blocked")
    if s["status"] == "blocked":
        assert s["reason"]


def test_boxed_in_ends_blocked_with_a_reason_not_a_collision():
    # a ring of tall poles around the first leg's start: no join exists
    ring = [pole(-15.0 + 2.5 * dx, 2.5 * dy, d=0.6) for dx, dy in
            ((1, 0), (0.7, 0.7), (0, 1), (-0.7, 0.7), (-1, 0), (-0.7, -0.7), (0, -1), (0.7, -0.7))]
    route = "mission.waypoints_m=[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [-15.0, 0.0, 3.0], [20.0, 0.0, 3.0]]"
    s = fly(SEG1, obstacles(*ring), route)
    assert s["collisions"] == 0
    assert s["status"] in ("blocked", "completed")
    if s["status"] == "blocked":
        assert "leg" in s["reason"] and "near obstacle" in s["reason"]
    else:
        assert s["legs_skipped"] >= 1


@pytest.mark.parametrize("level", [0.1, 1.0])
@pytest.mark.parametrize("height", [2.0, 2.4, 2.6, 2.8, 3.0, 6.0])
def test_obstacles_under_the_line_touch_no_body_part(level, height):
    """Issue 15: a 0.6 m post of each height under a line flown at 3 m. Threat height: 3 m − the
    body's lowest point (gear, 0.6 m) − 0.25 d_s = 2.15 m; lower ones may be flown over, with
    their vertical clearance reported; no q1 ↔ q0 flicker."""
    s = fly(SEG1, obstacles(pole(0.0, 0.0, d=0.6, h=height)), liquid=level)
    assert s["status"] == "completed" and s["collisions"] == 0 and s["contact_part"] is None
    assert s["min_body_clearance_m"] > 0.0
    flips = [t["name"] for t in s["transitions"]].count("q1_no_threat")
    assert flips <= 1  # at most one: the threat judged low once its top is resolved
    if height >= 2.4:
        assert s["avoidances"] == 1 and s["flown_over"] == []
    for f in s["flown_over"]:
        assert f["vertical_clearance_m"] is not None and f["vertical_clearance_m"] > 0.25
    if s["avoidances"] == 0:
        assert [f["obstacle"] for f in s["flown_over"]] and height <= 2.15


def test_an_obstacle_just_at_the_threat_height_seen_in_the_climb_overshoot_is_avoided():
    """The takeoff climb overshoots 3 m by about 0.3 m at full tank; a 2.2 m tree (threat height
    2.15 m at 3 m) first seen from up there must still be judged at the planned altitude — not
    flown over with the gear 0.2 m above its top (found on random fields)."""
    route = "mission.waypoints_m=[[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [30.0, 0.0, 3.0], [30.0, 3.0, 3.0], [0.0, 3.0, 3.0]]"
    tree = {"type": "cylinder", "center_m": [29.75, 1.38], "diameter_m": 2.81, "height_m": 2.2}
    s = fly(SEG1, obstacles(tree), route, liquid=1.0)
    assert s["status"] == "completed" and s["collisions"] == 0
    assert s["flown_over"] == []
    assert s["min_body_clearance_m"] > 0.25


NOISE = ("sensor_noise.radar_range_sigma_m=0.1", "sensor_noise.radar_azimuth_sigma_deg=1.0",
         "sensor_noise.laser_range_sigma_m=0.02", "sensor_noise.dropout_prob=0.02", "sensor_noise.false_return_prob=0.01")


def test_noisy_segment3_has_no_collision_and_counts_the_shield():
    noise = NOISE
    for seed in (11, 12):
        s = fly(SEG3, *noise, f"seed={seed}")
        assert s["collisions"] == 0 and s["status"] == "completed"
        assert isinstance(s["shield_interventions"], int) and s["shield_interventions"] >= 0


def test_two_false_laser_returns_in_a_row_are_not_remembered():
    """Campaign seed 20261241, Segment 3 with noise, mission 184: two false returns of one laser in
    a row at takeoff (0.3 m away, ranges far apart) were remembered as an obstacle point for the
    memory's 600 s expiry; the shield held the vehicle beside it until the mission was blocked
    12.6 m from any obstacle. The memory now takes a laser return only when two readings agree."""
    s = fly(SEG3, *NOISE, "seed=20261241003184", liquid=0.1)
    assert s["status"] == "completed" and s["collisions"] == 0


def test_laser_confirmation_and_agreement():
    """sim.shield_input.laser_confirmation: confirmed = a return now and before (the shield's
    walls); agreed = confirmed with the two readings within LASER_AGREE_M plus the distance flown
    (the obstacle memory)."""
    from sprayavoid.messages import LaserFrame
    from sprayavoid.sim.shield_input import LASER_AGREE_M, laser_confirmation

    before = LaserFrame(0.0, 2.0, 0.4, 5.0, 3.0, 5.0)
    now = LaserFrame(0.1, 2.1, 3.9, 1.0, 5.0, 5.0)  # S1 agrees, S2 jumps (a false return), S3 new, S4 gone
    assert laser_confirmation(now, None, 0.0) == ((False,) * 4, (False,) * 4)
    confirmed, agreed = laser_confirmation(now, before, 0.0)
    assert confirmed == (True, True, False, False) and agreed == (True, False, False, False)
    jump = 3.9 - 0.4 - LASER_AGREE_M
    assert laser_confirmation(now, before, jump + 0.01)[1] == (True, True, False, False)  # flown that far
    assert laser_confirmation(now, before, jump - 0.01)[1] == (True, False, False, False)
    invalid = LaserFrame(0.1, 2.1, 0.4, 1.0, 3.0, 5.0, valid=False)
    assert laser_confirmation(invalid, before, 0.0) == ((False,) * 4, (False,) * 4)


@pytest.mark.parametrize("carving", [True, False])
def test_a_phantom_laser_point_before_a_hovering_vehicle_is_seen_through(carving):
    """A laser-only point remembered 1 m ahead of S1 (as two agreeing false returns would leave it)
    while the vehicle holds after its climb in open space: with free-space carving the next two
    readings through it (maximum range) forget it; without, it stays for the memory's expiry."""
    from sprayavoid.app.run import simulator
    from sprayavoid.avoidance.memory_config import LASER_KEY
    from sprayavoid.sim.shield_input import laser_beams
    from sprayavoid.vehicle.quat import quat_to_matrix

    sim = simulator(load_scenario(SEG1, overrides=[f"avoidance.laser_carving={str(carving).lower()}", "obstacles=[]"]))
    while sim.t < 4.0:  # the climb is over; the takeoff hold lasts 5 s
        assert sim.step()
    nav = sim.flight.nav()
    origins, dirs = laser_beams(nav, quat_to_matrix(nav[6:10]), sim.lasers)
    reading = sim.laser_frame
    assert reading.d1_m >= reading.max_range_m  # open space: S1 reads its maximum
    phantom = type(reading)(sim.t, 1.0, reading.d2_m, reading.d3_m, reading.d4_m, reading.max_range_m)
    sim.omem.update_lasers(phantom, (True, False, False, False), origins, dirs, sim.t)
    key = sim.omem._index[LASER_KEY]
    assert int(np.sum(sim.omem.tix[: sim.omem.n] == key)) == 1
    for _ in range(3):
        assert sim.step()
    left = int(np.sum(sim.omem.tix[: sim.omem.n] == key))
    assert left == (0 if carving else 1)


def test_a_leg_end_held_off_by_an_assumed_depth_is_given_up_not_the_mission(tmp_path):
    """Safety campaign seed 20261244, sparse field 553 at P_LQ 0.1: the shield held the vehicle
    1.2 m short of leg 19's end, at the edge of the depth prior assumed behind a 2.7 m box the
    memory had seen from one side, 2.7 m from the box itself, until the mission was blocked. The
    leg's end lay inside the prior's discs: the leg now ends there and the mission goes on. (Flown
    as it was then, without run-ups: they move the leg ends 0.6 m out, and this one is not reached
    the same way.)"""
    from sprayavoid.experiments.campaign import SPARSE, group_seed
    from sprayavoid.mission.fields import field_toml

    path = tmp_path / "field.toml"
    path.write_text(field_toml(group_seed(20261244, 0), 553, SPARSE), encoding="utf-8")
    s = run_scenario(load_scenario(path, liquid=0.1, overrides=['mission.boustrophedon.run_up="off"'])).summary
    # since session 14 (the guidance brakes a shield-limited reference at speed along the straight
    # line to it) this flight is no longer held there and needs no give-up; the give-up itself is
    # tested in tests/test_join.py. What this pins: the mission completes, untouched
    assert s["status"] == "completed" and s["collisions"] == 0 and s["leg_ends_given_up"] <= 1
    assert s["min_clearance_m"] >= 0.9
