"""Coverage routes over concave fields with keep-out holes: boustrophedon cell decomposition.

The field (a polygon, possibly concave, with keep-out holes such as ponds, buildings or tree
islands) is covered by parallel spray lines ``path_gap_m`` apart, grouped into cells, each cell
flown back and forth, and the cells joined by connections that do not spray.

The method is the boustrophedon cellular decomposition of Choset and Pignon (H. Choset and
P. Pignon, "Coverage path planning: the boustrophedon cellular decomposition", Field and Service
Robotics, 1998; H. Choset, "Coverage of known spaces: the boustrophedon cellular decomposition",
Autonomous Robots 9, 247–253, 2000), evaluated on the spray lines themselves (the discrete
"slice" form used by most implementations): a sweep line moves across the field perpendicular
to the line direction; where the number of connected pieces of the slice changes (a split or
merge event, Choset's critical points) a cell ends and new ones begin. Between two consecutive
lines every connected piece of the strip of field between them that joins exactly one interval
on each line continues a cell; any other piece ends the cells that touch it.

The rules:

- The keep-out holes are buffered by the safe distance d_s (``keep_out_buffer_m``); the
  *transit region* is the field minus the buffered holes: every waypoint and every leg of the
  route lies in it.
- The *line region* is the transit region shrunk away from the outer boundary by
  ``edge_offset_m`` (a headland band left unsprayed, e.g. a turning lane or a drift margin).
- Lines run along ``direction_deg`` (CCW from world x) at offsets ``g/2, 3g/2, …`` from the line
  region's low side, plus a last line ``g/2`` from its far side (``last_line = "far_edge"``), so
  the swath reaches the region's edge without spilling over it (unlike the paper's convex routes,
  whose first line lies on the edge: on a real field's oblique edge such a line would shrink to a
  point). Each line is cut by the line region into intervals, and every interval is a spray line.
- ``direction_deg = "auto"`` tries the directions of the field's edges (exterior and holes) and
  every 5° and keeps the one giving the fewest spray lines (each line costs two turns), ties
  broken by the larger share of the field within the lines' swath, then by the shorter route —
  Fields2Cover's "number of turns" swath-angle objective evaluated by brute force.
- Inside a cell the lines are flown in alternating directions; the turn from one line to the
  next is the straight segment between their ends when it lies in the line region (it sprays,
  like the paper's turns), otherwise the shortest path in the transit region (no spraying).
- Cells are ordered greedily: from the start point, the next cell is the one (and the entry —
  its first or last line, either end) with the shortest connection; connections are shortest
  paths in the transit region (a visibility graph over its vertices) and do not spray.

>>> from shapely.geometry import Polygon
>>> field = Polygon([(0, 0), (30, 0), (30, 30), (0, 30)], [[(10, 10), (20, 10), (20, 20), (10, 20)]])
>>> plan = plan_coverage(field, 3.0, keep_out_buffer_m=1.0)
>>> len(plan.lines), len(plan.cells), all(field.buffer(1e-9).covers(l) for l in plan.line_strings())
(14, 4, True)
"""

from __future__ import annotations

import functools
import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

LastLine = Literal["far_edge", "within"]

#: Intervals shorter than this are not spray lines, m.
MIN_LINE_M = 1e-3
#: Geometric tolerance of the inside tests, m.
INSIDE_TOL_M = 1e-6
#: Extra directions tried by ``direction_deg = "auto"``, deg.
AUTO_STEP_DEG = 5.0
#: Segments per quarter circle when buffering holes.
QUAD_SEGS = 4
#: Relative tolerance deciding whether the width is a whole multiple of the gap.
_MULTIPLE_TOL = 1e-9


