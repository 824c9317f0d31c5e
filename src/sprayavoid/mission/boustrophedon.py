"""Boustrophedon (back-and-forth) spray routes over a rectangular or convex field (docs/method.md §8, §10).

The route is a set of parallel spray lines, ``path_gap_m`` apart, flown in alternating
directions and joined end to start. The rules, chosen so that the paper's Table 5 comes out
exactly:

- Lines run along ``direction_deg`` (counter-clockwise from world x; default 0 = along x).
- The first line lies on the field's edge (``edge_offset_m = 0``, as in the paper, where the
  swath spills L_SP/2 outside the field); set ``edge_offset_m = path_gap_m / 2`` to keep the
  swath inside the field instead.
- The sweep starts at the side of the field nearest ``start_corner`` (a corner of the field's
  world-axis bounding box — ``"sw"``, ``"se"``, ``"nw"``, ``"ne"`` — or an explicit point), and
  the first line is flown from its end nearest that point.
- Lines are spaced by ``path_gap_m``. When the field width is not a multiple of the gap,
  ``last_line = "far_edge"`` (default) adds a last line on the far edge, closer than one gap
  to the previous one, so the whole field is sprayed; ``last_line = "within"`` keeps only the
  lines at whole multiples of the gap (the last strip may then be only partly covered).
- Each line is clipped to the (convex) field; lines that touch the field in a single point
  are dropped.
- Waypoint 0 is the first line's start on the ground (z = 0), waypoint 1 the point above it
  at ``altitude_m`` (the vertical takeoff), then the lines' ends in flight order.

Concave fields and fields with keep-out holes are planned by :mod:`sprayavoid.mission.coverage_plan`.

>>> wp = boustrophedon_waypoints(rectangle(-20, 20, -12, 0), 4.0, altitude_m=3.0, start_corner="nw")
>>> wp[:5].tolist()
[[-20.0, 0.0, 0.0], [-20.0, 0.0, 3.0], [20.0, 0.0, 3.0], [20.0, -4.0, 3.0], [-20.0, -4.0, 3.0]]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import Polygon

from ..world.specs import FieldSpec
from .waypoints import Mission

Corner = Literal["sw", "se", "nw", "ne"]
LastLine = Literal["far_edge", "within"]
FieldLike = Polygon | FieldSpec | Sequence[Sequence[float]]

#: Relative tolerance deciding whether the field width is a whole multiple of the gap.
_MULTIPLE_TOL = 1e-9
#: Lines shorter than this after clipping are dropped, m.
_MIN_LINE_M = 1e-9


def rectangle(x_min: float, x_max: float, y_min: float, y_max: float) -> Polygon:
    """Axis-aligned rectangular field."""
    if not (x_min < x_max and y_min < y_max):
        raise ValueError(f"rectangle needs x_min < x_max and y_min < y_max, got {x_min, x_max, y_min, y_max}")
    return Polygon([(x_min, y_min), (x_max, y_min), (x_max, y_max), (x_min, y_max)])


def field_polygon(field: FieldLike) -> Polygon:
    """A shapely polygon from a :class:`FieldSpec`, a polygon or a vertex list."""
    if isinstance(field, FieldSpec):
        return Polygon(field.boundary_m)
    if isinstance(field, Polygon):
        return field
    return Polygon([tuple(map(float, p)) for p in field])


def _unit(direction_deg: float) -> tuple[float, float]:
    """cos/sin of the line direction, exact at multiples of 90°."""
    a = math.radians(direction_deg)
    c, s = math.cos(a), math.sin(a)
    c = 0.0 if abs(c) < 1e-15 else c
    s = 0.0 if abs(s) < 1e-15 else s
    return c, s


def _check_convex(poly: Polygon) -> None:
    if poly.is_empty or not poly.is_valid or poly.area <= 0.0:
        raise ValueError("the field must be a valid polygon with positive area")
    if len(poly.interiors):
        raise ValueError("the field must not have holes")
    hull = poly.convex_hull.area
    if hull - poly.area > 1e-9 * max(1.0, hull):
        raise ValueError("the boustrophedon generator needs a convex field (plan a concave one with coverage_plan.plan_coverage)")


def _line_positions(v_lo: float, v_hi: float, gap: float, offset: float, last_line: LastLine) -> list[float]:
    """Offsets of the lines from the start side (0 … width), in sweep order."""
    width = (v_hi - v_lo) - 2.0 * offset
    if width < -_MULTIPLE_TOL * max(1.0, v_hi - v_lo):
        raise ValueError(f"the field is narrower ({v_hi - v_lo:g} m) than twice the edge offset ({offset:g} m)")
    width = max(width, 0.0)
    n = int(math.floor(width / gap + _MULTIPLE_TOL)) + 1
    pos = [offset + k * gap for k in range(n)]
    remainder = width - (n - 1) * gap
    if last_line == "far_edge" and remainder > _MULTIPLE_TOL * max(1.0, width):
        pos.append(offset + width)
    return pos


def _clip(uv: np.ndarray, v: float) -> tuple[float, float] | None:
    """[u_min, u_max] of the convex polygon ``uv`` (closed ring, (M, 2)) along the line v = const."""
    us: list[float] = []
    scale = max(1.0, float(np.max(np.abs(uv))))
    tol = 1e-12 * scale
    for (u0, v0), (u1, v1) in zip(uv[:-1], uv[1:], strict=True):
        d0, d1 = v0 - v, v1 - v
        on0, on1 = abs(d0) <= tol, abs(d1) <= tol
        if on0:
            us.append(float(u0))
        if on1:
            us.append(float(u1))
        if not on0 and not on1 and d0 * d1 < 0.0:
            us.append(float(u0 + (v - v0) / (v1 - v0) * (u1 - u0)))
    if not us:
        return None
    return min(us), max(us)


def boustrophedon_waypoints(
    field: FieldLike,
    path_gap_m: float,
    *,
    altitude_m: float,
    start_corner: Corner | Sequence[float] = "nw",
    direction_deg: float = 0.0,
    last_line: LastLine = "far_edge",
    edge_offset_m: float = 0.0,
) -> np.ndarray:
    """Waypoints (N, 3) of a boustrophedon route over a convex field; see the module doc for the rules.

    Parameters
    ----------
    field: rectangle or convex polygon (shapely polygon, :class:`FieldSpec` or vertex list), m
    path_gap_m: L_SP, the distance between adjacent lines, m (> 0)
    altitude_m: flight altitude of the lines, m (> 0)
    start_corner: ``"sw"``, ``"se"``, ``"nw"``, ``"ne"`` (corners of the field's bounding box) or an (x, y) point
    direction_deg: direction of the lines, counter-clockwise from world x, deg
    last_line: ``"far_edge"`` or ``"within"`` — what to do when the width is not a multiple of the gap
    edge_offset_m: distance of the first and last line from the field's edges, m (≥ 0)
    """
    if not (math.isfinite(path_gap_m) and path_gap_m > 0.0):
        raise ValueError(f"path_gap_m must be > 0, got {path_gap_m}")
    if not (math.isfinite(altitude_m) and altitude_m > 0.0):
        raise ValueError(f"altitude_m must be > 0, got {altitude_m}")
    if not (math.isfinite(edge_offset_m) and edge_offset_m >= 0.0):
        raise ValueError(f"edge_offset_m must be >= 0, got {edge_offset_m}")
    if last_line not in ("far_edge", "within"):
        raise ValueError(f"last_line must be 'far_edge' or 'within', got {last_line!r}")
    poly = shapely.normalize(field_polygon(field))
    _check_convex(poly)

    c, s = _unit(direction_deg)
    xy = np.asarray(poly.exterior.coords, dtype=float)
    # line frame: u along the lines, v to their left
    uv = np.column_stack((xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c))

    x0, y0, x1, y1 = poly.bounds
    if isinstance(start_corner, str):
        corners = {"sw": (x0, y0), "se": (x1, y0), "nw": (x0, y1), "ne": (x1, y1)}
        if start_corner not in corners:
            raise ValueError(f"start_corner must be one of sw, se, nw, ne or an (x, y) point, got {start_corner!r}")
        px, py = corners[start_corner]
    else:
        px, py = (float(v) for v in start_corner)
    pu, pv = px * c + py * s, -px * s + py * c

    v_lo, v_hi = float(uv[:, 1].min()), float(uv[:, 1].max())
    from_hi = abs(pv - v_hi) <= abs(pv - v_lo)
    offsets = _line_positions(v_lo, v_hi, path_gap_m, edge_offset_m, last_line)
    lines: list[tuple[float, float, float]] = []  # (v, u_from, u_to) before alternation
    for off in offsets:
        v = v_hi - off if from_hi else v_lo + off
        v = min(max(v, v_lo), v_hi)
        span = _clip(uv, v)
        if span is None or span[1] - span[0] < _MIN_LINE_M:
            continue
        lines.append((v, span[0], span[1]))
    if not lines:
        raise ValueError("no spray line fits in the field")

    first_forward = abs(pu - lines[0][1]) <= abs(pu - lines[0][2])
    pts_uv: list[tuple[float, float]] = []
    for i, (v, ua, ub) in enumerate(lines):
        forward = first_forward if i % 2 == 0 else not first_forward
        pts_uv += [(ua, v), (ub, v)] if forward else [(ub, v), (ua, v)]

    def world(u: float, v: float) -> tuple[float, float]:
        return (u * c - v * s, u * s + v * c)

    route = [world(u, v) for u, v in pts_uv]
    sx, sy = route[0]
    wps = [(sx, sy, 0.0), (sx, sy, float(altitude_m))] + [(x, y, float(altitude_m)) for x, y in route[1:]]
    out = np.array(wps, dtype=float)
    out += 0.0  # no negative zeros
    return out


def boustrophedon_mission(
    field: FieldLike,
    path_gap_m: float,
    speed_mps: float,
    *,
    altitude_m: float,
    start_corner: Corner | Sequence[float] = "nw",
    direction_deg: float = 0.0,
    last_line: LastLine = "far_edge",
    edge_offset_m: float = 0.0,
    takeoff_hold_s: float = 5.0,
) -> Mission:
    """A :class:`Mission` over the boustrophedon route, with swath width = ``path_gap_m``."""
    wp = boustrophedon_waypoints(
        field,
        path_gap_m,
        altitude_m=altitude_m,
        start_corner=start_corner,
        direction_deg=direction_deg,
        last_line=last_line,
        edge_offset_m=edge_offset_m,
    )
    return Mission(wp, speed_mps=speed_mps, path_gap_m=path_gap_m, takeoff_hold_s=takeoff_hold_s)
