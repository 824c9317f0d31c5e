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
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.ops
import shapely.prepared
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

#: the passes keep this much more than d_s (per metre of d_s, at least this) from a footprint, m:
#: the flown path wanders a few cm, the join planner keeps its own margin from the remembered
#: obstacles, and a pass whose radar returns fall inside the avoidance corridor (|lateral| < d_s)
#: starts an avoidance
CLEAR_MARGIN_M = 0.25
#: bands overlap by twice this, so tracking errors of the flown passes leave no sliver, m
BAND_MARGIN_M = 0.15
#: the swath counted when planning is this much narrower on each side (tracking error), m
TRACK_TOL_M = 0.05
#: dry start of a pass: the pump starts once above its minimum speed for its on delay, m
RUN_UP_M = 0.6
#: shortest pass flown (the vehicle must reach the pump's minimum speed on it), m
MIN_PASS_M = 2.5
#: a pass with an obstacle this far ahead of an end (in its avoidance corridor, within the radar's
#: reach of a threat at mission speed) flies the other way, m
AHEAD_M = 10.0
#: free pockets smaller than this (between an obstacle's forbidden region and the field's edge)
#: are not where a route out of the blocked region goes, m²
FREE_POCKET_M2 = 4.0
#: residual pieces smaller than this are not planned again, m²
RESIDUAL_MIN_M2 = 0.02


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


def _polygons(geom: BaseGeometry) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty] + [
        p for g in getattr(geom, "geoms", []) if not isinstance(g, Polygon) for p in _polygons(g)
    ]


