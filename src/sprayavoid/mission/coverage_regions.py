"""The regions a coverage route is planned in: keep-out zones, transit region, line region.

The keep-out zones (a field's interior rings and extra polygons) are grown by the safe distance;
the *transit region* is the field minus them (the whole route lies in it), the *line region* the
transit region shrunk from the outer edge by the headland offset (the spray lines lie in it).
See :mod:`sprayavoid.mission.coverage_plan`.
"""

from __future__ import annotations

from collections.abc import Sequence

import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .coverage_slices import _polys

#: Segments per quarter circle when buffering holes.
QUAD_SEGS = 4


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
