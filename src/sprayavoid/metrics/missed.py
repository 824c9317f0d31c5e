"""Missed and doubly sprayed area (issue 11): what the paper's ACP (Eqs 30–31) does not say.

- ``sprayable``: the ideal region (Eq 30) minus the obstacle footprints — ground that can carry
  spray at all;
- ``sprayable_coverage_pct``: 100 × (sprayable ∩ sprayed) / sprayable;
- the uncovered pieces (sprayable − sprayed), each classified as a whole: *near an obstacle*
  when it comes within d_s + L_SP of a footprint (the strips an avoidance leaves beside and
  behind it, and the ring no centre line kept d_s away can reach), otherwise a *sliver*
  (between adjacent swaths: tracking errors, dry starts after a stop);
- ``overlap_m2``: area inside the ideal region sprayed by two passes or more, a pass being one
  leg's stretch of a spraying run (consecutive samples with the pump on): the dose there is
  doubled. The corners of a boustrophedon route count too: the short connection legs between
  lines, sprayed under the paper's rule, lie inside the lines' square caps;
- ``sprayed_outside_m2``: area sprayed outside the ideal region — onto the headland beyond the
  field's swath, and past it with run-ups (``mission.boustrophedon.run_up``): spray that may
  drift onto a neighbour's ground.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .coverage import DEFAULT_TOLERANCE_M, swath


@dataclass(frozen=True)
class MissedResult:
    sprayable_coverage_pct: float
    sprayable_area_m2: float
    missed_near_obstacles_m2: float
    missed_slivers_m2: float
    near: BaseGeometry  # the missed pieces near an obstacle
    slivers: BaseGeometry  # the other missed pieces


def sprayable_region(ideal: BaseGeometry, footprints) -> BaseGeometry:
    """The ideal region minus the obstacle footprints."""
    fps = [f for f in footprints if not f.is_empty]
    return shapely.difference(ideal, shapely.union_all(fps)) if fps else ideal


def _parts(geom: BaseGeometry) -> list[BaseGeometry]:
    if geom.is_empty:
        return []
    parts = list(getattr(geom, "geoms", [geom]))
    return [p for p in parts if isinstance(p, Polygon) and p.area > 0.0]


def missed_area(ideal: BaseGeometry, sprayed: BaseGeometry, footprints, safe_distance_m: float, width_m: float) -> MissedResult:
    """Sprayable coverage and the missed pieces, classified (module docstring)."""
    sprayable = sprayable_region(ideal, footprints)
    a_s = float(sprayable.area)
    covered = float(shapely.intersection(sprayable, sprayed).area)
    missed = shapely.difference(sprayable, sprayed)
    fps = [f for f in footprints if not f.is_empty]
    zone = shapely.union_all([f.buffer(safe_distance_m + width_m) for f in fps]) if fps else Polygon()
    near, sliver = [], []
    for p in _parts(missed):
        (near if not zone.is_empty and p.intersects(zone) else sliver).append(p)
    near_g = shapely.union_all(near) if near else Polygon()
    sliver_g = shapely.union_all(sliver) if sliver else Polygon()
    pct = 100.0 * covered / a_s if a_s > 0.0 else float("nan")
    return MissedResult(pct, a_s, float(near_g.area), float(sliver_g.area), near_g, sliver_g)


def pass_swaths(xy: np.ndarray, pump: np.ndarray, leg: np.ndarray, width_m: float,
                tolerance_m: float = DEFAULT_TOLERANCE_M) -> list[BaseGeometry]:
    """The swath of each pass: a leg's stretch of a spraying run."""
    on = np.asarray(pump, dtype=bool)
    leg = np.asarray(leg)
    key = np.where(on, leg, -1)
    change = np.flatnonzero(np.diff(key) != 0) + 1
    bounds = [0, *change.tolist(), len(on)]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        if b > a and on[a]:
            out.append(swath([xy[a:b]], width_m, tolerance_m))
    return out


