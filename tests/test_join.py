"""Joins planned around remembered obstacles (mission/join.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.mission.join import PLAN_MARGIN_M, free_leg_start, plan_join, point_free, segment_clear


def test_a_clear_straight_join_is_one_point():
    assert plan_join((0.0, 0.0), (10.0, 0.0), np.array([[5.0, 5.0, 1.0]])) == [(10.0, 0.0)]


def test_a_blocked_join_goes_around_and_keeps_its_margin():
    discs = np.array([[5.0, 0.0, 1.5]])
    path = plan_join((0.0, 0.0), (10.0, 0.0), discs)
    assert path is not None and path[-1] == (10.0, 0.0) and len(path) >= 2
    prev = (0.0, 0.0)
    for p in path:
        # string pulling keeps at least half the planning margin
        assert segment_clear(prev, p, discs, PLAN_MARGIN_M * 0.5 - 1e-9)
        prev = p


def test_starting_inside_a_margin_leaves_it_first():
    discs = np.array([[0.0, 1.2, 1.0]])  # the vehicle 0.2 m inside the disc plus margin
    path = plan_join((0.0, 0.0), (0.0, -5.0), discs)
    assert path is not None and path[-1] == (0.0, -5.0)


def test_an_enclosed_goal_has_no_join():
    ring = np.array([[10 + 2.0 * np.cos(a), 2.0 * np.sin(a), 1.0] for a in np.linspace(0, 2 * np.pi, 16, endpoint=False)])
    assert plan_join((0.0, 0.0), (10.0, 0.0), ring) is None


def test_a_leg_start_inside_an_obstacle_moves_along_the_leg():
    discs = np.array([[0.0, 0.0, 1.0]])
    p = free_leg_start((0.0, 0.0), (1.0, 0.0), 10.0, discs)
    assert p is not None and point_free(p, discs, PLAN_MARGIN_M) and 1.0 + PLAN_MARGIN_M <= p[0] <= 1.6
    # a leg wholly within an obstacle's safe distance has no free start
    assert free_leg_start((0.0, 0.0), (1.0, 0.0), 0.5, discs) is None


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(2.0, 18.0), st.floats(-6.0, 6.0), st.floats(0.5, 2.0)), min_size=1, max_size=6))
def test_planned_joins_never_cross_a_disc(discs):
    d = np.array(discs)
    start, goal = (0.0, 0.0), (20.0, 0.0)
    if not (point_free(start, d, PLAN_MARGIN_M) and point_free(goal, d, PLAN_MARGIN_M)):
        return
    path = plan_join(start, goal, d)
    if path is None:
        return
    prev = start
    for p in path:
        assert segment_clear(prev, p, d)  # never through a disc itself
        prev = p
    assert path[-1] == goal


def _flight_on_track(leg: int):
    from sprayavoid.control.guidance import GS_LEG, GS_PHASE, PH_TRACK
    from sprayavoid.sim.flight import Flight
    from sprayavoid.vehicle.params import default_vehicle

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0], [10.0, 3.0, 3.0], [0.0, 3.0, 3.0]])
    f = Flight(default_vehicle(), 0.1, wp, 3.5)
    f.gs[GS_PHASE], f.gs[GS_LEG] = PH_TRACK, leg
    return f


def test_a_leg_end_inside_a_kept_disc_is_given_up():
    """sim.join_phase.JoinPhase.give_up_leg_end: the shield holds the vehicle short of its leg's end
    and a kept disc covers that end (a remembered obstacle's assumed depth, say) — the leg ends
    there: on to the next leg's alignment, or after the last leg the end of the mission."""
    from sprayavoid.control.guidance import GS_LEG, GS_PHASE, GS_TGT_ON, PH_ALIGN, PH_DONE, PH_TRACK
    from sprayavoid.sim.join_phase import JoinPhase

    join, f = JoinPhase(), _flight_on_track(1)  # leg 1: (0, 0) → (10, 0)
    beside = np.array([[10.0, 1.5, 1.4]])  # its edge 0.1 m short of the end: reachable
    assert not join.give_up_leg_end(f, 1, beside) and f.gs[GS_PHASE] == PH_TRACK
    over = np.array([[10.3, 0.9, 1.05]])  # the end (10, 0) lies inside
    f.gs[GS_TGT_ON] = 1.0
    assert join.give_up_leg_end(f, 1, over)
    assert (f.gs[GS_PHASE], f.gs[GS_LEG], f.gs[GS_TGT_ON]) == (PH_ALIGN, 2, 0.0) and join.ends_given_up == 1
    assert not join.give_up_leg_end(f, 2, over)  # aligning, not on the leg: nothing to give up
    last = _flight_on_track(3)  # the last leg: (10, 3) → (0, 3)
    assert join.give_up_leg_end(last, 3, np.array([[0.0, 3.5, 1.0]])) and last.gs[GS_PHASE] == PH_DONE
    assert "2 leg end(s) given up" in join.note()
