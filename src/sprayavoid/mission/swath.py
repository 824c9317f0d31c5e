"""The region a sprayer covers along horizontal paths: each path buffered by half the swath width
(square caps, mitre joins), split at turns sharper than 90°. Used by the coverage metric
(:mod:`sprayavoid.metrics.coverage`, docs/method.md §9) and by the live missed-area map of a flight.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

__all__ = ["DEFAULT_TOLERANCE_M", "swath"]

#: Default decimation tolerance for flown paths, m.
DEFAULT_TOLERANCE_M = 1e-3
#: Turns sharper than this (cosine of the turn angle below it) split a run: 90° plus a hair.
_SPLIT_COS = -1e-9
#: Scale of the hairpin test, as a fraction of the swath width (5 × GEOS's 1 % input simplification of d).
_SHARP_SCALE = 0.025
#: Mitre limit: a 90° corner needs √2; anything sharper has been split, this only bounds leftovers.
_MITRE_LIMIT = 2.0
#: Consecutive samples closer than this are merged before building lines, m.
_DUP_M = 1e-9



def _dedup(xy: np.ndarray) -> np.ndarray:
    if len(xy) < 2:
        return xy
    step = np.hypot(*np.diff(xy, axis=0).T)
    keep = np.concatenate(([True], step > _DUP_M))
    return xy[keep]


def _chunk_decimate(xy: np.ndarray, tolerance_m: float, chunk: int = 32) -> np.ndarray:
    """Cheap first decimation pass: a chunk of ``chunk`` + 1 consecutive samples whose interior
    points all lie within ``tolerance_m`` of the chord between its end samples keeps only its
    ends. Vectorised; every dropped sample stays within the tolerance of the result."""
    n = len(xy)
    m = (n - 1) // chunk
    if m < 2:
        return xy
    end = m * chunk
    a = xy[0:end:chunk]  # chunk starts (m, 2)
    b = xy[chunk : end + 1 : chunk]  # chunk ends (m, 2)
    body = xy[:end].reshape(m, chunk, 2)  # each chunk's samples, first = start
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    rel = body - a[:, None, :]
    cross = np.abs(rel[..., 0] * d[:, None, 1] - rel[..., 1] * d[:, None, 0])
    along = rel[..., 0] * d[:, None, 0] + rel[..., 1] * d[:, None, 1]
    inside = (along >= 0.0) & (along <= (length * length)[:, None])
    ok = (length > 0.0) & np.all(inside & (cross <= tolerance_m * length[:, None]), axis=1)
    keep = np.ones(n, dtype=bool)
    keep[:end].reshape(m, chunk)[ok, 1:] = False
    return xy[keep]


def _split_sharp(xy: np.ndarray, scale_m: float) -> list[np.ndarray]:
    """Split a polyline where it reverses: turns by more than 90° at a vertex or within ``scale_m``.

    A vertex is sharp when the turn between its adjacent segments, or between the chords to
    the points ``scale_m`` back and ahead along the path, exceeds 90°: the second test finds
    stop-and-reverse hairpins spread over many short segments, which GEOS's own input
    simplification (at 1 % of the buffer distance) would otherwise fold into a sharp
    reversal with a long mitre spike. Each run of sharp vertices joined by segments no longer
    than 2 ``scale_m`` (the hairpin) is removed:
    the piece before it is extended straight along its last direction to the hairpin's
    farthest reach, the piece after it likewise backwards, and each gets its own square cap.
    For a single sharp vertex this is just a split at that vertex.
    """
    n = len(xy)
    if n < 3:
        return [xy]
    d = np.diff(xy, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    s = np.concatenate(([0.0], np.cumsum(seg)))
    cos_v = np.einsum("ij,ij->i", d[:-1], d[1:]) / (seg[:-1] * seg[1:])  # vertices 1 … n−2
    si = s[1:-1]
    sb = np.maximum(si - scale_m, 0.0)
    sf = np.minimum(si + scale_m, s[-1])
    back = np.column_stack((np.interp(sb, s, xy[:, 0]), np.interp(sb, s, xy[:, 1])))
    fwd = np.column_stack((np.interp(sf, s, xy[:, 0]), np.interp(sf, s, xy[:, 1])))
    u = xy[1:-1] - back
    v = fwd - xy[1:-1]
    nu, nv = np.hypot(u[:, 0], u[:, 1]), np.hypot(v[:, 0], v[:, 1])
    cos_c = np.einsum("ij,ij->i", u, v) / np.maximum(nu * nv, 1e-300)
    sharp = np.minimum(cos_v, cos_c) < _SPLIT_COS
    if not sharp.any():
        return [xy]
    # runs of sharp vertices joined by short segments (≤ 2 scale): one hairpin each
    idx = np.flatnonzero(sharp) + 1  # sharp vertices, as indices into xy
    new_run = np.ones(len(idx), dtype=bool)
    new_run[1:] = (np.diff(idx) > 1) | (seg[idx[:-1]] > 2.0 * scale_m)
    firsts = idx[new_run]
    lasts = idx[np.concatenate((new_run[1:], [True]))]
    pieces: list[np.ndarray] = []
    head: np.ndarray | None = None  # moved start point of the current piece, if any
    start = 0
    short = 2.0 * scale_m
    for f, la in zip(firsts, lasts, strict=True):
        # the hairpin's entry and exit vertices: a long segment into or out of it is kept
        i0 = f - 1 if seg[f - 1] <= short else f
        i1 = la + 1 if seg[la] <= short else la
        i0 = max(i0, start)
        tip = xy[i0 + 1 : i1]  # the dropped vertices (possibly none)
        u1 = d[i0 - 1] / seg[i0 - 1] if i0 >= 1 else d[i0] / seg[i0]
        reach = max(0.0, float(np.max((tip - xy[i0]) @ u1))) if len(tip) else 0.0
        body = xy[start : i0 + 1] if head is None else np.vstack((head, xy[start : i0 + 1]))
        pieces.append(np.vstack((body, xy[i0] + reach * u1)))
        u2 = d[i1] / seg[i1] if i1 <= n - 2 else d[i1 - 1] / seg[i1 - 1]
        reach = max(0.0, float(np.max((xy[i1] - tip) @ u2))) if len(tip) else 0.0
        head = xy[i1] - reach * u2
        start = i1
    pieces.append(np.vstack((head, xy[start:])))
    return pieces


def swath(paths_xy: list[np.ndarray], width_m: float, tolerance_m: float = 0.0) -> BaseGeometry:
    """Union of the swaths of horizontal polylines (each (n, 2), n ≥ 1) of total width ``width_m``.

    Each polyline is decimated at ``tolerance_m`` (0: exact), split at turns sharper than 90°,
    and buffered by ``width_m / 2`` with square caps and mitre joins.
    """
    if not width_m > 0.0:
        raise ValueError(f"swath width must be > 0, got {width_m}")
    geoms = []
    for raw in paths_xy:
        xy = np.asarray(raw, dtype=float).reshape(-1, 2)
        if len(xy) == 0:
            continue
        if tolerance_m > 0.0 and len(xy) > 2:
            xy = _chunk_decimate(xy, 0.5 * tolerance_m)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):  # see below
                line = shapely.simplify(shapely.linestrings(xy), 0.5 * tolerance_m, preserve_topology=False)
            simplified = shapely.get_coordinates(line)
            if len(simplified) >= 2:
                xy = simplified
        xy = _dedup(xy)
        if len(xy) == 1:
            geoms.append(shapely.points(xy[0]))
            continue
        for piece in _split_sharp(xy, _SHARP_SCALE * width_m):
            piece = _dedup(piece)
            geoms.append(shapely.points(piece[0]) if len(piece) == 1 else shapely.linestrings(piece))
    if not geoms:
        return shapely.Polygon()
    # GEOS may raise floating-point flags on near-degenerate input (e.g. a segment 1e-80 m off
    # axis); they carry no error information, the result is valid
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        buffers = shapely.buffer(
            np.asarray(geoms, dtype=object), 0.5 * width_m, cap_style="square", join_style="mitre", mitre_limit=_MITRE_LIMIT
        )
    return shapely.union_all(buffers)
