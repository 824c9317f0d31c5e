"""The step-wise closed loop (sprayavoid.sim.loop.Simulator) and pluggable avoidance policies."""

from __future__ import annotations

import numpy as np
import pytest

import sprayavoid as sa
from sprayavoid.app.run import run_scenario
from sprayavoid.control.guidance import PH_TRACK
from sprayavoid.messages import Perception, VelocityCommand
from sprayavoid.sim.policy import PolicyStep


@pytest.fixture(scope="module")
def seg1():
    return sa.load_scenario("paper/segment1", liquid=0.5, overrides={"time_limit_s": 60.0})


def test_stepping_by_hand_flies_exactly_what_run_flies(seg1):
    ref = run_scenario(seg1).result
    sim = sa.simulator(seg1)
    n = 0
    while sim.step():
        n += 1
    res = sim.result()
    assert n > 100
    assert np.array_equal(res.dense, ref.dense)
    assert list(res.ticks["state"]) == list(ref.ticks["state"])
    assert (res.status, res.reason) == (ref.status, ref.reason)


def test_reset_starts_the_same_flight_again(seg1):
    sim = sa.simulator(seg1)
    for _ in range(80):
        sim.step()
    first = sim.observation.nav.copy()
    sim.reset()
    assert sim.t == 0.0 and sim.observation is None
    for _ in range(80):
        sim.step()
    assert np.array_equal(sim.observation.nav, first)


class Recorder:
    """A policy that lets the guidance fly but holds still once it has seen any radar target."""

    def __init__(self):
        self.calls: list[Perception] = []
        self.holding = False

    @property
    def engaged(self) -> bool:
        return self.holding

    @property
    def state(self) -> str:
        return "hold" if self.holding else "fly"

    def avoided(self):
        return None

    def act(self, perception: Perception) -> PolicyStep:
        self.calls.append(perception)
        if perception.radar is not None and perception.radar.targets:
            self.holding = True
        return PolicyStep(VelocityCommand(0.0, 0.0) if self.holding else None)


def test_a_policy_of_ones_own_is_flown_and_sees_only_sensors_and_estimates(seg1):
    pol = Recorder()
    sim = sa.simulator(seg1, policy=pol)
    phases = []
    while sim.step() and sim.t < 45.0:
        phases.append((sim.observation.phase, sim.observation.perception is not None))
    assert pol.calls and pol.holding
    # shown a perception exactly on the spray legs' track phase, or while it is engaged
    assert all(shown == (phase == PH_TRACK or pol.holding) for phase, shown in phases[-50:])
    assert all(isinstance(p, Perception) for p in pol.calls)
    # it held the vehicle: nearly still at the end, and its state is in the tick log
    nav = sim.observation.nav
    assert np.hypot(nav[3], nav[4]) < 0.3
    states = set(sim.result().ticks["state"])
    assert {"fly", "hold"} <= states


def test_shield_only_policy_stops_in_front_of_the_pole_and_ends_blocked():
    """The PX4-like baseline: no manoeuvre, the shield brakes and holds; a clean stop, no contact."""
    res = sa.run(sa.load_scenario("paper/segment1", liquid=0.5, overrides={"time_limit_s": 120.0}),
                 policy=sa.ShieldOnly())
    s = res.summary
    assert s.status == sa.ExitStatus.BLOCKED
    assert s.collisions == 0
    assert "collision shield" in s.reason
    assert res.outcome.summary["shield_interventions"] >= 1
    assert set(res.ticks.column("state").to_pylist()) == {"q0"}


def test_result_of_a_stepped_simulator_has_the_summary(seg1):
    sim = sa.simulator(seg1)
    while sim.step():
        pass
    res = sa.result_of(sim)
    assert res.summary.status == sa.ExitStatus(sim.status)
    assert res.ticks.num_rows == len(sim.rows)


def test_the_shield_keeps_its_margin_except_from_the_obstacle_being_avoided(seg1):
    """The shield keeps shield_clearance_fraction · d_s (1.1 by default) from what is remembered;
    from the obstacle the machine avoids only d_s, the clearance its manoeuvre is planned at."""
    from types import SimpleNamespace

    from sprayavoid.sim.shield_input import shield_input

    sim = sa.simulator(seg1)
    d_s = sim.d_s
    assert sim._d_shield == pytest.approx(1.1 * d_s)
    checked = 0
    while checked < 20:
        avoided = sim.policy.avoided()  # what the tick's shield rows are built with
        assert sim.step()
        if avoided is None or not np.any(sim._disc_keys == avoided[3]):
            continue
        nav = sim.observation.nav
        # the same rows with nothing being avoided: every row keeps the margin
        nobody = SimpleNamespace(engaged=sim.policy.engaged, state=sim.policy.state, avoided=lambda: None)
        full, keys, _ = shield_input(sim.omem, nav, sim._d_shield, d_s, nobody, sim._walls,
                                     sim.flight.shield_reach_m(sim.tick_dt))
        flown = sim.flight.shield_obstacles
        mine = keys == avoided[3]
        assert np.array_equal(keys, sim._disc_keys)
        assert np.allclose(flown[mine, 2], full[mine, 2] - 0.1 * d_s)
        assert np.array_equal(flown[~mine], full[~mine])
        checked += 1
    assert checked == 20


def test_a_vehicle_held_still_gets_d_s_back_from_the_margin():
    """Held still by the shield for MARGIN_RELAX_AFTER_S, the shield keeps d_s instead of its
    margin for MARGIN_RELAX_FOR_S (the margin stands for what is not seen yet; it must not be
    what holds a vehicle between obstacles it could pass at d_s)."""
    from sprayavoid.sim.loop_config import MARGIN_RELAX_AFTER_S, MARGIN_RELAX_FOR_S
    from sprayavoid.sim.shield_input import shield_input

    sc = sa.load_scenario("paper/segment1", liquid=0.5, overrides={"time_limit_s": 120.0})
    sim = sa.simulator(sc, policy=sa.ShieldOnly())

    def rows_with(keep):
        nav = sim.observation.nav
        return shield_input(sim.omem, nav, keep, sim.d_s, sim.policy, sim._walls, sim.flight.shield_reach_m(sim.tick_dt))[0]

    margin_seen = False
    while sim.held_s < MARGIN_RELAX_AFTER_S:
        assert sim.step()
        if len(sim.flight.shield_obstacles):
            assert np.array_equal(sim.flight.shield_obstacles, rows_with(sim._d_shield))
            margin_seen = True
    assert margin_seen
    t_held = sim.t
    assert sim.step()
    assert sim._relaxed_until == pytest.approx(t_held + MARGIN_RELAX_FOR_S)
    assert np.array_equal(sim.flight.shield_obstacles, rows_with(sim.d_s))
    assert not np.array_equal(rows_with(sim.d_s), rows_with(sim._d_shield))
