"""Fields from GIS files: read GeoJSON, KML or WKT, project to local ENU metres, write a scenario.

A field comes from a farm-management or GIS tool as a Polygon (or a one-part MultiPolygon)
whose interior rings are keep-out zones, in WGS84 longitude/latitude or in a projected CRS
(``crs``, e.g. ``EPSG:32632``, or a GeoJSON file's own ``crs`` member; KML is always WGS84).
It is projected with pyproj to a local east-north-up frame:

- the source coordinates go to WGS84 longitude/latitude (EPSG:4326), then to geocentric
  Cartesian and to the topocentric (ENU) frame at the origin — the centre of the field's
  longitude/latitude bounding box, on the ellipsoid (h = 0). x is east, y north, in metres;
- the origin and the source CRS are written to the scenario's ``[geo]`` table, and
  :func:`to_lonlat` maps local results back.

Other features in the same file, or in separate files, are known obstacles and keep-out zones:
a feature's ``role`` property (GeoJSON ``properties``, KML ``ExtendedData``) is ``"field"``,
``"keep_out"`` or ``"obstacle"``; without it a polygon in the field file is the field and a point
is an obstacle. Obstacles are points with a ``diameter_m`` (cylinders) or polygons (their convex
hull becomes the footprint), with a ``height_m``.

Every problem with the input is a :class:`~sprayavoid.errors.ConfigError` naming the file, the
feature and what is allowed (the CLI prints it in one line and exits with code 2).

Reading the files is :mod:`~sprayavoid.mission.gis_read`, their CRS and the local frame
:mod:`~sprayavoid.mission.gis_crs`; this module picks the field, checks it, turns the features
into local metres and writes the scenario table, and re-exports the two modules' names.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import ConfigError
from .gis_crs import (  # noqa: F401 (re-exported)
    WGS84,
    LocalFrame,
    _lonlat_bounds,
    _same_crs,
    file_crs,
    resolve_crs,
    to_lonlat,
    to_wgs84,
)
from .gis_read import FORMATS, Feature, read_features  # noqa: F401 (FORMATS re-exported)

#: The largest field accepted: bounding-box diagonal, m (a sprayer drone field, not a county).
MAX_FIELD_EXTENT_M = 5000.0
#: The smallest field accepted: area, m².
MIN_FIELD_AREA_M2 = 1.0
#: Local coordinates are written rounded to this many decimals (0.1 mm).
DECIMALS = 4
#: Vertices closer than this to the simplified boundary are dropped, m.
DEFAULT_SIMPLIFY_M = 0.01
ROLES = ("field", "keep_out", "obstacle")


# --- the imported field --------------------------------------------------------------------
@dataclass(frozen=True)
class ImportedField:
    """A field, its keep-out zones and obstacles in local ENU metres, and the frame they are in."""

    frame: LocalFrame
    outer_m: list[tuple[float, float]]
    holes_m: list[list[tuple[float, float]]]
    obstacles: list[dict[str, Any]]
    source_file: str
    title: str = ""

    def polygon(self) -> Polygon:
        return Polygon(self.outer_m, self.holes_m)


def _check_valid(geom: BaseGeometry, what: str, path: Path) -> None:
    if geom.is_empty:
        raise ConfigError(f"{what} is empty", file=path)
    if not geom.is_valid:
        reason = shapely.is_valid_reason(geom)
        raise ConfigError(f"{what} is not a valid polygon ({reason}); fix the boundary (no self-intersection)", file=path)


def _ring(coords: np.ndarray, ccw: bool) -> list[tuple[float, float]]:
    ring = Polygon(coords)
    ring = shapely.geometry.polygon.orient(ring, 1.0 if ccw else -1.0)
    pts = np.asarray(ring.exterior.coords)[:-1]
    return [(round(float(x), DECIMALS) + 0.0, round(float(y), DECIMALS) + 0.0) for x, y in pts]


def _pick_field(features: list[Feature], path: Path, part: int | None) -> tuple[Feature, list[Feature], list[Feature]]:
    """(field, keep-out zones, obstacles) of the field file."""
    fields, keep, obst = [], [], []
    for f in features:
        role = f.role
        if role is not None and role not in ROLES:
            raise ConfigError(f"{f.label}: role {role!r} unknown; allowed: {', '.join(ROLES)}", file=path)
        gt = f.geometry.geom_type
        if role == "keep_out":
            keep.append(f)
        elif role == "obstacle" or (role is None and gt in ("Point", "MultiPoint")):
            obst.append(f)
        elif gt in ("Polygon", "MultiPolygon"):
            fields.append(f)
        elif role == "field" or gt not in ("LineString", "LinearRing"):
            raise ConfigError(f"{f.label}: a field must be a Polygon or MultiPolygon, got {gt}", file=path)
    if not fields:
        raise ConfigError("no field polygon found (a Polygon or MultiPolygon feature)", file=path)
    if len(fields) > 1:
        raise ConfigError(
            f"{len(fields)} field polygons found; keep one, or mark the others with role = \"keep_out\"", file=path
        )
    f = fields[0]
    geom = f.geometry
    if isinstance(geom, MultiPolygon):
        parts = list(geom.geoms)
        if part is None and len(parts) > 1:
            raise ConfigError(f"{f.label}: the MultiPolygon has {len(parts)} parts; choose one with --part 0 … "
                              f"{len(parts) - 1}", file=path)
        k = 0 if part is None else part
        if not 0 <= k < len(parts):
            raise ConfigError(f"--part {k} outside 0 … {len(parts) - 1}", file=path, field="--part")
        geom = parts[k]
    elif part not in (None, 0):
        raise ConfigError(f"--part {part}: the field is a single Polygon (use 0)", file=path, field="--part")
    return Feature(geom, f.properties, f.label), keep, obst


def import_field(
    path: str | Path,
    *,
    crs: str | None = None,
    keep_out_files: Sequence[str | Path] = (),
    obstacle_files: Sequence[str | Path] = (),
    obstacle_diameter_m: float = 0.5,
    obstacle_height_m: float = 6.0,
    part: int | None = None,
    simplify_m: float = DEFAULT_SIMPLIFY_M,
) -> ImportedField:
    """Read a field (and optional keep-out and obstacle files) into local metres.

    ``crs`` is the CRS of the coordinates (default: what the file says — a GeoJSON ``crs``
    member; KML is always WGS84 — else WGS84); the other files are in that CRS too unless they
    name their own. The origin is the centre of the field's longitude/latitude bounding box.
    """
    p = Path(path)
    field_crs = resolve_crs(p, crs)
    field_f, keep, obst = _pick_field(read_features(p), p, part)
    sources: list[tuple[Feature, Path, str]] = [(k, p, field_crs) for k in keep] + [(o, p, field_crs) for o in obst]
    for kf in keep_out_files:
        kp = Path(kf)
        for f in read_features(kp):
            if f.geometry.geom_type not in ("Polygon", "MultiPolygon"):
                raise ConfigError(f"{f.label}: a keep-out zone must be a Polygon, got {f.geometry.geom_type}", file=kp)
            sources.append((Feature(f.geometry, {**f.properties, "role": "keep_out"}, f.label), kp,
                            file_crs(kp) or field_crs))
    for of in obstacle_files:
        op = Path(of)
        for f in read_features(op):
            sources.append((Feature(f.geometry, {**f.properties, "role": "obstacle"}, f.label), op,
                            file_crs(op) or field_crs))
    _check_valid(field_f.geometry, f"the field ({field_f.label})", p)
    lon0, lat0, lon1, lat1 = _lonlat_bounds([field_f], field_crs, p)
    for f, src, src_crs in sources:
        _lonlat_bounds([f], src_crs, src)
    frame = LocalFrame(field_crs, 0.5 * (lon0 + lon1), 0.5 * (lat0 + lat1))

    def local(geom: BaseGeometry, src_crs: str = field_crs) -> BaseGeometry:
        fr = frame if src_crs == field_crs else LocalFrame(src_crs, frame.origin_lon_deg, frame.origin_lat_deg)
        return shapely.transform(geom, fr.to_local)

    poly = local(field_f.geometry)
    if simplify_m > 0.0:
        poly = poly.simplify(simplify_m, preserve_topology=True)
    _check_valid(poly, f"the field ({field_f.label}) in local metres", p)
    x0, y0, x1, y1 = poly.bounds
    extent = math.hypot(x1 - x0, y1 - y0)
    if extent > MAX_FIELD_EXTENT_M:
        raise ConfigError(
            f"the field is {extent / 1000.0:.1f} km across; allowed up to {MAX_FIELD_EXTENT_M / 1000.0:g} km "
            "(wrong --crs, or a region rather than a field?)",
            file=p,
        )
    if poly.area < MIN_FIELD_AREA_M2:
        raise ConfigError(f"the field's area is {poly.area:.3g} m²; allowed at least {MIN_FIELD_AREA_M2:g} m² "
                          "(wrong --crs?)", file=p)
    outer = _ring(np.asarray(poly.exterior.coords), ccw=True)
    holes = [_ring(np.asarray(r.coords), ccw=False) for r in poly.interiors]
    obstacles: list[dict[str, Any]] = []
    outer_poly = Polygon(outer)
    for f, src, src_crs in sources:
        g = local(f.geometry, src_crs)
        if f.role == "keep_out":
            for part_g in (g.geoms if isinstance(g, MultiPolygon) else [g]):
                _check_valid(part_g, f"keep-out zone {f.label}", src)
                if not outer_poly.intersects(part_g):
                    raise ConfigError(f"keep-out zone {f.label} lies outside the field", file=src)
                holes.append(_ring(np.asarray(part_g.exterior.coords), ccw=False))
            continue
        obstacles += _obstacles_of(f, g, src, obstacle_diameter_m, obstacle_height_m)
    return ImportedField(frame, outer, holes, obstacles, p.name, str(field_f.properties.get("name", "")))


def _positive(props: dict[str, Any], key: str, default: float, label: str, src: Path) -> float:
    v = props.get(key, default)
    try:
        v = float(v)
    except (TypeError, ValueError):
        v = float("nan")
    if not (math.isfinite(v) and 0.0 < v <= 1000.0):
        raise ConfigError(f"{label}: {key} = {props.get(key)!r}; allowed 0 < {key} ≤ 1000 m", file=src)
    return v


def _obstacles_of(f: Feature, g: BaseGeometry, src: Path, diameter: float, height: float) -> list[dict[str, Any]]:
    props = f.properties
    h = _positive(props, "height_m", height, f.label, src)
    name = str(props.get("name", ""))
    out: list[dict[str, Any]] = []
    for part in shapely.get_parts(g):
        if isinstance(part, Point):
            d = _positive(props, "diameter_m", diameter, f.label, src)
            out.append({"type": "cylinder", "name": name, "center_m": [round(part.x, DECIMALS) + 0.0,
                        round(part.y, DECIMALS) + 0.0], "diameter_m": d, "height_m": h})
        elif isinstance(part, Polygon):
            _check_valid(part, f"obstacle {f.label}", src)
            hull = _ring(np.asarray(part.convex_hull.exterior.coords), ccw=True)
            out.append({"type": "polygon", "name": name, "vertices_m": [list(v) for v in hull], "height_m": h})
        else:
            raise ConfigError(f"{f.label}: an obstacle must be a Point or a Polygon, got {part.geom_type}", file=src)
    return out


def scenario_table(
    imported: ImportedField,
    *,
    path_gap_m: float = 3.0,
    altitude_m: float = 3.0,
    speed_mps: float = 3.5,
    direction: float | str = "auto",
    liquid_level: float = 0.1,
    edge_offset_m: float = 0.0,
    vehicle: str | None = None,
    name: str = "",
    start_corner: str = "sw",
) -> dict[str, Any]:
    """The raw scenario table (as TOML would give it) of an imported field."""
    b: dict[str, Any] = {"polygon_m": [list(v) for v in imported.outer_m]}
    if imported.holes_m:
        b["holes_m"] = [[list(v) for v in h] for h in imported.holes_m]
    b.update({"path_gap_m": float(path_gap_m), "altitude_m": float(altitude_m), "start_corner": start_corner,
              "direction_deg": direction if direction == "auto" else float(direction),
              "edge_offset_m": float(edge_offset_m)})
    about = f"{imported.title}, imported" if imported.title else "imported"
    raw: dict[str, Any] = {"name": name or Path(imported.source_file).stem,
                           "description": f"{about} from {imported.source_file} by sprayavoid fields import"}
    if vehicle is not None:
        raw["vehicle"] = vehicle
    raw["liquid_level"] = float(liquid_level)
    raw["mission"] = {"speed_mps": float(speed_mps), "boustrophedon": b}
    raw["geo"] = {"source_file": imported.source_file, "source_crs": imported.frame.source_crs,
                  "origin_lon_deg": imported.frame.origin_lon_deg, "origin_lat_deg": imported.frame.origin_lat_deg}
    if imported.obstacles:
        raw["obstacles"] = [{k: v for k, v in ob.items() if v != ""} for ob in imported.obstacles]
    return raw
