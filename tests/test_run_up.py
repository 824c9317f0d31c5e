"""Run-ups outside the field (issue 11, an honest sprayer): the spray lines of a boustrophedon are
flown past both of their ends so that a speed-ruled pump is already on where a line begins, and
the area sprayed outside the ideal region is reported."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import LineString, box

from sprayavoid.app.run import loop_settings, run_scenario, run_up_extension_m
from sprayavoid.metrics.missed import spray_metrics
from sprayavoid.metrics.trajectory import Trajectory
from sprayavoid.mission.boustrophedon import boustrophedon_waypoints, rectangle
from sprayavoid.mission.run_up import line_legs, run_up_route
from sprayavoid.mission.scenario import load_scenario, scenario_from_dict, shipped_scenario_path
from sprayavoid.sim.run_up import dry_start_m, level_acceleration

FIELD = {
    "name": "open-field",
    "liquid_level": 1.0,
    "mission": {
        "speed_mps": 3.5, "takeoff_hold_s": 1.0,
        "boustrophedon": {"x_range_m": [0.0, 20.0], "y_range_m": [0.0, 9.0], "path_gap_m": 3.0, "altitude_m": 3.0,
                          "start_corner": "sw", "direction_deg": 0.0},
    },
}


def _scenario(run_up: str = "auto", rule: str = "speed", level: float = 1.0):
    spec = {**FIELD, "liquid_level": level, "sprayer": {"rule": rule},
            "mission": {**FIELD["mission"], "boustrophedon": {**FIELD["mission"]["boustrophedon"], "run_up": run_up}}}
    return scenario_from_dict(spec)


def test_run_up_route_extends_the_lines_and_moves_connections_and_takeoff_out():
    wp = boustrophedon_waypoints(rectangle(0.0, 20.0, 0.0, 9.0), 3.0, altitude_m=3.0, start_corner="sw")
    out = run_up_route(wp, 2.0)
    assert out.shape == wp.shape
    for k in range(1, len(wp) - 1):
        d0 = wp[k + 1, :2] - wp[k, :2]
        d1 = out[k + 1, :2] - out[k, :2]
        if k % 2 == 1:  # a line: 2 m longer at each end, same direction and place across
            assert np.hypot(*d1) == pytest.approx(np.hypot(*d0) + 4.0)
            assert np.allclose(d1 / np.hypot(*d1), d0 / np.hypot(*d0))
        else:  # a connection: as long as before, 2 m outside the field
            assert np.hypot(*d1) == pytest.approx(np.hypot(*d0))
            assert out[k, 0] in (pytest.approx(-2.0), pytest.approx(22.0))
    assert out[0, :2].tolist() == out[1, :2].tolist() and out[0, 2] == 0.0  # the takeoff below the first line
    assert np.array_equal(out[:, 2], wp[:, 2])
    assert np.array_equal(run_up_route(wp, 0.0), wp)
    with pytest.raises(ValueError, match="extension_m"):
        run_up_route(wp, -1.0)
    with pytest.raises(ValueError, match="waypoints"):
        run_up_route(wp[:2], 1.0)


def test_a_run_up_never_reaches_into_a_keep_out_zone_nor_past_a_line_that_goes_on():
    """A cell route's lines (flagged legs): an end facing a keep-out zone grown by d_s is moved only
    as far as the stretch moved over and the connection that meets it stay clear of it, and where
    one line goes on into the next (two flagged legs in a row) the shared end stays."""
    # takeoff, line 1 east to x = 10, connection north, line 3 west to x = 0, then two flagged legs
    # in a row (line 5 east to x = 5, line 6 on to x = 10)
    wp = np.array([(0, 0, 0), (0, 0, 3), (10, 0, 3), (10, 3, 3), (0, 3, 3), (0, 6, 3), (5, 6, 3), (10, 6, 3)], float)
    spray = (True, False, True, False, True, True)
    assert line_legs(6, spray) == [1, 3, 5, 6] and line_legs(5, None) == [1, 3, 5]
    zone = box(10.6, 2.5, 12.0, 3.5)  # east of line 3's start (x = 10, y = 3), 0.6 m from it
    out = run_up_route(wp, 1.0, line_legs(6, spray), forbidden=zone)
    assert out[1, 0] == pytest.approx(-1.0) and out[0, 0] == pytest.approx(-1.0)  # line 1's start, takeoff
    assert out[2, 0] == pytest.approx(11.0)  # line 1's end: its connection north passes the zone's south
    assert out[3, 0] == pytest.approx(10.5)  # line 3's start: half the run-up, the full one reaches the zone
    assert out[4, 0] == pytest.approx(-1.0) and out[5, 0] == pytest.approx(-1.0)
    assert out[6].tolist() == wp[6].tolist()  # where line 5 goes on into line 6
    assert out[7, 0] == pytest.approx(11.0)
    for k in range(1, len(out) - 1):
        assert not LineString([tuple(out[k, :2]), tuple(out[k + 1, :2])]).intersects(zone), k


def test_auto_run_up_only_for_a_speed_ruled_sprayer_and_its_length_follows_the_level():
    full, light = _scenario(level=1.0), _scenario(level=0.1)
    e_full, e_light = run_up_extension_m(full), run_up_extension_m(light)
    # the dry start at the level's acceleration (heavier: slower, longer)
    for sc, e in ((full, e_full), (light, e_light)):
        acc = level_acceleration(sc.vehicle, sc.liquid_level)
        assert e == pytest.approx(dry_start_m(acc, 1.0, 0.1))
    assert e_full > 1.5 > e_light >= 0.6
    assert run_up_extension_m(_scenario(run_up="off")) == 0.0
    assert run_up_extension_m(_scenario(rule="legs")) == 0.0
    paper = load_scenario(shipped_scenario_path("paper/segment3_gap3"))
    assert run_up_extension_m(paper) == 0.0  # the paper's assumption: its routes are flown as printed
    s = loop_settings(full)
    assert s.waypoints[1, 0] == pytest.approx(-e_full) and s.waypoints[2, 0] == pytest.approx(20.0 + e_full)
    assert np.array_equal(loop_settings(_scenario(run_up="off")).waypoints, full.mission().waypoints)


def test_sprayed_outside_is_the_swath_beyond_the_ideal_region():
    """One run along y = 0 from x = -2 to 12 over an ideal region [0, 10] x [-1.5, 1.5]: with the
    swath's square caps it sprays [-3.5, 13.5] x [-1.5, 1.5], 7 x 3 m of it outside."""
    x = np.linspace(-2.0, 12.0, 281)
    n = len(x)
    traj = Trajectory(t=np.linspace(0.0, 14.0, n), pos=np.column_stack((x, np.zeros(n), np.full(n, 3.0))),
                      euler=np.zeros((n, 3)), spraying=np.ones(n, dtype=bool), leg=np.ones(n, dtype=np.int64))
    m = spray_metrics(traj, box(0.0, -1.5, 10.0, 1.5), [], safe_distance_m=1.0, width_m=3.0)
    assert m["sprayed_outside_m2"] == pytest.approx(21.0, rel=1e-3)
    assert m["sprayable_coverage_pct"] == pytest.approx(100.0)
    inside = spray_metrics(traj.until(7.0), box(-5.0, -1.5, 15.0, 1.5), [], safe_distance_m=1.0, width_m=3.0)
    assert inside["sprayed_outside_m2"] == pytest.approx(0.0, abs=1e-9)