def _segments(geom: BaseGeometry) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The straight pieces of a clipped line, as (start, end)."""
    out = []
    parts = [geom] if isinstance(geom, LineString) else list(getattr(geom, "geoms", []))
    for g in parts:
        if isinstance(g, LineString) and not g.is_empty and g.length > 1e-6:
            c = list(g.coords)
            out.append((tuple(c[0]), tuple(c[-1])))
    return out


def pass_swath(passes, width_m: float) -> BaseGeometry:
    """Swath of straight passes (square caps), of total width ``width_m``."""
    if not passes:
        return Polygon()
    lines = [LineString([a, b]) for a, b in passes]
    return shapely.union_all(shapely.buffer(lines, 0.5 * width_m, cap_style="square", join_style="mitre"))


def _direction_passes(piece: Polygon, theta: float, width_m: float, forbidden: BaseGeometry,
                      run_up: float = RUN_UP_M, min_pass: float = MIN_PASS_M) -> list:
    """Passes along direction ``theta`` covering ``piece`` band by band, clipped by ``forbidden``.

    Each band's pass may sit anywhere across the band that still spans the band's slice of the
    piece; the offset whose clipped passes cover most of the slice is taken (beside an obstacle
    that is the one riding along the forbidden region's edge)."""
    c = piece.centroid
    rot = affinity.rotate(piece, -theta, origin=c, use_radians=True)
    forb = affinity.rotate(forbidden, -theta, origin=c, use_radians=True) if not forbidden.is_empty else forbidden
    x0, y0, x1, y1 = rot.bounds
    w_eff = width_m - 2.0 * BAND_MARGIN_M
    w_cov = width_m - 2.0 * TRACK_TOL_M
    span = y1 - y0
    n = max(1, math.ceil((span - 1e-9) / w_eff))
    offsets = [0.5 * (y0 + y1)] if n == 1 else list(np.linspace(y0 + 0.5 * w_eff, y1 - 0.5 * w_eff, n))
    cos_t, sin_t = math.cos(theta), math.sin(theta)
    out = []
    for y in offsets:
        cut = shapely.intersection(rot, box(x0 - 1.0, y - 0.5 * w_eff, x1 + 1.0, y + 0.5 * w_eff))
        # each separate part of the band's slice gets its own pass (not the slice's whole extent);
        # parts closer than a pass's length are merged (one pass is shorter than two)
        parts = [g for g in _polygons(cut.buffer(0.5 * min_pass).buffer(-0.5 * min_pass)) if g.area > 1e-9]
        out += _band_passes(parts, cut, y, w_cov, forb, c, cos_t, sin_t, run_up, min_pass)
    return out


def _band_passes(parts, cut, y, w_cov, forb, c, cos_t, sin_t, run_up, min_pass) -> list:
    """The pass of each part of a band's slice (rotated frame in, world frame out)."""
    out = []
    for part in parts:
        band = shapely.intersection(cut, part)
        if band.is_empty or band.area < 1e-9:
            continue
        bx0, sy0, bx1, sy1 = band.bounds
        # the swath's square cap reaches width/2 past each end: the pass need only span the band
        # less the caps, plus the dry run-up at either end (either may be the start)
        a = bx0 + 0.5 * w_cov - run_up
        b = bx1 - 0.5 * w_cov + run_up
        if b - a < min_pass:
            mid = 0.5 * (a + b)
            a, b = mid - 0.5 * min_pass, mid + 0.5 * min_pass
        # offsets that span the whole slice first (nearest the band's centre first), then, if an
        # obstacle's forbidden region takes those, any offset whose swath still reaches the slice
        lo, hi = sy1 - 0.5 * w_cov, sy0 + 0.5 * w_cov
        full = [y] if lo >= hi else sorted({y, *np.linspace(lo, hi, 9)}, key=lambda v: abs(v - y))
        wide = sorted(np.linspace(sy0 - 0.5 * w_cov + 0.05, sy1 + 0.5 * w_cov - 0.05, 17), key=lambda v: abs(v - y))
        cands = [*full, *wide]
        best = None
        for k, yy in enumerate(cands):
            segs = _clipped(a, b, yy, forb, min_pass)
            if not segs:
                continue
            got = shapely.intersection(band, pass_swath(segs, w_cov)).area
            if best is None or got > best[0] + 1e-6:
                best = (got, segs)
            if got >= band.area - 1e-6 or (k == len(full) - 1 and best is not None):
                break
        if best is None:
            continue
        for pa, pb in best[1]:
            out.append(tuple((c.x + (px - c.x) * cos_t - (py - c.y) * sin_t, c.y + (px - c.x) * sin_t + (py - c.y) * cos_t)
                             for px, py in (pa, pb)))
    return out


def _clipped(a: float, b: float, y: float, forbidden: BaseGeometry, min_pass: float = MIN_PASS_M) -> list:
    """The line y from x = a to b (rotated frame) less ``forbidden``: pieces of at least
    MIN_PASS_M, short ones stretched into free space along the line where there is room."""
    line = LineString([(a, y), (b, y)])
    if forbidden.is_empty:
        return [((a, y), (b, y))]
    out = []
    for p, q in _segments(shapely.difference(line, forbidden)):
        if math.dist(p, q) < min_pass:
            ext = _stretch((p, q), forbidden, a - 20.0, b + 20.0, y, min_pass)
            if ext is None:
                continue
            p, q = ext
        out.append((p, q))
    return out


def _stretch(seg, forbidden, lo, hi, y, min_pass=MIN_PASS_M):
    """Stretch a short segment to MIN_PASS_M within the free part of its line, or None."""
    (p, q) = seg
    free = shapely.difference(LineString([(lo, y), (hi, y)]), forbidden)
    mid = Point(0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]))
    for a, b in _segments(free):
        ln = LineString([a, b])
        if ln.distance(mid) < 1e-6 and ln.length >= min_pass:
            s = ln.project(mid)
            s0 = min(max(0.0, s - 0.5 * min_pass), ln.length - min_pass)
            pa, pb = ln.interpolate(s0), ln.interpolate(s0 + min_pass)
            return (pa.x, pa.y), (pb.x, pb.y)
    return None


