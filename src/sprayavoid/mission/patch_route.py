"""The patch route through the passes: their direction, their order and the connections.

A pass that would end with an obstacle ahead is turned round or halved (:func:`_orient`); the
passes are ordered by nearest neighbour and 2-opt (:func:`_order`) and joined by shortest paths
in the visibility graph of the forbidden region (:class:`_Visibility`), which keep d_s from
every footprint. See :mod:`sprayavoid.mission.patch` (docs/patch.md).
"""

from __future__ import annotations

import heapq
import math

import shapely
import shapely.ops
import shapely.prepared
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from .patch_passes import MIN_PASS_M, _polygons

#: a pass with an obstacle this far ahead of an end (in its avoidance corridor, within the radar's
#: reach of a threat at mission speed) flies the other way, m
AHEAD_M = 10.0
#: free pockets smaller than this (between an obstacle's forbidden region and the field's edge)
#: are not where a route out of the blocked region goes, m²
FREE_POCKET_M2 = 4.0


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
