"""Spray coverage (docs/method.md §9, Eqs 30–31) with shapely.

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

import hashlib
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..mission.swath import DEFAULT_TOLERANCE_M, swath
from ..mission.waypoints import Mission


@dataclass(frozen=True)
class CoverageResult:
    """Coverage of one flight (docs/method.md §9).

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


#: the last few sprayed regions, by the content of their inputs (the summary and the spray
#: metrics of one run ask for the same region; shapely geometries are immutable, so sharing is safe)
_REGIONS: dict[bytes, BaseGeometry] = {}
_REGIONS_KEPT = 4


def sprayed_region(
    xy: np.ndarray, spraying: np.ndarray, path_gap_m: float, tolerance_m: float = DEFAULT_TOLERANCE_M
) -> BaseGeometry:
    """Region sprayed by a flown horizontal path ``xy`` (N, 2) with sprayer flags ``spraying`` (N,)."""
    xy = np.ascontiguousarray(xy, dtype=float)
    on = np.ascontiguousarray(spraying, dtype=bool)
    h = hashlib.blake2b(xy.tobytes(), digest_size=16)
    h.update(on.tobytes())
    h.update(np.array([path_gap_m, tolerance_m, xy.shape[0]], dtype=float).tobytes())
    key = h.digest()
    region = _REGIONS.get(key)
    if region is None:
        region = swath(spraying_runs(xy, on), path_gap_m, tolerance_m)
        if len(_REGIONS) >= _REGIONS_KEPT:
            _REGIONS.pop(next(iter(_REGIONS)))
        _REGIONS[key] = region
    return region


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
