"""A spray mission: waypoints, mission speed, swath width and takeoff hold (docs/method.md §8).

Conventions (shared with the guidance in :mod:`sprayavoid.control.guidance`):

- ``waypoints`` is an (N ≥ 2, 3) array in the world frame (ENU, m).
- Waypoint 0 → 1 is the vertical takeoff climb: waypoint 1 is directly above waypoint 0.
  After the climb the vehicle holds for ``takeoff_hold_s`` before the main flight.
- Leg *k* (k = 1 … N−2) goes from waypoint *k* to waypoint *k+1*. It is flown at a fixed
  heading with the sprayer on, unless ``spray_legs`` marks it as a connection (a transit between
  the cells of a coverage route, flown with the sprayer off). ``spray_legs = None`` (the default)
  sprays every leg. A trajectory's ``leg`` column carries this *k*; 0 means the
  takeoff (climb and hold).
- The ideal length is the waypoint polyline's 3-D length, takeoff included (docs/method.md §9).

>>> m = Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], speed_mps=3.5, path_gap_m=3.0)
>>> m.ideal_length_m, len(m.legs), m.legs[0].index, m.altitude_m
(43.0, 1, 1, 3.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..control.phases import PH_ALIGN, PH_TRACK

#: guidance phases in which the sprayer is on (a leg's alignment and its track)
SPRAY_PHASES = (PH_ALIGN, PH_TRACK)


def sprayer_on(phase: int, leg: int, spray_legs: tuple[bool, ...] | None) -> bool:
    """The sprayer rule: on in the alignment and track phases of a leg that sprays (every leg, or
    those flagged in ``spray_legs``, one flag per leg 1 … N−2); off in the takeoff, the climb and
    after the last leg. :func:`sprayer_on_log` applies it to a whole log."""
    return phase in SPRAY_PHASES and leg >= 1 and (spray_legs is None or spray_legs[leg - 1])


def leg_flag_table(flags) -> np.ndarray:
    """The lookup table of :func:`leg_flag_mask`: False (takeoff), one flag per leg, False (past
    the last leg)."""
    return np.concatenate(([False], np.asarray(flags, dtype=bool), [False]))


def leg_flag_mask(leg: np.ndarray, flags, table: np.ndarray | None = None) -> np.ndarray:
    """Each log row's leg flag: ``flags`` (one per leg 1 … N) looked up by the ``leg`` column;
    the takeoff (0) and anything past the last leg are False. ``table``: ``leg_flag_table(flags)``
    when the caller keeps it."""
    table = leg_flag_table(flags) if table is None else table
    return table[np.minimum(np.maximum(np.asarray(leg, dtype=np.int64), 0), len(table) - 1)]


def sprayer_on_log(phase: np.ndarray, leg: np.ndarray, flags, table: np.ndarray | None = None) -> np.ndarray:
    """:func:`sprayer_on` over a log's ``phase`` and ``leg`` columns, with one flag per leg
    (``table``: ``leg_flag_table(flags)`` when the caller keeps it)."""
    phase = np.asarray(phase)
    return ((phase == SPRAY_PHASES[0]) | (phase == SPRAY_PHASES[1])) & leg_flag_mask(leg, flags, table)

#: Waypoint 1 must be within this horizontal distance of waypoint 0 (vertical takeoff), m.
TAKEOFF_XY_TOLERANCE_M = 1e-6
#: A leg after the takeoff must move at least this far horizontally (it has a heading), m.
MIN_LEG_HORIZONTAL_M = 1e-3


@dataclass(frozen=True)
class Leg:
    """One leg after the takeoff: waypoint ``index`` → ``index + 1``, flown at fixed heading.

    Attributes
    ----------
    index: k, the index of the leg's start waypoint (1 for the first leg after takeoff)
    start: start point (x, y, z), m
    end: end point (x, y, z), m
    """

    index: int
    start: tuple[float, float, float]
    end: tuple[float, float, float]

    @property
    def length_m(self) -> float:
        """3-D length, m."""
        return math.dist(self.start, self.end)

    @property
    def horizontal_length_m(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction_xy(self) -> tuple[float, float]:
        """Unit horizontal direction of travel."""
        h = self.horizontal_length_m
        return ((self.end[0] - self.start[0]) / h, (self.end[1] - self.start[1]) / h)

    @property
    def heading_rad(self) -> float:
        """Heading of the leg: angle of the direction of travel from world x, counter-clockwise, rad."""
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    def along_track(self, xy: np.ndarray) -> np.ndarray:
        """Along-track progress of horizontal points ``xy`` (…, 2) from the leg start, m."""
        ux, uy = self.direction_xy
        p = np.asarray(xy, dtype=float)
        return (p[..., 0] - self.start[0]) * ux + (p[..., 1] - self.start[1]) * uy

    def cross_track(self, xy: np.ndarray) -> np.ndarray:
        """Signed horizontal distance of points ``xy`` (…, 2) from the leg line, positive left, m."""
        ux, uy = self.direction_xy
        p = np.asarray(xy, dtype=float)
        return -(p[..., 0] - self.start[0]) * uy + (p[..., 1] - self.start[1]) * ux

    def reference_z(self, xy: np.ndarray) -> np.ndarray:
        """Reference altitude at the along-track position of ``xy``: linear from start to end, m."""
        s = np.clip(self.along_track(xy) / self.horizontal_length_m, 0.0, 1.0)
        return self.start[2] + s * (self.end[2] - self.start[2])


@dataclass(frozen=True, eq=False)
class Mission:
    """An ordered waypoint list with the speed, swath and takeoff hold it is flown with.

    Parameters
    ----------
    waypoints: (N ≥ 2, 3) world ENU, m; stored as a read-only float array
    speed_mps: v_D, the mission speed along the legs, m/s
    path_gap_m: L_SP, the swath width (= the boustrophedon path gap), m
    takeoff_hold_s: hold after the takeoff climb before the main flight, s (paper: 5 s)
    spray_legs: one flag per leg (N − 2 of them), True where the sprayer is on; None: all on
    keep_out: keep-out zones (shapely polygons) inside the field: never part of the ideal region

    Raises
    ------
    ValueError
        On a malformed mission (fewer than 2 waypoints, non-finite values, a takeoff that is
        not vertical, a leg without horizontal extent, non-positive speed or gap). Scenario
        files report the same problems as :class:`~sprayavoid.errors.ConfigError` first.
    """

    waypoints: np.ndarray
    speed_mps: float
    path_gap_m: float
    takeoff_hold_s: float = 5.0
    spray_legs: tuple[bool, ...] | None = None
    keep_out: tuple[Any, ...] = ()
    _legs: tuple[Leg, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints, dtype=float, copy=True)
        if wp.ndim != 2 or wp.shape[1] != 3:
            raise ValueError(f"waypoints must be an (N, 3) array, got shape {wp.shape}")
        if wp.shape[0] < 2:
            raise ValueError(f"a mission needs at least 2 waypoints (takeoff point and the point above it), got {wp.shape[0]}")
        if not np.all(np.isfinite(wp)):
            raise ValueError("waypoints must be finite")
        if math.hypot(*(wp[1, :2] - wp[0, :2])) > TAKEOFF_XY_TOLERANCE_M:
            raise ValueError("waypoint 1 must be directly above waypoint 0 (the takeoff climb is vertical)")
        if not wp[1, 2] > wp[0, 2]:
            raise ValueError("waypoint 1 must be above waypoint 0 (the takeoff climbs)")
        for k in range(1, wp.shape[0] - 1):
            if math.hypot(*(wp[k + 1, :2] - wp[k, :2])) < MIN_LEG_HORIZONTAL_M:
                raise ValueError(f"leg {k} (waypoint {k} → {k + 1}) has no horizontal extent")
        if not (math.isfinite(self.speed_mps) and self.speed_mps > 0.0):
            raise ValueError(f"speed_mps must be > 0, got {self.speed_mps}")
        if not (math.isfinite(self.path_gap_m) and self.path_gap_m > 0.0):
            raise ValueError(f"path_gap_m must be > 0, got {self.path_gap_m}")
        if not (math.isfinite(self.takeoff_hold_s) and self.takeoff_hold_s >= 0.0):
            raise ValueError(f"takeoff_hold_s must be >= 0, got {self.takeoff_hold_s}")
        if self.spray_legs is not None:
            flags = tuple(bool(f) for f in self.spray_legs)
            if len(flags) != wp.shape[0] - 2:
                raise ValueError(f"spray_legs needs one flag per leg ({wp.shape[0] - 2}), got {len(flags)}")
            object.__setattr__(self, "spray_legs", flags)
        object.__setattr__(self, "keep_out", tuple(self.keep_out))
        wp.flags.writeable = False
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "speed_mps", float(self.speed_mps))
        object.__setattr__(self, "path_gap_m", float(self.path_gap_m))
        object.__setattr__(self, "takeoff_hold_s", float(self.takeoff_hold_s))
        legs = tuple(
            Leg(k, tuple(float(v) for v in wp[k]), tuple(float(v) for v in wp[k + 1]))  # type: ignore[arg-type]
            for k in range(1, wp.shape[0] - 1)
        )
        object.__setattr__(self, "_legs", legs)

    # --- structure ----------------------------------------------------------------------
    @property
    def n_waypoints(self) -> int:
        return int(self.waypoints.shape[0])

    @property
    def takeoff(self) -> tuple[np.ndarray, np.ndarray]:
        """(ground point, point above it at the first altitude): the vertical climb."""
        return self.waypoints[0], self.waypoints[1]

    @property
    def altitude_m(self) -> float:
        """The takeoff climb's target altitude (waypoint 1's z), m."""
        return float(self.waypoints[1, 2])

    @property
    def legs(self) -> tuple[Leg, ...]:
        """The legs after the takeoff, in flight order; ``legs[i].index == i + 1``."""
        return self._legs

    def leg(self, index: int) -> Leg:
        """The leg that starts at waypoint ``index`` (1 … N−2)."""
        if not 1 <= index <= len(self._legs):
            raise IndexError(f"leg index {index} outside 1..{len(self._legs)}")
        return self._legs[index - 1]

    def sprays(self, index: int) -> bool:
        """Whether the sprayer is on along leg ``index`` (1 … N−2); the takeoff (0) never sprays."""
        return 1 <= index <= len(self._legs) and (self.spray_legs is None or self.spray_legs[index - 1])

    def spraying(self, phase: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """The sprayer rule over a flight log: :func:`sprayer_on` for arrays of the guidance's
        ``phase`` and ``leg`` columns."""
        return sprayer_on_log(phase, leg, self._leg_flags())

    def spray_mask(self, leg: np.ndarray) -> np.ndarray:
        """:meth:`sprays` for an array of leg indices (a trajectory's ``leg`` column)."""
        return leg_flag_mask(leg, self._leg_flags())

    def _leg_flags(self) -> tuple[bool, ...]:
        return (True,) * len(self._legs) if self.spray_legs is None else tuple(self.spray_legs)

    @property
    def spray_runs_xy(self) -> list[np.ndarray]:
        """Horizontal polylines of the runs of consecutive spraying legs, each (n ≥ 2, 2), m."""
        xy = self.waypoints[:, :2]
        if self.spray_legs is None:
            return [np.array(xy[1:])] if self._legs else []
        runs: list[np.ndarray] = []
        start = None
        for k, on in enumerate((*self.spray_legs, False), start=1):
            if on and start is None:
                start = k
            elif not on and start is not None:
                runs.append(np.array(xy[start : k + 1]))
                start = None
        return runs

    @property
    def spray_path_xy(self) -> np.ndarray:
        """Horizontal polyline of the legs (waypoints 1 … N−1), (N−1, 2), m: the ideal spray path."""
        return np.array(self.waypoints[1:, :2])

    # --- ideal figures (docs/method.md §9) ----------------------------------------------
    @property
    def ideal_length_m(self) -> float:
        """3-D length of the waypoint polyline, takeoff included, m."""
        return float(np.sum(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)))

    @property
    def legs_length_m(self) -> float:
        """Length of the legs only (the sprayed part of the ideal path), m."""
        return float(sum(leg.length_m for leg in self._legs))

    def to_dict(self) -> dict:
        """JSON-friendly description (for summaries)."""
        out = {
            "waypoints_m": self.waypoints.tolist(),
            "speed_mps": self.speed_mps,
            "path_gap_m": self.path_gap_m,
            "takeoff_hold_s": self.takeoff_hold_s,
            "ideal_length_m": self.ideal_length_m,
        }
        if self.spray_legs is not None:
            out["spray_legs"] = list(self.spray_legs)
        if self.keep_out:
            out["keep_out_m"] = [[list(p) for p in list(z.exterior.coords)[:-1]] for z in self.keep_out]
        return out