@dataclass(frozen=True)
class CoveragePlan:
    """A coverage route and the geometry it was planned on (world ENU metres).

    Attributes
    ----------
    field: the field minus the keep-out zones (a polygon, or several if a zone cuts it)
    transit: field minus the buffered keep-out zones: the whole route lies in it
    line_region: ``transit`` shrunk by the edge offset: the spray lines lie in it
    direction_deg: the line direction used, CCW from world x, deg
    lines: the spray lines in flight order, each ((x0, y0), (x1, y1)) in flight direction
    line_cell: the cell of each line
    cells: the cells' regions (the lines' strips of width ``path_gap_m`` in the line region)
    route_xy: (M, 2) the horizontal route, M ≥ 2
    spray: (M − 1,) whether each route segment sprays
    path_gap_m: line spacing and swath width, m
    """

    field: BaseGeometry
    transit: Polygon
    line_region: BaseGeometry
    direction_deg: float
    lines: tuple[tuple[tuple[float, float], tuple[float, float]], ...]
    line_cell: tuple[int, ...]
    cells: tuple[BaseGeometry, ...]
    route_xy: np.ndarray
    spray: tuple[bool, ...]
    path_gap_m: float

    def line_strings(self) -> list[LineString]:
        return [LineString(line) for line in self.lines]

    def connections(self) -> list[LineString]:
        """The non-spraying stretches of the route (between cells, and detoured turns)."""
        out: list[LineString] = []
        cur: list[np.ndarray] = []
        for i, on in enumerate(self.spray):
            if not on:
                if not cur:
                    cur.append(self.route_xy[i])
                cur.append(self.route_xy[i + 1])
            elif cur:
                out.append(LineString(cur))
                cur = []
        if cur:
            out.append(LineString(cur))
        return out

    @property
    def length_m(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.route_xy, axis=0).T)))

    def line_coverage(self) -> float:
        """Share of the transit region within half a swath of a line (square caps), 0 … 1."""
        sw = shapely.union_all([ls.buffer(0.5 * self.path_gap_m, cap_style="square") for ls in self.line_strings()])
        return float(sw.intersection(self.transit).area / self.transit.area)


# --- geometry helpers ----------------------------------------------------------------------
def _unit(direction_deg: float) -> tuple[float, float]:
    a = math.radians(direction_deg)
    c, s = math.cos(a), math.sin(a)
    return (0.0 if abs(c) < 1e-15 else c), (0.0 if abs(s) < 1e-15 else s)


def _to_uv(geom: BaseGeometry, c: float, s: float) -> BaseGeometry:
    """World → line frame (u along the lines, v to their left)."""
    return shapely.affinity.affine_transform(geom, [c, s, -s, c, 0.0, 0.0])


def _polys(geom: BaseGeometry) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and g.area > 0.0]


def _segments(geom: BaseGeometry) -> list[tuple[float, float]]:
    """(u_min, u_max) of the line pieces of an intersection with a line v = const."""
    out = []
    for g in shapely.get_parts(geom):
        if isinstance(g, LineString) and g.length >= MIN_LINE_M:
            xs = np.asarray(g.coords)[:, 0]
            out.append((float(xs.min()), float(xs.max())))
    out.sort()
    # merge touching pieces (a line along a boundary edge can come back in parts)
    merged: list[tuple[float, float]] = []
    for a, b in out:
        if merged and a <= merged[-1][1] + INSIDE_TOL_M:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def _line_offsets(width: float, gap: float, last_line: LastLine) -> list[float]:
    """Line offsets from the low side: half a gap in, then every gap; ``far_edge`` adds one half a
    gap from the far side when the width is not a whole number of gaps (a strip narrower than a gap
    gets one line in its middle)."""
    if width <= gap:
        return [0.5 * width]
    span = width - gap  # from the first line to the farthest a line may be
    n = int(math.floor(span / gap + _MULTIPLE_TOL)) + 1
    pos = [0.5 * gap + k * gap for k in range(n)]
    if last_line == "far_edge" and span - (n - 1) * gap > _MULTIPLE_TOL * max(1.0, width):
        pos.append(width - 0.5 * gap)
    return pos


