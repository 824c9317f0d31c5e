"""Typed results of one run: the :class:`Summary` of ``summary.json`` and its :class:`ExitStatus`.

``summary.json`` stays the file format (a flat JSON object, :mod:`sprayavoid.metrics.summary`
lists its measured keys); :class:`Summary` is the same content with names and types for Python
users: ``Summary.from_dict(d).to_dict() == d`` for every summary a run writes.

>>> s = Summary.from_dict({"status": "completed", "reason": "all legs flown", "coverage_pct": 98.4})
>>> s.status is ExitStatus.COMPLETED, s.ok, s.coverage_pct
(True, True, 98.4)
>>> s.to_dict()["status"]
'completed'
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class ExitStatus(StrEnum):
    """How a run ended (``summary.json`` ``status``)."""

    COMPLETED = "completed"  #: every leg flown
    COLLISION = "collision"  #: a body part touched an obstacle
    BLOCKED = "blocked"  #: the safety layers found no safe way on (the reason says where)
    TIMEOUT = "timeout"  #: the scenario's ``time_limit_s`` was reached
    DIVERGED = "diverged"  #: the simulation left its valid range (NaN, ground, runaway attitude)


@dataclass(frozen=True)
class TransitionEvent:
    """One step of the avoidance machine that changed its state or fired a transition."""

    t_s: float  #: time of the tick, s
    from_state: str  #: state before the step, "q0" … "q10"
    to_state: str  #: state after it
    name: str | None  #: the last transition fired (None: a state change without a named row)
    events: tuple[str, ...] = ()  #: every transition fired in that step, in order

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> TransitionEvent:
        """From the loop's record (``t``, ``from``, ``to``, ``name``, ``events``)."""
        return cls(float(d.get("t", 0.0)), str(d.get("from", "q0")), str(d["to"]), d.get("name"),
                   tuple(d.get("events") or ()))

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t_s, "from": self.from_state, "to": self.to_state, "name": self.name,
                "events": list(self.events)}


def event_source(event: str) -> str | None:
    """The state a transition belongs to, from the transition table (``"q2_clear_go_right"`` →
    ``"q2"``), or None for a name that is not a transition."""
    from .avoidance.table import TRANSITIONS

    sources = _SOURCES or _SOURCES.update({r.name: r.source for r in TRANSITIONS}) or _SOURCES
    return sources.get(event)


_SOURCES: dict[str, str] = {}


def state_sequence(transitions: Iterable[TransitionEvent | Mapping[str, Any]], initial: str = "q0") -> list[str]:
    """Every state a run visited, in order, instantaneous ones (q2) included; repeats collapsed.

    The loop records one transition per tick at which the machine changed state. q2 (decide the
    side) is instantaneous: it never appears as a tick's state, only among the events of the
    q1 → q3/q4 step; each event is a row of the transition table, whose source state it names.
    Without transitions the sequence is ``[initial]``.

    >>> trs = [
    ...     {"t": 10.2, "from": "q0", "to": "q1", "events": ["q0_threat_in_range"]},
    ...     {"t": 10.4, "from": "q1", "to": "q3", "events": ["q1_threat_within_s1", "q2_clear_go_right"]},
    ... ]
    >>> state_sequence(trs)
    ['q0', 'q1', 'q2', 'q3']
    """
    seq: list[str] = []
    for tr in transitions:
        ev = tr if isinstance(tr, TransitionEvent) else TransitionEvent.from_dict(tr)
        if not seq:
            seq.append(ev.from_state)
        for name in ev.events:
            src = event_source(name)
            if src is not None and src != seq[-1]:
                seq.append(src)
        if ev.to_state != seq[-1]:
            seq.append(ev.to_state)
    return seq or [initial]


