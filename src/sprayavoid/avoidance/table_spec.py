"""The avoidance machine's vocabulary: its states and the type of a transition row.

:data:`STATES` (q0..q10, docs/method.md §6.3) with their meanings and commands, the state sets
the machine and the safety layer use, and :class:`Transition`, one row of the table that
:mod:`sprayavoid.avoidance.table` builds from the guards (:mod:`~sprayavoid.avoidance.guards`)
and actions (:mod:`~sprayavoid.avoidance.actions`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    from .config import AvoidanceConfig
    from .machine_state import Memory, Observation

CommandKind = Literal["mission", "forward", "right", "left", "previous", "hover"]
Guard = Callable[["Memory", "Observation", "AvoidanceConfig"], bool]
Action = Callable[["Memory", "Observation", "AvoidanceConfig"], "Memory"]

COMMAND_TEXT: dict[str, str] = {
    "mission": "mission guidance",
    "forward": "(v_A, 0)",
    "right": "(0, −v_A)",
    "left": "(0, +v_A)",
    "previous": "previous lateral",
    "hover": "(0, 0) hover",
}


@dataclass(frozen=True)
class StateSpec:
    """One state: name, meaning, the command it issues while active, and whether it is instantaneous."""

    name: str
    meaning: str
    command_kind: CommandKind
    transient: bool = False


STATES: tuple[StateSpec, ...] = (
    StateSpec("q0", "follow the reference path", "mission"),
    StateSpec("q1", "slow down to v_A", "forward"),
    StateSpec("q2", "decide the side (instantaneous; hovers only when the safety layer holds it)", "hover", transient=True),
    StateSpec("q3", "fly right, lateral timer counts up", "right"),
    StateSpec("q4", "fly left, lateral timer counts up", "left"),
    StateSpec("q5", "keep the lateral velocity for t_TR, lateral timer counts up", "previous"),
    StateSpec("q6", "pass, obstacle on the left", "forward"),
    StateSpec("q7", "pass, obstacle on the right", "forward"),
    StateSpec("q8", "keep the forward velocity for t_TR", "forward"),
    StateSpec("q9", "return left, lateral timer counts down", "left"),
    StateSpec("q10", "return right, lateral timer counts down", "right"),
)
STATE_NAMES: tuple[str, ...] = tuple(s.name for s in STATES)
STATE_BY_NAME: dict[str, StateSpec] = {s.name: s for s in STATES}
AVOIDING_STATES = frozenset(STATE_NAMES[1:])
"""States of an ongoing avoidance (touched flags accumulate, v_A is frozen)."""
MANOEUVRE_STATES = frozenset(("q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10"))
"""q3–q10: where the safety layer watches for a new close threat."""
RETURN_STATES = frozenset(("q9", "q10"))
"""q9–q10: the return to the line, behind the obstacle passed — where its unseen side is."""


@dataclass(frozen=True)
class Transition:
    """One row of the transition table.

    Attributes
    ----------
    name: unique name, logged in :attr:`sprayavoid.messages.Decision.events`
    source: state the row belongs to
    guard: ``guard(memory, observation, config) -> bool``; its docstring's first line is the
        printed condition
    target: state after the row fires (equal to ``source`` for the safety layer's holds)
    command_kind: command issued when the row fires (normally the target's own command)
    action: optional ``action(memory, observation, config) -> memory`` applied when it fires
    layer: ``"paper"`` (the docs/method.md §6.3 table), ``"safety"`` (safety layer, off for strict-paper
        runs) or ``"recovery"`` (the ``position`` recovery mode)
    """

    name: str
    source: str
    guard: Guard
    target: str
    command_kind: CommandKind
    action: Action | None = None
    layer: Literal["paper", "safety", "recovery"] = "paper"

    @property
    def condition(self) -> str:
        """The guard's condition in words (its docstring's first line)."""
        doc = (self.guard.__doc__ or self.guard.__name__).strip()
        return doc.splitlines()[0].strip().rstrip(".")
