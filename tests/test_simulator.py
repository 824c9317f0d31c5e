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
