"""Avoidance policies: who commands the vehicle when an obstacle is in the way.

The closed loop (:class:`~sprayavoid.sim.loop.Simulator`) hands a policy one
:class:`~sprayavoid.messages.Perception` per tick — the sensors as the obstacle memory confirms
them and the navigation estimate, never the world's truth — and flies what it answers: a
heading-frame velocity command, or ``None`` to let the mission guidance fly the leg. The
collision shield limits either inside the compiled core, whatever the policy.

- :class:`PaperMachine` is the paper's 11-state machine (:func:`sprayavoid.avoidance.machine.step`),
  the default.
- :class:`ShieldOnly` never commands: the guidance flies the line and only the shield acts, which
  brakes in front of an obstacle and holds (like PX4's collision prevention, which stops rather
  than goes around); a line through an obstacle then ends ``blocked``. A baseline to compare with.

A policy of your own implements :class:`AvoidancePolicy`: ``act`` and ``engaged``.

>>> from sprayavoid.avoidance.config import AvoidanceConfig
>>> from sprayavoid.vehicle.params import default_vehicle
>>> p = PaperMachine(AvoidanceConfig.from_vehicle(default_vehicle()))
>>> p.engaged, p.state
(False, 'q0')
>>> ShieldOnly().engaged
False
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..avoidance.config import AvoidanceConfig
from ..avoidance.machine import initial_memory, step
from ..frozen import fast_init
from ..messages import Perception, VelocityCommand


@fast_init
@dataclass(frozen=True)
class PolicyStep:
    """What a policy answers at one tick.

    Attributes
    ----------
    command: heading-frame velocity command (forward, lateral), m/s; None: the mission
        guidance flies (the paper's q0)
    transition: the state change of this tick as a transitions-log entry (``t``, ``from``, ``to``,
        ``name``, ``events``), or None
    """

    command: VelocityCommand | None
    transition: dict | None = None


@fast_init
@dataclass(frozen=True)
class Observation:
    """What the loop knows at one tick, before the policy acts (never the world's truth).

    Attributes
    ----------
    t_s: time, s
    nav: navigation estimate of the drone centre [x, y, z, vx, vy, vz, qw, qx, qy, qz, p, q, r]
    phase, leg: the mission guidance's phase (``PH_*``) and leg index
    perception: what the avoidance policy is shown (None when the policy is not stepped this
        tick: avoidance off, or off a spray leg and not engaged)
    """

    t_s: float
    nav: np.ndarray
    phase: int
    leg: int
    perception: Perception | None


class AvoidancePolicy(Protocol):
    """The interface the loop flies: ``act`` once per tick on a spray leg (and in every phase
    while ``engaged``); ``state`` and ``avoided()`` are logged every tick."""

    @property
    def engaged(self) -> bool:
        """True in the middle of a manoeuvre: the loop steps the policy in every phase."""
        ...

    @property
    def state(self) -> str:
        """The policy's state label for the tick log (``"q0"`` … ``"q10"`` for the paper's machine)."""
        ...

    def avoided(self) -> tuple[float, float, float, int] | None:
        """(forward, lateral, far forward, track id) of the obstacle being avoided, heading frame,
        m; None when none."""
        ...

    def act(self, perception: Perception) -> PolicyStep:
        """The command for this tick."""
        ...


class PaperMachine:
    """The paper's avoidance state machine as a policy (the loop's default)."""

    def __init__(self, config: AvoidanceConfig):
        self.config = config
        self.memory = initial_memory()

    @property
    def state(self) -> str:
        return self.memory.state

    @property
    def engaged(self) -> bool:
        return self.memory.state != "q0"

    def act(self, perception: Perception) -> PolicyStep:
        prev = self.memory.state
        self.memory, decision = step(self.memory, perception, self.config)
        transition = None
        if decision.transition is not None or decision.state != prev:
            transition = {"t": perception.t_s, "from": prev, "to": decision.state, "name": decision.transition,
                          "events": list(decision.events)}
        return PolicyStep(decision.command, transition)

    def avoided(self) -> tuple[float, float, float, int] | None:
        """The obstacle being avoided (None in q0 or before one is selected)."""
        m = self.memory
        if not (m.avoided and m.state != "q0"):
            return None
        return (m.avoided_forward_m, m.avoided_lateral_m, m.avoided_far_m, m.avoided_id)


class ShieldOnly:
    """No avoidance manoeuvre: the guidance flies the line, the collision shield alone brakes."""

    engaged = False
    state = "q0"

    def avoided(self) -> None:
        return None

    def act(self, perception: Perception) -> PolicyStep:
        return PolicyStep(None)
