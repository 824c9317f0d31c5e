"""The slice form of the boustrophedon decomposition: spray lines and the cells they form.

The geometry :mod:`sprayavoid.mission.coverage_plan` plans on, in the line frame (u along the
lines, v to their left): where the lines of a region lie (:func:`_slice`, offsets half a gap in,
then every gap), how each line is cut into intervals, and which cell every interval belongs to
(:func:`_cells`, Choset's split and merge events evaluated between consecutive lines).
"""

from __future__ import annotations

import math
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
#: Relative tolerance deciding whether the width is a whole multiple of the gap.
_MULTIPLE_TOL = 1e-9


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
