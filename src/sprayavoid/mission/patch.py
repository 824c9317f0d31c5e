"""The patch route: straight spray passes over the pieces the lines missed, kept d_s from every
obstacle footprint, ordered to keep the extra flight short and joined by obstacle-free
connections (issue 11, docs/patch.md).

Per piece (an uncovered polygon of at least ``min_area_m2``):

1. candidate pass directions: the mission's line direction, its perpendicular and the long side
   of the piece's minimum rotated rectangle;
2. for each direction the piece is cut into bands of the swath width less 2 BAND_MARGIN_M; each
   separate part of a band gets one pass spanning it less the swath's square caps, plus the
   sprayer's dry run-up at both ends (either may become the start), at least ``min_pass_m`` long;
   the pass is clipped by the forbidden region (footprints and keep-out zones buffered by d_s +
   :func:`clear_margin_m`, and the outside of ``bounds``); when the band's centre line is taken,
   offsets across the band are tried and the one covering most of it wins;
3. the direction leaving the least unsprayed area (then the shortest) wins; what it leaves (a
   strip beside an obstacle the along-line passes could not reach) is planned again the same way,
   at most ``rounds`` times. Points closer to a footprint than d_s + margin − width/2 can never be
   sprayed from a centre line kept that far away: they are ``unreachable``.

A pass that would end with an obstacle ahead (in the avoidance corridor) is flown the other way,
or as two halves when there is one beyond both ends. The passes are ordered from the vehicle's
position by nearest neighbour and improved by 2-opt (a pass may be flown either way unless its
direction is fixed); consecutive passes are joined by the shortest path in the visibility graph
of the forbidden region's vertices (grown a little more, so every chord stays clear), which never
comes within d_s of a footprint.

>>> from shapely.geometry import box
>>> plan = plan_patch(box(0, 0, 6, 1.5), [], width_m=2.0, safe_distance_m=1.0, start_xy=(-5.0, 0.0))
>>> len(plan.passes), plan.residual_m2 < 1e-9
(1, True)

The passes of a piece are planned in :mod:`~sprayavoid.mission.patch_passes`, their direction,
order and connections in :mod:`~sprayavoid.mission.patch_route`; this module holds the plan, the
clearance and the planner that puts them together, and re-exports the two modules' names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from .patch_passes import (  # noqa: F401 (re-exported)
    BAND_MARGIN_M,
    MIN_PASS_M,
    RESIDUAL_MIN_M2,
    RUN_UP_M,
    TRACK_TOL_M,
    _band_passes,
    _clipped,
    _direction_passes,
    _piece_passes,
    _polygons,
    _segments,
    _stretch,
    pass_swath,
)
from .patch_route import AHEAD_M, FREE_POCKET_M2, _order, _orient, _Visibility  # noqa: F401 (re-exported)

#: the passes keep this much more than d_s (per metre of d_s, at least this) from a footprint, m:
#: the flown path wanders a few cm, the join planner keeps its own margin from the remembered
#: obstacles, and a pass whose radar returns fall inside the avoidance corridor (|lateral| < d_s)
#: starts an avoidance
CLEAR_MARGIN_M = 0.25


@dataclass(frozen=True)
class PatchPlan:
    """A planned patch route.

    Attributes
    ----------
    passes: the spray passes in flight order, ((x0, y0), (x1, y1)) each
    route: the route's points from the start (not included): connections' via points, then each
        pass's start and end, in order
    spray: per route leg (route[i−1] → route[i], the first from the start), True on a pass
    pieces: number of pieces planned (at least ``min_area_m2``)
    small_m2: area of the pieces below ``min_area_m2`` (not planned), m²
    unreachable_m2: area of the pieces closer to a footprint than d_s − L_SP/2, m²
    residual_m2: area of the planned pieces the passes' swaths (at the effective width) leave,
        the unreachable part included, m²
    length_m: length of the route from the start, m
    skipped_passes: passes left out because no connection reaches them
    """

    passes: list[tuple[tuple[float, float], tuple[float, float]]]
    route: list[tuple[float, float]]
    spray: list[bool]
    pieces: int = 0
    small_m2: float = 0.0
    unreachable_m2: float = 0.0
    residual_m2: float = 0.0
    length_m: float = 0.0
    skipped_passes: int = 0


def clear_margin_m(safe_distance_m: float) -> float:
    """The passes' margin beyond d_s: :data:`CLEAR_MARGIN_M` per metre of d_s, at least
    CLEAR_MARGIN_M (a vehicle with a larger d_s flies faster and brakes longer), m."""
    return CLEAR_MARGIN_M * max(1.0, safe_distance_m)


def unreachable_region(footprints, safe_distance_m: float, width_m: float) -> BaseGeometry:
    """Where no swath of a centre line kept ``safe_distance_m`` (plus the margin) from every
    footprint reaches: within ``d_s + margin − width/2`` of a footprint (the footprints included)."""
    reach = safe_distance_m + clear_margin_m(safe_distance_m) + TRACK_TOL_M - 0.5 * width_m
    if not footprints:
        return Polygon()
    if reach <= 0.0:
        return shapely.union_all(list(footprints))
    return shapely.union_all([f.buffer(reach) for f in footprints])


def plan_patch(
    holes: BaseGeometry,
    footprints,
    *,
    width_m: float,
    safe_distance_m: float,
    start_xy,
    min_area_m2: float = 0.5,
    line_direction_rad: float = 0.0,
    rounds: int = 3,
    run_up_m: float = RUN_UP_M,
    min_pass_m: float = MIN_PASS_M,
    keep_out=(),
    bounds: BaseGeometry | None = None,
) -> PatchPlan:
    """Plan passes over every piece of ``holes`` of at least ``min_area_m2`` and the route through
    them from ``start_xy``, keeping ``safe_distance_m`` (+ :func:`clear_margin_m`) from every
    obstacle footprint polygon in ``footprints``. ``run_up_m`` is the pump's dry start from a
    standstill (added at both ends of a pass: either may be its start), ``min_pass_m`` the
    shortest pass (the vehicle must get above the pump's minimum speed on it). ``keep_out`` zones
    (ponds, buildings) are kept d_s from like footprints; with ``bounds`` (the field grown by half
    a swath) no pass or connection leaves it."""
    footprints = [f for f in footprints if not f.is_empty]
    zones = [z for z in keep_out if not z.is_empty]
    clearance = safe_distance_m + clear_margin_m(safe_distance_m)
    avoid = footprints + zones
    forbidden = shapely.union_all([f.buffer(clearance, quad_segs=16) for f in avoid]) if avoid else Polygon()
    outside = Polygon()
    if bounds is not None and not bounds.is_empty:
        x0, y0, x1, y1 = bounds.bounds
        outside = shapely.difference(box(x0 - 1e3, y0 - 1e3, x1 + 1e3, y1 + 1e3), bounds.buffer(-0.05))
        forbidden = shapely.union(forbidden, outside)
    unreachable = unreachable_region(footprints, safe_distance_m, width_m)
    pieces = [p for p in _polygons(holes)]
    big = [p for p in pieces if p.area >= min_area_m2]
    small = sum(p.area for p in pieces if p.area < min_area_m2)
    directions = (line_direction_rad, line_direction_rad + 0.5 * math.pi)
    passes: list = []
    for p in big:
        passes += _piece_passes(
            p, directions, width_m, forbidden, unreachable, rounds, run_up_m, min_pass_m, avoid, safe_distance_m
        )
    w_cov = width_m - 2.0 * TRACK_TOL_M
    target = shapely.union_all(big) if big else Polygon()
    residual = shapely.difference(target, pass_swath(passes, w_cov)).area if big else 0.0
    unreach = shapely.intersection(target, unreachable).area if big and not unreachable.is_empty else 0.0
    start = (float(start_xy[0]), float(start_xy[1]))
    passes, directed = _orient(passes, avoid, safe_distance_m)
    ordered = _order(passes, start, directed)
    vis = _Visibility(avoid, clearance, bounds)
    route: list[tuple[float, float]] = []
    spray: list[bool] = []
    flown: list = []
    skipped = 0
    pos = start
    for a, b in ordered:
        via = vis.path(pos, a)
        if via is None:
            skipped += 1
            continue
        for v in via:
            if math.dist(v, pos) > 1e-3:
                route.append(v)
                spray.append(False)
                pos = v
        route.append(b)
        spray.append(True)
        flown.append((a, b))
        pos = b
    length = 0.0
    p0 = start
    for q in route:
        length += math.dist(p0, q)
        p0 = q
    return PatchPlan(
        passes=flown, route=route, spray=spray, pieces=len(big), small_m2=float(small), unreachable_m2=float(unreach),
        residual_m2=float(residual), length_m=length, skipped_passes=skipped,
    )
