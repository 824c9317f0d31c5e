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

The planner's parts: :mod:`~sprayavoid.mission.coverage_regions` (keep-out zones, transit and
line regions), :mod:`~sprayavoid.mission.coverage_slices` (lines, intervals, cells) and
:mod:`~sprayavoid.mission.coverage_paths` (shortest paths in the transit region); this module
chooses the direction, orders the cells, joins them into the route and re-exports the parts'
public names.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from .coverage_paths import _path_length, _Visibility, _visibility_of
from .coverage_regions import QUAD_SEGS, keep_out_zones, plan_regions  # noqa: F401 (QUAD_SEGS re-exported)
from .coverage_slices import INSIDE_TOL_M, MIN_LINE_M, LastLine, _cells, _slice, _unit  # noqa: F401 (MIN_LINE_M re-exported)

#: Extra directions tried by ``direction_deg = "auto"``, deg.
AUTO_STEP_DEG = 5.0

Segment = tuple[tuple[float, float], tuple[float, float]]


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
    _check_plan_args(path_gap_m, keep_out_buffer_m, edge_offset_m)
    if direction_deg == "auto":
        direction_deg = best_direction(field, path_gap_m, keep_out_buffer_m=keep_out_buffer_m,
                                       edge_offset_m=edge_offset_m, last_line=last_line, keep_out=keep_out)
    direction_deg = float(direction_deg)
    transit, line_region = plan_regions(field, keep_out_buffer_m, edge_offset_m, keep_out)
    zones = keep_out_zones(field, keep_out)
    field = shapely.normalize(Polygon(field.exterior).difference(shapely.union_all(zones)) if zones else field)
    by_cell = _lines_by_cell(line_region, direction_deg, path_gap_m, last_line)
    vis = _visibility_of(shapely.to_wkb(transit))
    if start_xy is None:
        x0, _, _, y1 = field.bounds
        start_xy = (x0, y1)
    order = _order_cells(by_cell, vis, start_xy)
    route, spray, flown_lines, line_cell = _join_route(order, vis, line_region)
    return CoveragePlan(
        field=field,
        transit=transit,
        line_region=line_region,
        direction_deg=direction_deg,
        lines=tuple(flown_lines),
        line_cell=tuple(line_cell),
        cells=_cell_regions(by_cell, line_region, path_gap_m),
        route_xy=np.array(route),
        spray=tuple(spray),
        path_gap_m=float(path_gap_m),
    )


def _check_plan_args(path_gap_m: float, keep_out_buffer_m: float, edge_offset_m: float) -> None:
    """Raise ValueError on a non-positive gap or a negative buffer or edge offset."""
    if not (math.isfinite(path_gap_m) and path_gap_m > 0.0):
        raise ValueError(f"path_gap_m must be > 0, got {path_gap_m}")
    for name, v in (("keep_out_buffer_m", keep_out_buffer_m), ("edge_offset_m", edge_offset_m)):
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name} must be >= 0, got {v}")


def _lines_by_cell(line_region: BaseGeometry, direction_deg: float, path_gap_m: float,
                   last_line: LastLine) -> dict[int, list[Segment]]:
    """The spray lines of each cell in sweep order, as world end points (u_min end first)."""
    c, s = _unit(direction_deg)
    uv, vs, intervals = _slice(line_region, c, s, path_gap_m, last_line)
    cell_of = _cells(uv, vs, intervals)

    def world(u: float, v: float) -> tuple[float, float]:
        return (u * c - v * s + 0.0, u * s + v * c + 0.0)

    by_cell: dict[int, list[Segment]] = {}
    for k, iv in enumerate(intervals):
        for j, (a, b) in enumerate(iv):
            by_cell.setdefault(cell_of[k][j], []).append((world(a, vs[k]), world(b, vs[k])))
    if not by_cell:
        raise ValueError("no spray line fits in the field")
    return by_cell


def _cell_route(cell_lines: list[Segment], reverse: bool, flip: bool) -> list[Segment]:
    """A cell's lines in flight order: from its last line first (``reverse``), the first one flown
    from its u_max end (``flip``), and alternating directions."""
    ls = cell_lines[::-1] if reverse else list(cell_lines)
    out = []
    for i, (p, q) in enumerate(ls):
        fwd = (i % 2 == 0) != flip
        out.append((p, q) if fwd else (q, p))
    return out


def _order_cells(by_cell: dict[int, list[Segment]], vis: _Visibility,
                 start_xy: Sequence[float]) -> list[tuple[int, list[Segment]]]:
    """The cells in flight order, each with its lines as flown: greedily the cell and entry with the
    shortest connection (straight from the start point, then a shortest path in the transit region)."""
    cur = np.asarray(start_xy, dtype=float)
    remaining = set(by_cell)
    order: list[tuple[int, list]] = []
    first = True
    while remaining:
        best = None
        for cid in sorted(remaining):
            for reverse in (False, True):
                for flip in (False, True):
                    lines = _cell_route(by_cell[cid], reverse, flip)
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
    return order


def _join_route(order: list[tuple[int, list[Segment]]], vis: _Visibility, line_region: BaseGeometry
                ) -> tuple[list[np.ndarray], list[bool], list[Segment], list[int]]:
    """(route points, spray flag of each segment, lines as flown, cell of each line): the ordered
    cells' lines joined by turns (straight and spraying inside the line region, otherwise a
    shortest path that does not spray) and by connections between cells (not spraying)."""
    line_test = line_region.buffer(INSIDE_TOL_M, quad_segs=1, join_style="mitre")
    shapely.prepare(line_test)
    route: list[np.ndarray] = []
    spray: list[bool] = []
    flown_lines: list[Segment] = []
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
    return route, spray, flown_lines, line_cell


def _cell_regions(by_cell: dict[int, list[Segment]], line_region: BaseGeometry, path_gap_m: float
                  ) -> tuple[BaseGeometry, ...]:
    """Each cell's region: its lines' strips of width ``path_gap_m`` in the line region."""
    h = 0.5 * path_gap_m
    cells = []
    for cid in sorted(by_cell):
        strips = [LineString(pq).buffer(h, cap_style="flat") for pq in by_cell[cid]]
        cells.append(shapely.union_all(strips).intersection(line_region))
    return tuple(cells)


def field_with_holes(outer: Sequence[Sequence[float]], holes: Sequence[Sequence[Sequence[float]]] = ()) -> Polygon:
    """A shapely field polygon from an outer ring and keep-out rings (vertex lists, m)."""
    return Polygon([tuple(map(float, p)) for p in outer], [[tuple(map(float, p)) for p in h] for h in holes])


__all__ = ["CoveragePlan", "best_direction", "count_lines", "field_with_holes", "plan_coverage", "plan_regions"]
