"""What a flight of the closed loop produced (:class:`RunResult`) and the reports the loop
writes into it at the end: the spray record, the obstacles flown over, and the notes of a stop
reason (the obstacle nearest a blocked vehicle, a goal inside an obstacle's safe distance)."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..avoidance.memory import ObstacleMemory
from ..control.guidance import GS_SH_EPISODES, GS_SH_TIME
from ..world.world import World
from .core import L_LEG
from .flight import Flight
from .patch_phase import PatchPhase, SprayTracker


@dataclass
class RunResult:
    """What a run produced. ``status`` carries its own reason for stopping."""

    status: str
    reason: str
    ticks: Mapping[str, np.ndarray]
    dense: np.ndarray
    dense_columns: tuple[str, ...]
    transitions: list[dict] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    mission_time_s: float = float("nan")
    timing_s: dict[str, float] = field(default_factory=dict)
    shield: dict = field(default_factory=dict)
    flown_over: list[dict] = field(default_factory=list)
    spray: dict = field(default_factory=dict)  # pump per dense row, patch rows, live map, patch report


def spray_record(tracker: SprayTracker, patch: PatchPhase | None, flight: Flight, end_t: float) -> dict:
    """The pump per dense row, the patch rows, the sprayed region and the patch report."""
    dense = flight.log_array()
    if tracker.fed < len(dense) and tracker.width_m > 0.0:
        tracker.feed(dense)
    out: dict = {"pump": tracker.pump_flags() if tracker.width_m > 0.0 else None}
    if patch is not None:
        first = patch.first_leg
        out["patch_rows"] = (dense[:, L_LEG] >= first) if first >= 0 else np.zeros(len(dense), dtype=bool)
        out["missed_before"] = patch.missed_before if patch.started else None
        out["patch"] = patch.report(end_t, dense)
    return out


def nearest_name(world: World, position) -> str:
    """Name of the obstacle nearest to a position (for a ``blocked`` reason), or "nothing"."""
    if not world.obstacles:
        return "nothing"
    d = world.distances(np.asarray(position, dtype=float))
    k = int(np.argmin(d))
    ob = world.obstacles[k]
    return f"obstacle {k} ({getattr(ob, 'name', '') or type(ob).__name__}, {d[k]:.2f} m)"


def flown_over(omem: ObstacleMemory | None, world: World) -> list[dict]:
    """Obstacles the 3-D threat rule judged lower than the body (flown over on purpose)."""
    if omem is None:
        return []
    out = []
    for tr in omem.flown_over():
        if 0 <= tr.key < len(world.obstacles):
            out.append({"obstacle": tr.key, "top_bound_m": float(tr.top_hi_m)})
    return out


def goal_note(world: World, goal, nav: np.ndarray, d_s: float) -> str:
    """A note for the reason of a completed mission whose last waypoint lies within d_s of an
    obstacle: the vehicle avoided it and ended off the goal, which must not pass unsaid."""
    if not world.obstacles:
        return ""
    gap = world.distances(np.asarray(goal, dtype=float))
    k = int(np.argmin(gap))
    if not gap[k] < d_s:
        return ""
    name = world.obstacles[k].name or f"obstacle {k}"
    off = math.hypot(float(nav[0]) - float(goal[0]), float(nav[1]) - float(goal[1]))
    where = "inside" if gap[k] <= 0.0 else f"{gap[k]:.2f} m from"
    return f"; the last waypoint lies {where} {name!r} (within d_s = {d_s:g} m): the vehicle ended {off:.2f} m from it"


class TickColumns(Mapping):
    """The tick log's rows as named columns, each made into an array when it is first read (a
    batch run that keeps no tick log reads one or two of its forty columns; converting all of
    them cost ≈ 15 ms a mission, more than its coverage). Reads like the dict of arrays it
    stands for."""

    def __init__(self, names: Sequence[str], rows: Sequence[tuple]):
        self._names = tuple(names)
        self._index = {name: j for j, name in enumerate(self._names)}
        if len(self._index) != len(self._names):
            raise ValueError("tick column names must be unique")
        if any(len(r) != len(self._names) for r in rows):
            raise ValueError(f"every tick row must have {len(self._names)} values")
        self._rows = rows
        self._arrays: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        col = self._arrays.get(name)
        if col is None:
            j = self._index[name]  # KeyError for an unknown name, as a dict
            col = self._arrays[name] = np.array([r[j] for r in self._rows]) if self._rows else np.array(())
        return col

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"TickColumns({len(self._rows)} rows: {', '.join(self._names)})"


def gather(sim, tick_columns: tuple[str, ...]) -> RunResult:
    """The :class:`RunResult` of a :class:`~sprayavoid.sim.loop.Simulator`'s flight so far: its
    tick rows as named columns, the dense log, the transitions, timings and the reports."""
    flight, join = sim.flight, sim.join
    # a flight that may go on appends rows: its columns are those of the rows so far
    ticks = TickColumns(tick_columns, sim.rows if sim.stopped else list(sim.rows))
    mission_time = flight.t if sim.status == "completed" else float("nan")
    sensing, avoiding, physics = sim.timing
    # a stopped flight writes no more rows: its log is handed over as it is (a copy of a long
    # flight's log cost more than its metrics' coverage); one that may go on is copied
    dense = flight.log_array() if sim.stopped else flight.log_array().copy()
    return RunResult(
        status=sim.status, reason=sim.reason, ticks=ticks, dense=dense,
        dense_columns=flight.log_columns(), transitions=sim.transitions, sim_time_s=flight.t,
        wall_time_s=time.perf_counter() - sim.wall0, mission_time_s=mission_time,
        timing_s={"sensing": sensing, "avoidance": avoiding, "physics": physics},
        shield={
            "interventions": int(flight.gs[GS_SH_EPISODES]),
            "active_s": float(flight.gs[GS_SH_TIME]),
            "log": sim.shield_rows,
            "joins_planned": join.planned,
            "leg_starts_moved": join.moved,
            "legs_skipped": join.skipped,
            "leg_ends_given_up": join.ends_given_up,
        },
        flown_over=flown_over(sim.omem, sim.world),
        spray=spray_record(sim.tracker, sim.patch, flight, mission_time),
    )
