"""The patch route's passes: straight spray passes over one uncovered piece (docs/patch.md).

Steps 1–3 of :mod:`sprayavoid.mission.patch`: candidate directions per piece, the piece cut into
bands of the swath width, one pass per separate part of a band (clipped by the forbidden region,
the offset across the band covering most of it), the best direction, and the residual planned
again (:func:`_piece_passes`); :func:`pass_swath` is the swath such passes spray.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

#: bands overlap by twice this, so tracking errors of the flown passes leave no sliver, m
BAND_MARGIN_M = 0.15
#: the swath counted when planning is this much narrower on each side (tracking error), m
TRACK_TOL_M = 0.05
#: dry start of a pass: the pump starts once above its minimum speed for its on delay, m
RUN_UP_M = 0.6
#: shortest pass flown (the vehicle must reach the pump's minimum speed on it), m
MIN_PASS_M = 2.5
#: residual pieces smaller than this are not planned again, m²
RESIDUAL_MIN_M2 = 0.02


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


def _rotated(geom: BaseGeometry, angle: float, origin) -> BaseGeometry:
    """``geom`` rotated by ``angle`` (rad) about ``origin``, repaired when the rounding of the
    rotation made a valid polygon self-intersect (GEOS refuses set operations on it)."""
    out = affinity.rotate(geom, angle, origin=origin, use_radians=True)
    return out if out.is_valid else shapely.make_valid(out)


def _direction_passes(piece: Polygon, theta: float, width_m: float, forbidden: BaseGeometry,
                      run_up: float = RUN_UP_M, min_pass: float = MIN_PASS_M) -> list:
    """Passes along direction ``theta`` covering ``piece`` band by band, clipped by ``forbidden``.

    Each band's pass may sit anywhere across the band that still spans the band's slice of the
    piece; the offset whose clipped passes cover most of the slice is taken (beside an obstacle
    that is the one riding along the forbidden region's edge)."""
    c = piece.centroid
    rot = _rotated(piece, -theta, c)
    forb = _rotated(forbidden, -theta, c) if not forbidden.is_empty else forbidden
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