# --- shortest paths in the transit region ----------------------------------------------------
class _Visibility:
    """Shortest paths inside a polygon with holes: a visibility graph over its reflex vertices."""

    def __init__(self, region: Polygon):
        self.region = region
        self._test_geom = region.buffer(INSIDE_TOL_M, quad_segs=1, join_style="mitre")
        shapely.prepare(self._test_geom)
        # shortest paths bend only at reflex vertices (interior angle > 180°), so only those are nodes
        pts = []
        oriented = shapely.geometry.polygon.orient(region, 1.0)  # region on the left of every ring
        for ring in [oriented.exterior, *oriented.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            prev, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
            a, b = xy - prev, nxt - xy
            cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            pts.extend(xy[cross < 0.0])
        self.nodes = np.asarray(pts, dtype=float).reshape(-1, 2)
        n = len(self.nodes)
        self.adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        if n:
            i, j = np.triu_indices(n, 1)
            ok = self._visible(self.nodes[i], self.nodes[j])
            for a, b in zip(i[ok], j[ok], strict=True):
                d = float(math.dist(self.nodes[a], self.nodes[b]))
                self.adj[a].append((b, d))
                self.adj[b].append((a, d))

    def _visible(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        q = np.atleast_2d(q)
        p, q = np.broadcast_arrays(p, q)
        lines = shapely.linestrings(np.stack([p, q], axis=1))
        return np.asarray(shapely.covers(self._test_geom, lines), dtype=bool)

    def path(self, a: Sequence[float], b: Sequence[float]) -> np.ndarray:
        """The shortest path from ``a`` to ``b`` inside the region, (K ≥ 2, 2)."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        if bool(self._visible(a, b)[0]):
            return np.array([a, b])
        n = len(self.nodes)
        from_a = self._visible(a, self.nodes) if n else np.zeros(0, dtype=bool)
        to_b = self._visible(b, self.nodes) if n else np.zeros(0, dtype=bool)
        # Dijkstra: node n is a, the target is b
        dist = np.full(n + 1, np.inf)
        prev = np.full(n + 1, -1)
        heap: list[tuple[float, int]] = []
        for k in np.flatnonzero(from_a):
            dist[k] = math.dist(a, self.nodes[k])
            prev[k] = n
            heapq.heappush(heap, (dist[k], int(k)))
        best, best_k = math.inf, -1
        done = np.zeros(n, dtype=bool)
        while heap:
            d, k = heapq.heappop(heap)
            if done[k] or d > dist[k]:
                continue
            if d >= best:
                break
            done[k] = True
            if to_b[k]:
                tot = d + math.dist(self.nodes[k], b)
                if tot < best:
                    best, best_k = tot, k
            for m, w in self.adj[k]:
                if d + w < dist[m]:
                    dist[m] = d + w
                    prev[m] = k
                    heapq.heappush(heap, (dist[m], m))
        if best_k < 0:
            raise ValueError(f"no path inside the field from ({a[0]:.3f}, {a[1]:.3f}) to ({b[0]:.3f}, {b[1]:.3f})")
        chain = [b]
        k = best_k
        while k != n:
            chain.append(self.nodes[k])
            k = int(prev[k])
        chain.append(a)
        return np.array(chain[::-1])


@functools.lru_cache(maxsize=8)
def _visibility_of(region_wkb: bytes) -> _Visibility:
    """The visibility graph of a region, cached (``"auto"`` plans several directions in one region)."""
    return _Visibility(shapely.from_wkb(region_wkb))


def _path_length(p: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


# --- the planner -----------------------------------------------------------------------------
def _blocked(holes: list[Polygon], distance_m: float) -> BaseGeometry:
    """The zones grown by ``distance_m`` with polygonal round corners pushed out (chords, not
    vertices, at the full distance), so every point outside keeps at least ``distance_m``."""
    zones = shapely.union_all(holes)
    grow = distance_m
    blocked = zones
    for _ in range(3):
        blocked = shapely.union_all([h.buffer(grow, quad_segs=QUAD_SEGS) for h in holes])
        if distance_m <= 0.0:
            break
        reach = float(zones.distance(blocked.boundary))
        if reach >= distance_m * (1.0 - 1e-9):
            break
        grow *= (distance_m / reach) * (1.0 + 1e-9)
    return blocked


def keep_out_zones(field: Polygon, keep_out: Sequence[Polygon] = ()) -> list[Polygon]:
    """The keep-out zones of a field: its interior rings and the extra polygons ``keep_out``."""
    return [Polygon(r) for r in field.interiors] + [Polygon(k.exterior) for k in keep_out]


def plan_regions(
    field: Polygon, keep_out_buffer_m: float, edge_offset_m: float, keep_out: Sequence[Polygon] = ()
) -> tuple[Polygon, BaseGeometry]:
    """(transit region, line region) of a field with keep-out holes; see the module doc."""
    if field.is_empty or not field.is_valid or field.area <= 0.0:
        raise ValueError("the field must be a valid polygon with positive area")
    outer = Polygon(field.exterior)
    holes = keep_out_zones(field, keep_out)
    blocked = _blocked(holes, keep_out_buffer_m) if holes else None
    transit = outer if blocked is None else outer.difference(blocked)
    parts = _polys(transit)
    if not parts:
        raise ValueError("the keep-out zones (buffered by the safe distance) cover the whole field")
    if len(parts) > 1:
        raise ValueError(
            f"the keep-out zones, buffered by the safe distance {keep_out_buffer_m:g} m, split the field into "
            f"{len(parts)} parts; plan each part as its own field"
        )
    transit = shapely.normalize(parts[0])
    if edge_offset_m > 0.0:
        inner = outer.buffer(-edge_offset_m, join_style="mitre")
        line_region = inner if blocked is None else inner.difference(blocked)
    else:
        line_region = transit
    if line_region.is_empty or line_region.area <= 0.0:
        raise ValueError(f"nothing of the field is left inside the edge offset {edge_offset_m:g} m")
    return transit, line_region


def _slice(line_region: BaseGeometry, c: float, s: float, gap: float, last_line: LastLine):
    """Line positions v and the intervals [(u0, u1), …] of each, in the line frame."""
    uv = _to_uv(line_region, c, s)
    u_lo, v_lo, u_hi, v_hi = uv.bounds
    vs = [v_lo + off for off in _line_offsets(v_hi - v_lo, gap, last_line)]
    probes = shapely.linestrings([[(u_lo - 1.0, v), (u_hi + 1.0, v)] for v in vs])
    cuts = shapely.intersection(uv, probes)
    return uv, vs, [_segments(g) for g in cuts]


def _groups(members: list[set[int]], n_pieces: int) -> list[int]:
    """Union-find: a group label per item, items joined when they touch a common piece."""
    parent = list(range(len(members)))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for ci in range(n_pieces):
        touching = [n for n in range(len(members)) if ci in members[n]]
        for n in touching[1:]:
            parent[find(n)] = find(touching[0])
    return [find(n) for n in range(len(members))]


def _cells(uv: BaseGeometry, vs: list[float], intervals: list[list[tuple[float, float]]]) -> list[list[int]]:
    """Cell index of every interval (same shape as ``intervals``): the slice form of the
    boustrophedon decomposition (see the module doc)."""
    u_lo, _, u_hi, _ = uv.bounds
    cell: list[list[int]] = [[-1] * len(iv) for iv in intervals]
    n_cells = 0
    prev_k = None
    for k, iv in enumerate(intervals):
        if not iv:
            continue
        if prev_k is None:
            for j in range(len(iv)):
                cell[k][j] = n_cells
                n_cells += 1
            prev_k = k
            continue
        strip = uv.intersection(shapely.box(u_lo - 1.0, vs[prev_k], u_hi + 1.0, vs[k]))
        comps = _polys(strip)

        def comps_of(a: float, b: float, v: float, comps=comps) -> set[int]:
            p = LineString([(a, v), (b, v)])
            return {ci for ci, cp in enumerate(comps) if cp.distance(p) <= 10 * INSIDE_TOL_M}

        lo = [comps_of(a, b, vs[prev_k]) for a, b in intervals[prev_k]]
        hi = [comps_of(a, b, vs[k]) for a, b in iv]
        # groups of intervals joined through strip pieces (an interval may touch several pieces)
        root = _groups(lo + hi, len(comps))
        for j in range(len(hi)):
            below = [i for i in range(len(lo)) if root[i] == root[len(lo) + j]]
            above = [m for m in range(len(hi)) if root[len(lo) + m] == root[len(lo) + j]]
            if len(below) == 1 and len(above) == 1:
                cell[k][j] = cell[prev_k][below[0]]
            else:
                cell[k][j] = n_cells
                n_cells += 1
        prev_k = k
    return cell


def _direction_candidates(field: Polygon, keep_out: Sequence[Polygon] = ()) -> list[float]:
    angles = {round(k * AUTO_STEP_DEG, 9) for k in range(int(round(180.0 / AUTO_STEP_DEG)))}
    for ring in [field.exterior, *field.interiors, *(k.exterior for k in keep_out)]:
        xy = np.asarray(ring.coords)
        d = np.diff(xy, axis=0)
        for dx, dy in d:
            if math.hypot(dx, dy) > 1e-9:
                angles.add(round(math.degrees(math.atan2(dy, dx)) % 180.0, 9))
    return sorted(angles)


def count_lines(field: Polygon, path_gap_m: float, direction_deg: float, *, keep_out_buffer_m: float = 0.0,
                edge_offset_m: float = 0.0, last_line: LastLine = "far_edge", keep_out: Sequence[Polygon] = ()) -> int:
    """Number of spray lines at ``direction_deg`` (each costs two turns)."""
    _, line_region = plan_regions(field, keep_out_buffer_m, edge_offset_m, keep_out)
    c, s = _unit(direction_deg)
    return sum(len(iv) for iv in _slice(line_region, c, s, path_gap_m, last_line)[2])


def best_direction(field: Polygon, path_gap_m: float, *, keep_out_buffer_m: float = 0.0, edge_offset_m: float = 0.0,
                   last_line: LastLine = "far_edge", keep_out: Sequence[Polygon] = ()) -> float:
    """The line direction (deg, in [0, 180)) with the fewest spray lines; ties: the larger share of the
    field within the lines' swath, then the shorter route."""
    _, line_region = plan_regions(field, keep_out_buffer_m, edge_offset_m, keep_out)
    scored = []
    for a in _direction_candidates(field, keep_out):
        c, s = _unit(a)
        n = sum(len(iv) for iv in _slice(line_region, c, s, path_gap_m, last_line)[2])
        scored.append((n, a))
    n_best = min(n for n, _ in scored)
    tied = [a for n, a in scored if n == n_best]
    if len(tied) == 1:
        return tied[0]
    transit = plan_regions(field, keep_out_buffer_m, edge_offset_m, keep_out)[0]
    covered = []
    for a in tied:
        c, s = _unit(a)
        _, vs, intervals = _slice(line_region, c, s, path_gap_m, last_line)
        lines = [LineString([(u0 * c - v * s, u0 * s + v * c), (u1 * c - v * s, u1 * s + v * c)])
                 for v, iv in zip(vs, intervals, strict=True) for u0, u1 in iv]
        sw = shapely.union_all([ls.buffer(0.5 * path_gap_m, cap_style="square") for ls in lines])
        covered.append((round(float(sw.intersection(transit).area / transit.area), 6), a))
    best = max(cv for cv, _ in covered)
    tied = [a for cv, a in covered if cv == best]
    if len(tied) == 1:
        return tied[0]
    lengths = []
    for a in tied[:12]:  # a cap keeps pathological ties (a disc) cheap
        plan = plan_coverage(field, path_gap_m, direction_deg=a, keep_out_buffer_m=keep_out_buffer_m,
                             edge_offset_m=edge_offset_m, last_line=last_line, keep_out=keep_out)
        lengths.append((round(plan.length_m, 6), a))
    return min(lengths)[1]


def plan_coverage(
    field: Polygon,
    path_gap_m: float,
    *,
    direction_deg: float | Literal["auto"] = 0.0,
    keep_out_buffer_m: float = 0.0,
    edge_offset_m: float = 0.0,
    start_xy: Sequence[float] | None = None,
    last_line: LastLine = "far_edge",
    keep_out: Sequence[Polygon] = (),
) -> CoveragePlan:
    """Plan a coverage route over ``field`` (keep-out zones as its interior rings); see the module doc.

    Parameters
    ----------
    field: the field, a valid polygon (concave allowed) whose interior rings are keep-out zones, m
    path_gap_m: L_SP, the line spacing and swath width, m (> 0)
    direction_deg: line direction, CCW from world x, deg, or ``"auto"`` (fewest lines)
    keep_out_buffer_m: distance kept from the keep-out zones (the safe distance d_s), m (≥ 0)
    edge_offset_m: distance of the outermost lines from the field's outer edge (headland), m (≥ 0)
    start_xy: the route starts at the line end nearest this point (default: the bounding box's
        north-west corner)
    last_line: ``"far_edge"`` (a last line on the far edge) or ``"within"`` (whole gaps only)
    keep_out: further keep-out zones (polygons; they may cross the field's edge), m

    Raises
    ------
    ValueError
        On an invalid field, non-positive gap, keep-out zones splitting the field, or no line fitting.
    """
    if not (math.isfinite(path_gap_m) and path_gap_m > 0.0):
        raise ValueError(f"path_gap_m must be > 0, got {path_gap_m}")
    for name, v in (("keep_out_buffer_m", keep_out_buffer_m), ("edge_offset_m", edge_offset_m)):
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name} must be >= 0, got {v}")
    if direction_deg == "auto":
        direction_deg = best_direction(field, path_gap_m, keep_out_buffer_m=keep_out_buffer_m,
                                       edge_offset_m=edge_offset_m, last_line=last_line, keep_out=keep_out)
    direction_deg = float(direction_deg)
    transit, line_region = plan_regions(field, keep_out_buffer_m, edge_offset_m, keep_out)
    zones = keep_out_zones(field, keep_out)
    field = shapely.normalize(Polygon(field.exterior).difference(shapely.union_all(zones)) if zones else field)
    c, s = _unit(direction_deg)
    uv, vs, intervals = _slice(line_region, c, s, path_gap_m, last_line)
    cell_of = _cells(uv, vs, intervals)

    def world(u: float, v: float) -> tuple[float, float]:
        return (u * c - v * s + 0.0, u * s + v * c + 0.0)

    # lines of each cell in sweep order, as world end points (u_min end first)
    by_cell: dict[int, list[tuple[tuple[float, float], tuple[float, float]]]] = {}
    for k, iv in enumerate(intervals):
        for j, (a, b) in enumerate(iv):
            by_cell.setdefault(cell_of[k][j], []).append((world(a, vs[k]), world(b, vs[k])))
    if not by_cell:
        raise ValueError("no spray line fits in the field")

    vis = _visibility_of(shapely.to_wkb(transit))
    line_test = line_region.buffer(INSIDE_TOL_M, quad_segs=1, join_style="mitre")
    shapely.prepare(line_test)

    def cell_route(cid: int, reverse: bool, flip: bool) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        ls = by_cell[cid][::-1] if reverse else list(by_cell[cid])
        out = []
        for i, (p, q) in enumerate(ls):
            fwd = (i % 2 == 0) != flip
            out.append((p, q) if fwd else (q, p))
        return out

    if start_xy is None:
        x0, _, _, y1 = field.bounds
        start_xy = (x0, y1)
    cur = np.asarray(start_xy, dtype=float)
    remaining = set(by_cell)
    order: list[tuple[int, list]] = []
    first = True
    while remaining:
        best = None
        for cid in sorted(remaining):
            for reverse in (False, True):
                for flip in (False, True):
                    lines = cell_route(cid, reverse, flip)
                    entry = np.asarray(lines[0][0])
                    d = float(np.hypot(*(entry - cur))) if first else _path_length(vis.path(cur, entry))
                    if best is None or d < best[0] - 1e-9:
                        best = (d, cid, lines)
        assert best is not None
        _, cid, lines = best
        order.append((cid, lines))
        remaining.discard(cid)
        cur = np.asarray(lines[-1][1])
        first = False

    route: list[np.ndarray] = []
    spray: list[bool] = []
    flown_lines: list[tuple[tuple[float, float], tuple[float, float]]] = []
    line_cell: list[int] = []

    def extend(path: np.ndarray, on: bool) -> None:
        for p in path[1:]:
            if math.dist(route[-1], p) >= 1e-3:
                route.append(np.asarray(p, dtype=float))
                spray.append(on)

    for cid, lines in order:
        for i, (p, q) in enumerate(lines):
            if not route:
                route.append(np.asarray(p, dtype=float))
            elif i > 0 and shapely.covers(line_test, LineString([route[-1], p])):
                extend(np.array([route[-1], p]), True)  # a turn inside the cell: sprays, like the paper's
            else:
                extend(vis.path(route[-1], p), False)
            extend(np.array([p, q]), True)
            flown_lines.append((p, q))
            line_cell.append(cid)
    h = 0.5 * path_gap_m
    cells = []
    for cid in sorted(by_cell):
        strips = [LineString(pq).buffer(h, cap_style="flat") for pq in by_cell[cid]]
        cells.append(shapely.union_all(strips).intersection(line_region))
    return CoveragePlan(
        field=field,
        transit=transit,
        line_region=line_region,
        direction_deg=direction_deg,
        lines=tuple(flown_lines),
        line_cell=tuple(line_cell),
        cells=tuple(cells),
        route_xy=np.array(route),
        spray=tuple(spray),
        path_gap_m=float(path_gap_m),
    )


def field_with_holes(outer: Sequence[Sequence[float]], holes: Sequence[Sequence[Sequence[float]]] = ()) -> Polygon:
    """A shapely field polygon from an outer ring and keep-out rings (vertex lists, m)."""
    return Polygon([tuple(map(float, p)) for p in outer], [[tuple(map(float, p)) for p in h] for h in holes])


__all__ = ["CoveragePlan", "best_direction", "count_lines", "field_with_holes", "plan_coverage", "plan_regions"]