@pytest.fixture(scope="module")
def flown():
    return {name: run_scenario(_scenario(run_up=name)) for name in ("auto", "off")}


def test_run_ups_spray_the_line_ends_a_slow_full_tank_leaves_dry(flown):
    """At 100 % liquid the paper vehicle accelerates at ≈ 0.36 m/s²: from a standstill at each line
    end its pump stays off for ≈ 1.5 m. Run up outside the field, the lines are sprayed to their ends."""
    auto, off = flown["auto"].summary, flown["off"].summary
    assert auto["status"] == off["status"] == "completed"
    assert auto["coverage_pct"] > off["coverage_pct"] + 3.0
    assert auto["coverage_pct"] > 98.0
    # the pump is on where each line begins (x = 0 flying east, x = 20 flying west)
    res = flown["auto"]
    xy, on, leg = res.trajectory.pos[:, :2], res.trajectory.spraying, res.trajectory.leg
    for k in (1, 3, 5, 7):
        here = leg == k
        at_start = here & (np.abs(xy[:, 0] - (0.0 if k % 4 == 1 else 20.0)) < 0.05)
        assert at_start.any() and on[at_start].all(), k
    # the price: more spray beyond the ideal region, no more than the run-ups' swaths and the
    # connections moved out with them (4 lines x 2 ends x E x 3 m, 3 connections x 3 m x 3 m)
    e = run_up_extension_m(_scenario())
    extra = auto["sprayed_outside_m2"] - off["sprayed_outside_m2"]
    assert 0.0 < extra < 4 * 2 * e * 3.0 + 3 * 9.0


def test_the_ideal_region_and_length_are_the_planned_routes_whatever_is_flown(flown):
    """Coverage and the path-length increase (Eqs 30–31) are measured against the route as planned;
    the run-ups are flight beyond it."""
    auto, off = flown["auto"].summary, flown["off"].summary
    assert auto["ideal_area_m2"] == pytest.approx(off["ideal_area_m2"])
    assert auto["ideal_length_m"] == pytest.approx(off["ideal_length_m"])
    assert auto["actual_length_m"] > off["actual_length_m"] + 4 * 2 * run_up_extension_m(_scenario()) * 0.9