def _piece_passes(piece: Polygon, directions, width_m: float, forbidden: BaseGeometry, unreachable: BaseGeometry, rounds: int,
                  run_up: float = RUN_UP_M, min_pass: float = MIN_PASS_M, avoid=(), safe_distance_m: float = 0.0):
    """Passes for one piece: the best direction, then the residual again, ``rounds`` times."""
    passes: list = []
    target = shapely.difference(piece, unreachable) if not unreachable.is_empty else piece
    left = target
    w_cov = width_m - 2.0 * TRACK_TOL_M
    for _ in range(rounds):
        if left.is_empty or left.area < RESIDUAL_MIN_M2:
            break
        best = None
        for part in _polygons(left):
            if part.area < RESIDUAL_MIN_M2:
                continue
            mrr = part.minimum_rotated_rectangle
            cands = list(directions)
            if isinstance(mrr, Polygon):
                xy = np.asarray(mrr.exterior.coords)
                e1, e2 = xy[1] - xy[0], xy[2] - xy[1]
                e = e1 if np.hypot(*e1) >= np.hypot(*e2) else e2
                cands.append(math.atan2(e[1], e[0]))
            scored = []
            for th in cands:
                ps = _direction_passes(part, th, width_m, forbidden, run_up, min_pass)
                rest = shapely.difference(part, pass_swath(ps, w_cov)).area if ps else part.area
                length = sum(math.dist(a, b) for a, b in ps)
                scored.append((rest + 0.02 * length + 0.05 * len(ps), ps))
            scored.sort(key=lambda s: s[0])
            best = (best or []) + scored[0][1]
        if not best:
            break
        passes += best
        left = shapely.difference(target, pass_swath(passes, w_cov))
    return passes


def _orient(passes, footprints, safe_distance_m: float):
    """A pass that would end with an obstacle ahead (a footprint within :data:`AHEAD_M` past its
    end and d_s + 0.5 m of its line: in the avoidance corridor) is flown the other way, away from
    it: the radar then has nothing ahead and no avoidance starts. Returns the passes and which of
    them are so directed (their direction is kept when the route is ordered)."""
    out, directed = [], []
    half = safe_distance_m + 0.5
    blockers = shapely.union_all(list(footprints)) if footprints else Polygon()

    def ahead(p, q) -> bool:  # an obstacle ahead of q when flying p → q
        if blockers.is_empty:
            return False
        ux, uy = (q[0] - p[0]), (q[1] - p[1])
        n = math.hypot(ux, uy)
        if n < 1e-9:
            return False
        ux, uy = ux / n, uy / n
        far = (q[0] + AHEAD_M * ux, q[1] + AHEAD_M * uy)
        corridor = LineString([q, far]).buffer(half, cap_style="flat")
        return corridor.intersects(blockers)

    for a, b in passes:
        at_b, at_a = ahead(a, b), ahead(b, a)
        if at_a and at_b and math.dist(a, b) >= 2.0 * MIN_PASS_M:
            # an obstacle beyond either end: two halves, each from its obstacle's end to the middle
            m = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))
            out += [(a, m), (b, m)]
            directed += [True, True]
            continue
        if at_b and not at_a:
            a, b = b, a
        out.append((a, b))
        directed.append(at_a != at_b)
    return out, directed


def _order(passes, start, directed=None):
    """Nearest neighbour from ``start`` (either end of each pass, or its start when it is
    ``directed``), then 2-opt (a reversed stretch flies its passes the other way; not allowed
    over a directed pass)."""
    directed = directed or [False] * len(passes)
    todo = list(range(len(passes)))
    seq: list[tuple[int, bool]] = []  # (pass, flipped)
    pos = start
    while todo:
        best = None
        for i in todo:
            a, b = passes[i]
            for flip, s in ((False, a), (True, b)) if not directed[i] else ((False, a),):
                d = math.dist(pos, s)
                if best is None or d < best[0]:
                    best = (d, i, flip)
        _, i, flip = best
        todo.remove(i)
        seq.append((i, flip))
        a, b = passes[i]
        pos = a if flip else b

    def ends(k):
        i, f = seq[k]
        a, b = passes[i]
        return (b, a) if f else (a, b)

    improved = True
    while improved and len(seq) > 2:
        improved = False
        for i in range(len(seq) - 1):
            for j in range(i + 1, len(seq)):
                prev_end = start if i == 0 else ends(i - 1)[1]
                si, _ = ends(i)
                _, ej = ends(j)
                nxt = ends(j + 1)[0] if j + 1 < len(seq) else None
                old = math.dist(prev_end, si) + (math.dist(ej, nxt) if nxt else 0.0)
                new = math.dist(prev_end, ej) + (math.dist(si, nxt) if nxt else 0.0)
                if new < old - 1e-9 and not any(directed[k] for k, _ in seq[i : j + 1]):
                    seq[i : j + 1] = [(k, not f) for k, f in reversed(seq[i : j + 1])]
                    improved = True
    out = []
    for i, f in seq:
        a, b = passes[i]
        out.append((b, a) if f else (a, b))
    return out


