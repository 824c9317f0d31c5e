"""Spray coverage (SPEC §9, Eqs 30–31) with shapely.

The swath of a path is its buffer by L_SP/2 with square caps and mitre joins. For the paper's
boustrophedon routes the ideal region is then exactly the (X_M + L_SP) × (Y_M + L_SP)
rectangle of Eq 30 (704, 645, 588 m² for 4, 3, 2 m gaps).

Rules that make the swath well defined for real (dense, noisy) trajectories:

- The sprayed region is the union of the swaths of the *spraying runs* — maximal stretches of
  consecutive samples with the sprayer on. A run of one sample is a square of side L_SP.
- A path that turns by more than 90° (a stop and reverse) is split there and each side gets a
  square cap. The turn is measured both at each vertex and between the chords to the points
  L_SP/40 (5 × GEOS's internal 1 % input simplification of L_SP/2) back and ahead, so a
  hairpin spread over many millimetre segments — a vehicle overshooting a waypoint and
  coming back — counts as one reversal. Without this, a mitre join would shoot a spike up
  to the mitre limit past a near-reversal, and an exact reversal would get no cap at all. At
  exactly 90° both rules give the same square corner, so the rule is continuous; joins
  sharper than that never reach GEOS, and a mitre limit of 2 bounds any leftover. (Outside
  the ideal region, where nothing is counted, the unclipped ``sprayed`` geometry may keep
  small leftovers of this kind around the vehicle's corner manoeuvres.)
- Dense trajectories (1 kHz, ~300–400 k points for the longest paper mission) are decimated
  first: a vectorised chunk pass, then Douglas–Peucker (``shapely.simplify``), each at half of
  ``tolerance_m`` (default 1 mm). Every dropped sample lies within the tolerance of the kept
  polyline, so the swath boundary moves by at most the tolerance; the area error is bounded
  by tolerance × boundary length and is far below it in practice (deviations have both signs,
  straight stretches collapse exactly).

Measured accuracy and speed (2 cores, shared):

- closed-loop 2 m-gap mission at 100 % liquid, 297 459 samples at 1 kHz (297 s): covered area
  557.2845 m² decimated vs 557.2866 m² undecimated (−0.002 m², 4e-4 % of A_CI); 16 ms vs 1.5 s
  (tolerances from 0.1 to 10 mm all agree within 0.004 m²);
- synthetic 390 s, 1 kHz (390 000 samples) 2 m-gap route with rounded corners and sidesteps:
  +0.0005 m² (1e-4 % of A_CI) in 14 ms; with a 2 cm, 3 s cross-track wobble added, +0.044 m²
  (0.008 %) in 20 ms;
- against an independent 5 cm raster of the same rule, cell by cell identical, and the area
  within 0.02 % (the raster's own sampling error) on rotated scenes (tests/test_metrics_coverage.py).

>>> import numpy as np
>>> from sprayavoid.mission import boustrophedon_mission, rectangle
>>> m = boustrophedon_mission(rectangle(-20, 20, -12, 0), 4.0, 5.0, altitude_m=3.0)
>>> round(ideal_region(m).area, 6)
704.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..mission.waypoints import Mission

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


@dataclass(frozen=True)
class CoverageResult:
    """Coverage of one flight (SPEC §9).

    Attributes
    ----------
    coverage_pct: A_CP = 100 A_C / A_CI (Eq 31), %
    coverage_area_m2: A_C, area of the sprayed region inside the ideal region, m²
    ideal_area_m2: A_CI, area of the ideal region (Eq 30 for boustrophedon routes), m²
    ideal: the ideal region
    sprayed: the whole sprayed region (not clipped to the ideal region)
    covered: ``sprayed ∩ ideal``
    uncovered: ``ideal − sprayed``
    """

    coverage_pct: float
    coverage_area_m2: float
    ideal_area_m2: float
    ideal: BaseGeometry
    sprayed: BaseGeometry
    covered: BaseGeometry
    uncovered: BaseGeometry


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


def ideal_region(mission: Mission) -> BaseGeometry:
    """Swath of the ideal spray path: the legs (waypoints 1 … N−1), without the vertical takeoff.

    For a coverage route over a field with keep-out zones (docs/fields.md) only the spraying legs
    count (the connections between cells do not spray), each run of consecutive spraying legs
    being one path, and the keep-out zones are taken out. Empty for a mission without legs.
    """
    if not mission.legs:
        return shapely.Polygon()
    if mission.spray_legs is None and not mission.keep_out:
        return swath([mission.spray_path_xy], mission.path_gap_m)
    runs = mission.spray_runs_xy
    if not runs:
        return shapely.Polygon()
    region = swath(runs, mission.path_gap_m)
    if mission.keep_out:
        region = shapely.difference(region, shapely.union_all(list(mission.keep_out)))
    return region


def spraying_runs(xy: np.ndarray, spraying: np.ndarray) -> list[np.ndarray]:
    """Split a horizontal path (N, 2) into its runs of consecutive spraying samples."""
    xy = np.asarray(xy, dtype=float)
    on = np.asarray(spraying, dtype=bool)
    if xy.ndim != 2 or xy.shape[1] != 2 or on.shape != (xy.shape[0],):
        raise ValueError(f"need xy of shape (N, 2) and spraying of shape (N,), got {xy.shape} and {on.shape}")
    edges = np.diff(np.concatenate(([0], on.view(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return [xy[a:b] for a, b in zip(starts, stops, strict=True)]


def sprayed_region(
    xy: np.ndarray, spraying: np.ndarray, path_gap_m: float, tolerance_m: float = DEFAULT_TOLERANCE_M
) -> BaseGeometry:
    """Region sprayed by a flown horizontal path ``xy`` (N, 2) with sprayer flags ``spraying`` (N,)."""
    return swath(spraying_runs(xy, spraying), path_gap_m, tolerance_m)


def coverage(
    mission: Mission,
    xy: np.ndarray,
    spraying: np.ndarray,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
) -> CoverageResult:
    """Coverage of a flown path against the mission's ideal region (Eqs 30–31).

    ``coverage_pct`` is NaN when the mission has no legs (no ideal region).
    """
    ideal = ideal_region(mission)
    sprayed = sprayed_region(xy, spraying, mission.path_gap_m, tolerance_m)
    covered = shapely.intersection(sprayed, ideal)
    uncovered = shapely.difference(ideal, sprayed)
    a_ideal = float(ideal.area)
    a_cov = float(covered.area)
    pct = 100.0 * a_cov / a_ideal if a_ideal > 0.0 else float("nan")
    return CoverageResult(pct, a_cov, a_ideal, ideal, sprayed, covered, uncovered)