@dataclass(frozen=True)
class Summary:
    """The figures of one run (the content of ``summary.json``), SI units.

    The fields below are the ones every run has (None where a figure does not apply, e.g. no
    obstacles); keys a run adds beyond them (the resolved scenario, timing) stay in ``extra``.
    """

    status: ExitStatus  #: how the run ended
    reason: str = ""  #: why, in words
    mission_time_s: float | None = None  #: takeoff to the end of the last leg, s (completed runs)
    actual_length_m: float | None = None  #: 3-D length flown, m
    ideal_length_m: float | None = None  #: waypoint polyline length, m
    increased_length_m: float | None = None  #: actual − ideal, m
    coverage_pct: float | None = None  #: A_CP (Eq 31), %
    coverage_area_m2: float | None = None  #: A_C, m²
    ideal_area_m2: float | None = None  #: A_CI (Eq 30), m²
    avg_z_fall_cm: float | None = None  #: mean altitude loss while spraying, cm
    max_z_fall_cm: float | None = None  #: largest altitude loss while spraying, cm
    y_max_move_cm: float | None = None  #: largest cross-track offset, cm
    roll_max_pos_deg: float | None = None  #: largest positive roll, deg
    roll_max_neg_deg: float | None = None  #: largest negative roll (magnitude), deg
    min_clearance_m: float | None = None  #: smallest centre-to-obstacle distance, m
    collisions: int = 0  #: contact episodes
    safe_distance_shortfall_m: float | None = None  #: max(0, d_s − min clearance), m
    avoidances: int = 0  #: avoidances flown
    avoidance_sides: tuple[str, ...] = ()  #: "left" / "right" per avoidance
    contact_part: str | None = None  #: body part at the first contact
    contact_obstacle: str | int | None = None  #: obstacle at the first contact
    min_body_clearance_m: float | None = None  #: smallest whole-body distance to an obstacle, m
    min_body_clearance_part: str | None = None  #: body part at that distance
    min_body_clearance_obstacle: str | int | None = None  #: obstacle at that distance
    min_clearance_obstacle: str | int | None = None  #: obstacle at min_clearance_m
    shield_interventions: int = 0  #: episodes in which the collision shield limited the request
    shield_active_s: float = 0.0  #: time the shield was limiting, s
    joins_planned: int = 0  #: joins planned around remembered obstacles
    leg_starts_moved: int = 0  #: leg starts moved out of an obstacle's safe distance
    legs_skipped: int = 0  #: legs lying wholly within obstacles' safe distance
    leg_ends_given_up: int = 0  #: legs ended early: their end lay within a remembered obstacle's clearance
    flown_over: tuple[Mapping[str, Any], ...] = ()  #: obstacles judged lower than the body
    sim_time_s: float = 0.0  #: simulated time, s
    wall_time_s: float = 0.0  #: wall-clock time of the flight, s
    transitions: tuple[TransitionEvent, ...] = ()  #: the avoidance machine's steps
    extra: Mapping[str, Any] = field(default_factory=dict)  #: every other key of the summary

    @property
    def ok(self) -> bool:
        """Completed without a collision."""
        return self.status is ExitStatus.COMPLETED and self.collisions == 0

    def state_sequence(self) -> list[str]:
        """The avoidance states visited, in order (:func:`state_sequence`)."""
        return state_sequence(list(self.transitions))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Summary:
        """The summary of a ``summary.json`` object (unknown keys go to ``extra``)."""
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        kw: dict[str, Any] = {k: d[k] for k in names if k in d}
        kw["status"] = ExitStatus(d["status"])
        for k in ("avoidance_sides", "flown_over"):
            if k in kw:
                kw[k] = tuple(kw[k] or ())
        if "transitions" in kw:
            kw["transitions"] = tuple(TransitionEvent.from_dict(t) for t in kw["transitions"] or ())
        for k in ("collisions", "avoidances", "shield_interventions", "joins_planned", "leg_starts_moved",
                  "legs_skipped", "leg_ends_given_up"):
            if kw.get(k) is None:
                kw.pop(k, None)
        kw["extra"] = {k: v for k, v in d.items() if k not in names}
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` object: the given keys in the file's order, plain JSON types."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            if f.name == "extra":
                continue
            v = getattr(self, f.name)
            if f.name == "status":
                v = v.value
            elif f.name == "transitions":
                v = [t.to_dict() for t in v]
            elif f.name in ("avoidance_sides", "flown_over"):
                v = list(v)
            out[f.name] = v
        out.update(self.extra)
        return out