class _Visibility:
    """Shortest obstacle-free paths: the visibility graph over the vertices of the forbidden
    region grown by a little more than the chord error of its coarse outline."""

    def __init__(self, footprints, clearance_m: float, bounds: BaseGeometry | None = None):
        # a pass ends on the boundary of the passes' forbidden region: the connections keep
        # 5 cm less (still more than d_s), so they may start there
        block = clearance_m - 0.05
        self.blocked = shapely.union_all([f.buffer(block, quad_segs=16) for f in footprints]) if footprints else Polygon()
        nodes = []
        if bounds is not None and not bounds.is_empty:
            # connections stay inside the field grown by half a swath (a concave field's notch)
            x0, y0, x1, y1 = bounds.bounds
            self.blocked = shapely.union(self.blocked, shapely.difference(box(x0 - 1e3, y0 - 1e3, x1 + 1e3, y1 + 1e3), bounds))
            for g in _polygons(bounds.buffer(-0.3, join_style="mitre")):
                for ring in (g.exterior, *g.interiors):
                    nodes += [tuple(xy) for xy in list(ring.coords)[:-1]]
        self._prep = shapely.prepared.prep(self.blocked) if not self.blocked.is_empty else None
        for f in footprints:
            # octagon-ish outline outside the blocked region: vertices at clearance / cos(π/8) + 5 cm
            grown = f.buffer((clearance_m + 0.05) / math.cos(math.pi / 8.0), quad_segs=2, join_style="mitre", mitre_limit=1.5)
            for g in _polygons(grown):
                for xy in list(g.exterior.coords)[:-1]:
                    if self._prep is None or not self._prep.contains(Point(xy)):
                        nodes.append(tuple(xy))
        self.nodes = nodes

    def clear(self, a, b) -> bool:
        if self._prep is None:
            return True
        line = LineString([a, b]) if math.dist(a, b) > 1e-9 else Point(a)
        return not self._prep.intersects(line)

    def path(self, a, b) -> list[tuple[float, float]] | None:
        """Via points from ``a`` to ``b`` (``b`` last), or None if there is no way. A start in the
        blocked region (the lines ended past the field's edge, or near an obstacle) first goes
        straight to the nearest free point."""
        if self._prep is not None and self._prep.intersects(Point(a)):
            x0, y0, x1, y1 = self.blocked.bounds
            free = shapely.difference(box(x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0), self.blocked.buffer(0.05))
            # not a pocket cut off between an obstacle and the field's edge
            parts = [g for g in _polygons(free) if g.area > FREE_POCKET_M2]
            if not parts:
                return None
            p = shapely.ops.nearest_points(shapely.union_all(parts), Point(a))[0]
            rest = self.path((p.x, p.y), b)
            return None if rest is None else [(p.x, p.y), *rest]
        if self.clear(a, b):
            return [b]
        pts = [a, b, *self.nodes]
        n = len(pts)
        dist = [math.inf] * n
        prev = [-1] * n
        dist[0] = 0.0
        heap = [(0.0, 0)]
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist[i]:
                continue
            if i == 1:
                break
            for j in range(1, n):
                if j == i:
                    continue
                nd = d + math.dist(pts[i], pts[j])
                if nd < dist[j] and self.clear(pts[i], pts[j]):
                    dist[j] = nd
                    prev[j] = i
                    heapq.heappush(heap, (nd, j))
        if not math.isfinite(dist[1]):
            return None
        out, k = [], 1
        while k != 0:
            out.append(pts[k])
            k = prev[k]
        return out[::-1]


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
