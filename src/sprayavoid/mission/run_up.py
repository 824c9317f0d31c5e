"""Run-ups outside the field: spray lines flown past their ends (``mission.boustrophedon.run_up``).

With a real sprayer every standing start is dry until the vehicle holds the pump's minimum speed
(:mod:`sprayavoid.sim.sprayer`); sprayer pilots therefore turn outside the field (headland
turns). :func:`run_up_route` moves the ends of a route's spray lines out along each line by the
run-up, and the connections with them: the vehicle then turns beyond the line's end and is at
speed, its pump on, where the line begins. The run-up's length comes from the vehicle
(:func:`sprayavoid.sim.run_up.dry_start_m`); which legs are lines, from the route
(:func:`line_legs`). An end is moved only as far as the moved line, the connection that now meets
it and the stretch in between stay clear of the ``forbidden`` region (keep-out zones grown by d_s,
for a field planned in cells) and no leg is left without length.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
import shapely.prepared
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

#: a leg shorter than this horizontally has no heading (sprayavoid.mission.waypoints), m
_MIN_LEG_M = 1e-3
#: run-ups tried at one end, as fractions of the full one, largest first
_TRIES = (1.0, 0.5, 0.25)


def line_legs(n_legs: int, spray_legs: Sequence[bool] | None) -> list[int]:
    """The legs (1 … n_legs) that are spray lines: with ``spray_legs`` (a coverage route in cells)
    those flagged, else the odd legs 1, 3, … of a plain boustrophedon (its connections spray too)."""
    if spray_legs is None:
        return list(range(1, n_legs + 1, 2))
    return [k for k in range(1, n_legs + 1) if spray_legs[k - 1]]


def run_up_route(waypoints, extension_m: float, lines: Sequence[int] | None = None,
                 forbidden: BaseGeometry | None = None) -> np.ndarray:
    """The route ``waypoints`` (N, 3; waypoint 0 the takeoff below waypoint 1) with each line of
    ``lines`` (leg k: waypoint k → k + 1; default the odd legs of a plain boustrophedon) flown up to
    ``extension_m`` past both of its ends; an end where the line goes on into the next (or comes
    from the previous) line stays. The takeoff moves with the first line's start. The legs spray
    as before, so the swath spills further past the field's edge (``sprayed_outside_m2``).

    >>> run_up_route([(0, 0, 0), (0, 0, 3), (10, 0, 3), (10, 3, 3), (0, 3, 3)], 1.5)[:, 0].tolist()
    [-1.5, -1.5, 11.5, 11.5, -1.5]
    """
    wp = np.array(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[0] < 3 or wp.shape[1] != 3:
        raise ValueError(f"a route needs (N >= 3, 3) waypoints, got shape {wp.shape}")
    if not extension_m >= 0.0:
        raise ValueError(f"extension_m must be >= 0, got {extension_m!r}")
    n_legs = len(wp) - 2
    lines = line_legs(n_legs, None) if lines is None else sorted(set(lines))
    is_line = set(lines)
    blocked = shapely.prepared.prep(forbidden) if forbidden is not None and not forbidden.is_empty else None
    original = wp.copy()
    for k in lines:
        d = original[k + 1, :2] - original[k, :2]
        length = float(np.hypot(*d))
        if length < _MIN_LEG_M:
            raise ValueError(f"leg {k} has no length")
        u = d / length
        if k - 1 not in is_line:  # the start, unless the previous leg is a line going on into this one
            _move(wp, k, k - 1 if k >= 2 else None, -u, extension_m, blocked)
        if k + 1 not in is_line:
            _move(wp, k + 1, k + 2 if k + 2 < len(wp) else None, u, extension_m, blocked)
    wp[0, :2] = wp[1, :2]  # the takeoff below the first leg's start
    return wp


def _move(wp: np.ndarray, i: int, j: int | None, u: np.ndarray, extension_m: float, blocked) -> None:
    """Move waypoint ``i`` by up to ``extension_m`` along ``u``, where the stretch moved over and the
    leg to its other neighbour ``j`` (None: the route's end, or the takeoff) stay clear of
    ``blocked`` and that leg keeps a length."""
    p = wp[i, :2].copy()
    other = wp[j, :2] if j is not None else None
    for f in _TRIES:
        q = p + f * extension_m * u
        if other is not None and float(np.hypot(*(other - q))) < _MIN_LEG_M:
            continue
        if blocked is not None:
            pieces = [LineString([tuple(p), tuple(q)])]
            if other is not None:
                pieces.append(LineString([tuple(q), tuple(other)]))
            if any(blocked.intersects(g) for g in pieces):
                continue
        wp[i, :2] = q
        return
