"""Spray coverage (SPEC §9, Eqs 30–31) with shapely.

The swath of a path is its buffer by L_SP/2 with square caps and mitre joins. For the paper's
boustrophedon routes the ideal region is then exactly the (X_M + L_SP) × (Y_M + L_SP)
rectangle of Eq 30 (704, 645, 588 m² for 4, 3, 2 m gaps).

Rules that make the swath well defined for real (dense, noisy) trajectories:

- The sprayed region is the union of the swaths of the *spraying runs* — maximal stretches of
  consecutive samples with the sprayer on. A run of one sample is a square of side L_SP.
- A path that turns by more than 90° at a vertex (a stop and reverse) is split there, and each
  side gets a square cap. A mitre join would otherwise shoot a spike up to GEOS's mitre limit
  (5 × L_SP/2) past a near-reversal, and an exact reversal would get no cap at all. At exactly
  90° both give the same square corner, so the rule is continuous; for turns up to 90° the
  mitre ratio is at most √2, well below the mitre limit.
- Dense trajectories (1 kHz, ~400 k points for a 390 s mission) are decimated first with the
  Douglas–Peucker algorithm (``shapely.simplify``) at ``tolerance_m`` (default 1 mm): every
  dropped sample lies within the tolerance of the kept polyline, so the swath boundary moves
  by at most the tolerance and the area error is bounded by tolerance × swath perimeter
  (in practice far below it: the deviations have both signs and straight stretches collapse
  exactly). Measured on a synthetic 390 s, 1 kHz, 2 m-gap mission with rounded corners and
  sidesteps, the covered area differs from the undecimated result by about 2e-5 m²
  (3e-6 % of the 588 m² ideal area).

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


def _split_sharp(xy: np.ndarray) -> list[np.ndarray]:
    """Split a polyline at vertices where it turns by more than 90°."""
    if len(xy) < 3:
        return [xy]
    d = np.diff(xy, axis=0)
    cos = np.einsum("ij,ij->i", d[:-1], d[1:])  # sign of cos(turn) at vertices 1..n-2
    cut = np.flatnonzero(cos < _SPLIT_COS * np.hypot(*d[:-1].T) * np.hypot(*d[1:].T)) + 1
    if cut.size == 0:
        return [xy]
    bounds = np.concatenate(([0], cut, [len(xy) - 1]))
    return [xy[a : b + 1] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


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
            line = shapely.simplify(shapely.linestrings(xy), 0.5 * tolerance_m, preserve_topology=False)
            simplified = shapely.get_coordinates(line)
            if len(simplified) >= 2:
                xy = simplified
        xy = _dedup(xy)
        if len(xy) == 1:
            geoms.append(shapely.points(xy[0]))
            continue
        geoms.extend(shapely.linestrings(piece) for piece in _split_sharp(xy))
    if not geoms:
        return shapely.Polygon()
    buffers = shapely.buffer(np.asarray(geoms, dtype=object), 0.5 * width_m, cap_style="square", join_style="mitre")
    return shapely.union_all(buffers)


def ideal_region(mission: Mission) -> BaseGeometry:
    """Swath of the ideal spray path: the legs (waypoints 1 … N−1), without the vertical takeoff.

    Empty for a mission without legs.
    """
    if not mission.legs:
        return shapely.Polygon()
    return swath([mission.spray_path_xy], mission.path_gap_m)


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