def overlap_area(swaths: list[BaseGeometry], ideal: BaseGeometry) -> float:
    """Area inside ``ideal`` covered by two swaths or more, m²."""
    if len(swaths) < 2:
        return 0.0
    tree = shapely.STRtree(swaths)
    pieces = []
    for i, g in enumerate(swaths):
        for j in tree.query(g, predicate="intersects"):
            if j > i:
                inter = shapely.intersection(g, swaths[j])
                if inter.area > 0.0:
                    pieces.append(inter)
    if not pieces:
        return 0.0
    return float(shapely.intersection(shapely.union_all(pieces), ideal).area)


#: the summary keys of :func:`spray_metrics`, in order
SPRAY_KEYS = (
    "sprayable_coverage_pct", "sprayable_area_m2", "missed_near_obstacles_m2", "missed_slivers_m2", "overlap_m2",
    "sprayed_outside_m2", "patch", "coverage_before_patch_pct", "sprayable_coverage_before_patch_pct",
    "missed_near_obstacles_before_patch_m2", "missed_slivers_before_patch_m2", "lines_time_s", "patch_time_s",
    "patch_time_pct", "patch_length_m", "patch_pieces", "patch_passes", "patch_unreachable_m2",
)


def _f(v) -> float | None:
    return float(v) if v is not None and np.isfinite(v) else None


def spray_metrics(traj, ideal: BaseGeometry, footprints, *, safe_distance_m: float, width_m: float,
                  patch: dict | None = None, tolerance_m: float = DEFAULT_TOLERANCE_M, overlap: bool = True) -> dict:
    """The ``summary.json`` keys :data:`SPRAY_KEYS` of a flight (``traj`` cut at its end).

    ``patch`` is the run's patch report (:meth:`~sprayavoid.sim.patch_phase.PatchPhase.report`),
    None when the patch is off; the "before" figures are those of the samples up to the end of
    the lines (``lines_time_s``). ``overlap`` off: ``overlap_m2`` is None (not computed)."""
    from .coverage import sprayed_region

    footprints = list(footprints)
    sprayed = sprayed_region(traj.xy, traj.spraying, width_m, tolerance_m)
    after = missed_area(ideal, sprayed, footprints, safe_distance_m, width_m)
    twice = overlap_area(pass_swaths(traj.xy, traj.spraying, traj.leg, width_m, tolerance_m), ideal) if overlap else None
    out: dict = {
        "sprayable_coverage_pct": _f(after.sprayable_coverage_pct),
        "sprayable_area_m2": _f(after.sprayable_area_m2),
        "missed_near_obstacles_m2": after.missed_near_obstacles_m2,
        "missed_slivers_m2": after.missed_slivers_m2,
        "overlap_m2": twice,
        "sprayed_outside_m2": float(shapely.difference(sprayed, ideal).area),
        "patch": "off",
    }
    out.update(dict.fromkeys(SPRAY_KEYS[7:], None))
    if patch is not None and patch.get("mode") == "end" and patch.get("lines_time_s") is not None:
        t_lines = float(patch["lines_time_s"])
        before = traj.until(t_lines)
        s_before = sprayed_region(before.xy, before.spraying, width_m, tolerance_m)
        b = missed_area(ideal, s_before, footprints, safe_distance_m, width_m)
        a_ideal = float(ideal.area)
        t_patch = patch.get("time_s")
        out.update({
            "patch": "end",
            "coverage_before_patch_pct": _f(100.0 * shapely.intersection(s_before, ideal).area / a_ideal) if a_ideal else None,
            "sprayable_coverage_before_patch_pct": _f(b.sprayable_coverage_pct),
            "missed_near_obstacles_before_patch_m2": b.missed_near_obstacles_m2,
            "missed_slivers_before_patch_m2": b.missed_slivers_m2,
            "lines_time_s": t_lines,
            "patch_time_s": _f(t_patch),
            "patch_time_pct": _f(100.0 * t_patch / t_lines) if t_patch is not None and t_lines > 0 else None,
            "patch_length_m": _f(patch.get("length_m")),
            "patch_pieces": int(patch.get("pieces", 0)),
            "patch_passes": int(patch.get("passes", 0)),
            "patch_unreachable_m2": _f(patch.get("unreachable_m2")),
        })
    elif patch is not None:
        out["patch"] = patch.get("mode", "off")
    assert tuple(out) == SPRAY_KEYS
    return out
