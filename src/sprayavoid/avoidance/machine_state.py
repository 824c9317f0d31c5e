"""The avoidance machine's state between steps (:class:`Memory`) and what one step observes
(:class:`Observation`), shared by the step (:mod:`.machine`) and its transition table
(:mod:`.table`), whose guards and actions read them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..frozen import fast_init
from ..messages import RadarTarget, RememberedObstacle

__all__ = ["Memory", "Observation", "initial_memory"]

_INF = math.inf
_NO_HITS = (False, False, False, False)


@fast_init
@dataclass(frozen=True, slots=True)
class Memory:
    """Everything the machine remembers between steps.

    Attributes
    ----------
    state: current state, ``"q0"`` .. ``"q10"``
    right: side of the current avoidance: True = right (q3), False = left (q4)
    offset_s: signed lateral timer, s: the time integral of the lateral command's direction
        (+1 left, −1 right) during q3/q4/q5/q9/q10, so v_A · offset_s is the commanded lateral
        displacement from the leg line. The paper's unsigned timer is :attr:`lateral_timer_s`.
    state_time_s: time spent in the current state (q5/q8 phase timer, q2 settle timer), s
    touched: S1..S4 touched flags (read < max during the current avoidance)
    v_a_mps: v_A frozen at q1 entry, m/s
    t_tr_s: t_TR (Eq 29) for that v_A, s
    avoided: an obstacle has been selected (at q2)
    avoided_id: its radar track id (−1: none given by the radar)
    avoided_lateral_m, avoided_forward_m: its latest radar reading d_b, d_c, m
    known_ids: track ids of every obstacle handled in this avoidance (not "new" threats)
    safety_stop: in q2 because the safety layer stopped the vehicle
    hover: the last decision commanded a hover (timers of the manoeuvre do not advance)
    last_t_s: time of the last step, s (None before the first)
    last_data_t_s: time of the last radar or laser data, s
    raw_hits: S1..S4 returned less than max at the last step (unconfirmed; see the safety layer's
        laser confirmation in :func:`step`)
    avoided_far_m: the avoided obstacle's farthest-forward known extent from the drone centre
        (its remembered outline, not only its nearest return; dead-reckoned when not seen), m
    """

    state: str = "q0"
    right: bool = True
    offset_s: float = 0.0
    state_time_s: float = 0.0
    touched: tuple[bool, bool, bool, bool] = _NO_HITS
    v_a_mps: float = 0.0
    t_tr_s: float = 0.0
    avoided: bool = False
    avoided_id: int = -1
    avoided_lateral_m: float = 0.0
    avoided_forward_m: float = 0.0
    known_ids: frozenset[int] = frozenset()
    safety_stop: bool = False
    hover: bool = False
    last_t_s: float | None = None
    last_data_t_s: float | None = None
    raw_hits: tuple[bool, bool, bool, bool] = _NO_HITS
    avoided_far_m: float = 0.0

    @property
    def lateral_timer_s(self) -> float:
        """The paper's lateral timer: counted up in q3/q4/q5, down in q9/q10, s."""
        return abs(self.offset_s)


class Observation:
    """Per-tick values derived from the perception (NaN readings already turned into "no data").

    Attributes
    ----------
    dt_s: time since the last step (≥ 0), s
    radar_ok: the radar frame is valid
    hit: S1..S4 returned less than max (a valid, finite reading; confirmed by the previous
        reading when the safety layer is on)
    raw_hit: S1..S4 returned less than max in this reading (unconfirmed)
    at_max: S1..S4 read exactly max (a valid reading with no return)
    d: S1..S4 readings with "no return or no data" as +inf, m
    nearest: nearest threat in the corridor, or None
    nearest_wide: in q1 with the safety layer, the nearest target in the corridor widened by
        ``AvoidanceConfig.corridor_hysteresis_m`` (the threat is not lost at the corridor's edge); else ``nearest``
    assoc: the avoided obstacle in this scan, or None
    avoided_lost: the radar's scan is valid and does not contain the avoided obstacle
    new_threat: nearest new threat with d0 < d_S1 while in q3–q10 (safety layer), or None
    data_lost: no radar or laser data for longer than the sensor-loss timeout
    cross_track_m: cross-track error (NaN: no data), m
    v_lat_mps: lateral speed estimate (NaN: no data), m/s
    v_along_mps: forward speed estimate along the leg (NaN: no data), m/s
    level: liquid level clamped to [0, 1] (NaN: no data)
    v_d_mps: mission speed for d_SD, m/s
    avoided_extent: the obstacle memory's extent of the avoided obstacle, or None
    remembered: the obstacle memory's extents of every obstacle near the vehicle
    shield_held_s: how long the collision shield has held the vehicle nearly still, s
    """

    __slots__ = (
        "dt_s", "radar_ok", "hit", "raw_hit", "at_max", "d", "nearest", "assoc", "avoided_lost",
        "new_threat", "data_lost", "cross_track_m", "v_lat_mps", "v_along_mps", "level", "v_d_mps",
        "avoided_extent", "shield_held_s", "nearest_wide", "remembered",
    )  # fmt: skip

    def __init__(self) -> None:
        self.dt_s = 0.0
        self.radar_ok = False
        self.hit = _NO_HITS
        self.raw_hit = _NO_HITS
        self.at_max = _NO_HITS
        self.d = (_INF, _INF, _INF, _INF)
        self.nearest: RadarTarget | None = None
        self.assoc: RadarTarget | None = None
        self.avoided_lost = False
        self.new_threat: RadarTarget | None = None
        self.data_lost = False
        self.cross_track_m = math.nan
        self.v_lat_mps = math.nan
        self.v_along_mps = math.nan
        self.level = math.nan
        self.v_d_mps = 0.0
        self.avoided_extent: RememberedObstacle | None = None
        self.shield_held_s = 0.0
        self.nearest_wide: RadarTarget | None = None
        self.remembered: tuple[RememberedObstacle, ...] = ()


def initial_memory() -> Memory:
    """The machine's start: q0, nothing avoided, no time yet."""
    return Memory()
