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
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import shapely.wkt
from shapely.geometry import MultiPolygon, Point, Polygon, shape
from shapely.geometry.base import BaseGeometry

from ..errors import ConfigError

#: The largest field accepted: bounding-box diagonal, m (a sprayer drone field, not a county).
MAX_FIELD_EXTENT_M = 5000.0
#: The smallest field accepted: area, m².
MIN_FIELD_AREA_M2 = 1.0
#: Local coordinates are written rounded to this many decimals (0.1 mm).
DECIMALS = 4
#: Vertices closer than this to the simplified boundary are dropped, m.
DEFAULT_SIMPLIFY_M = 0.01
#: File suffixes and their formats.
FORMATS = {".geojson": "geojson", ".json": "geojson", ".kml": "kml", ".wkt": "wkt", ".txt": "wkt"}
ROLES = ("field", "keep_out", "obstacle")
WGS84 = "EPSG:4326"


@dataclass(frozen=True)
class Feature:
    """One geometry of a GIS file, in the file's coordinates, with its properties."""

    geometry: BaseGeometry
    properties: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    @property
    def role(self) -> str | None:
        r = self.properties.get("role")
        return None if r is None else str(r)


# --- reading -------------------------------------------------------------------------------
def _geojson_features(obj: Any, path: Path) -> list[Feature]:
    if not isinstance(obj, dict) or "type" not in obj:
        raise ConfigError("not a GeoJSON object (no 'type')", file=path)
    kind = obj["type"]
    if kind == "FeatureCollection":
        out = []
        for i, f in enumerate(obj.get("features") or []):
            out += [Feature(g.geometry, g.properties, f"features[{i}]") for g in _geojson_features(f, path)]
        return out
    if kind == "Feature":
        geom = obj.get("geometry")
        if geom is None:
            return []
        props = dict(obj.get("properties") or {})
        return [Feature(g.geometry, props) for g in _geojson_features(geom, path)]
    try:
        return [Feature(shape(obj))]
    except Exception as exc:  # shapely raises several kinds on malformed geometry
        raise ConfigError(f"malformed GeoJSON geometry of type {kind!r}: {exc}", file=path) from None


def _kml_local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _kml_coords(text: str | None, path: Path) -> list[tuple[float, float]]:
    pts = []
    for tok in (text or "").split():
        parts = tok.split(",")
        try:
            pts.append((float(parts[0]), float(parts[1])))
        except (ValueError, IndexError):
            raise ConfigError(f"malformed KML coordinate {tok!r} (expected lon,lat[,alt])", file=path) from None
    return pts


def _kml_geometries(el: ET.Element, path: Path) -> list[BaseGeometry]:
    name = _kml_local(el.tag)
    if name == "Polygon":
        outer: list = []
        inner: list = []
        for child in el:
            kind = _kml_local(child.tag)
            if kind not in ("outerBoundaryIs", "innerBoundaryIs"):
                continue
            for ring in child.iter():
                if _kml_local(ring.tag) == "coordinates":
                    (outer if kind == "outerBoundaryIs" else inner).append(_kml_coords(ring.text, path))
        if not outer:
            return [Polygon()]
        return [Polygon(outer[0], inner)]
    if name == "Point":
        for c in el.iter():
            if _kml_local(c.tag) == "coordinates":
                pts = _kml_coords(c.text, path)
                if pts:
                    return [Point(pts[0])]
        return []
    if name == "MultiGeometry":
        out: list[BaseGeometry] = []
        for child in el:
            out += _kml_geometries(child, path)
        polys = [g for g in out if isinstance(g, Polygon)]
        return [MultiPolygon(polys)] if polys and len(polys) == len(out) and len(polys) > 1 else out
    return []


def _kml_features(text: str, path: Path) -> list[Feature]:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ConfigError(f"not a readable KML file ({exc})", file=path) from None
    out = []
    for i, pm in enumerate(el for el in root.iter() if _kml_local(el.tag) == "Placemark"):
        props: dict[str, Any] = {}
        for el in pm.iter():
            tag = _kml_local(el.tag)
            if tag == "name" and el.text:
                props.setdefault("name", el.text.strip())
            elif tag == "Data" and el.get("name"):
                val = next((c.text for c in el if _kml_local(c.tag) == "value"), None)
                if val is not None:
                    props[el.get("name")] = _number_or_text(val.strip())
        for child in pm:
            for g in _kml_geometries(child, path):
                out.append(Feature(g, props, f"Placemark[{i}]" + (f" {props['name']!r}" if "name" in props else "")))
    return out


def _number_or_text(v: str) -> Any:
    try:
        return float(v)
    except ValueError:
        return v


def _wkt_features(text: str, path: Path) -> list[Feature]:
    try:
        geoms = [shapely.wkt.loads(text)]
    except Exception:
        geoms = []
        for i, line in enumerate(ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")):
            try:
                geoms.append(shapely.wkt.loads(line))
            except Exception:
                raise ConfigError(f"line {i + 1} is not WKT: {line.strip()[:60]!r}", file=path) from None
    out = []
    for g in geoms:
        parts = list(g.geoms) if g.geom_type == "GeometryCollection" else [g]
        out += [Feature(p, {}, f"geometry[{len(out) + k}]") for k, p in enumerate(parts)]
    return out


def file_crs(path: str | Path) -> str | None:
    """The CRS a file names itself: a GeoJSON ``crs`` member (the 2008 format), WGS84 for KML
    (its coordinates always are), else None."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt == "kml":
        return WGS84
    if fmt != "geojson":
        return None
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None  # read_features reports it
    name = ((obj.get("crs") or {}).get("properties") or {}).get("name") if isinstance(obj, dict) else None
    return str(name) if name else None


def _same_crs(a: str, b: str) -> bool:
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(a) == CRS.from_user_input(b)
    except CRSError:
        return False


def resolve_crs(path: str | Path, crs: str | None) -> str:
    """The CRS of a file's coordinates: ``crs`` if given (it must agree with what the file says),
    else the file's own, else WGS84."""
    own = file_crs(path)
    if crs is None:
        return own or WGS84
    if own is not None and not _same_crs(crs, own):
        raise ConfigError(f"--crs {crs} disagrees with the file's own CRS {own}", file=path, field="--crs")
    return crs


def read_features(path: str | Path) -> list[Feature]:
    """The geometries of a GeoJSON (``.geojson``, ``.json``), KML (``.kml``) or WKT (``.wkt``,
    ``.txt``) file, in the file's own coordinates."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ConfigError(f"unknown file type {p.suffix!r}; allowed: {', '.join(sorted(FORMATS))}", file=p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read the file ({exc.strerror})", file=p) from None
    if fmt == "geojson":
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"not valid JSON (line {exc.lineno}: {exc.msg})", file=p) from None
        feats = _geojson_features(obj, p)
    elif fmt == "kml":
        feats = _kml_features(text, p)
    else:
        feats = _wkt_features(text, p)
    return [Feature(f.geometry, f.properties, f.label or f"geometry[{i}]") for i, f in enumerate(feats)]


# --- projection ----------------------------------------------------------------------------
@dataclass(frozen=True)
class LocalFrame:
    """The local ENU frame of an imported field: source CRS ↔ metres east/north of the origin."""

    source_crs: str
    origin_lon_deg: float
    origin_lat_deg: float

    def _pipeline(self):
        from pyproj import Transformer

        enu = Transformer.from_pipeline(
            "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step +proj=cart +ellps=WGS84 "
            f"+step +proj=topocentric +ellps=WGS84 +lon_0={self.origin_lon_deg!r} +lat_0={self.origin_lat_deg!r} +h_0=0"
        )
        return to_wgs84(self.source_crs), enu

    def to_local(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) source coordinates → (N, 2) local east/north, m."""
        to_ll, enu = self._pipeline()
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        lon, lat = to_ll.transform(xy[:, 0], xy[:, 1])
        e, n, _ = enu.transform(lon, lat, np.zeros(len(xy)))
        return np.column_stack((e, n))

    def to_lonlat(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) local east/north (m, on the ground) → (N, 2) WGS84 longitude, latitude, deg."""
        _, enu = self._pipeline()
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        # the ground point below (e, n): iterate the up coordinate to the ellipsoid
        up = np.zeros(len(xy))
        for _ in range(3):
            lon, lat, h = enu.transform(xy[:, 0], xy[:, 1], up, direction="INVERSE")
            _, _, up_h = enu.transform(lon, lat, np.zeros(len(xy)))
            up = up_h
        return np.column_stack((lon, lat))


def to_wgs84(crs: str):
    """A pyproj transformer from ``crs`` to WGS84 longitude/latitude (x = lon)."""
    from pyproj import CRS, Transformer
    from pyproj.exceptions import CRSError

    try:
        src = CRS.from_user_input(crs)
    except CRSError:
        raise ConfigError(f"unknown CRS {crs!r} (give e.g. EPSG:4326 or EPSG:32632)", field="--crs") from None
    return Transformer.from_crs(src, WGS84, always_xy=True)


def to_lonlat(xy: np.ndarray, geo: Any) -> np.ndarray:
    """Local ENU points (N, 2), m, of a scenario with a ``[geo]`` table → WGS84 lon/lat, deg."""
    return LocalFrame(geo.source_crs, geo.origin_lon_deg, geo.origin_lat_deg).to_lonlat(xy)


def _lonlat_bounds(features: Sequence[Feature], crs: str, path: Path) -> tuple[float, float, float, float]:
    to_ll = to_wgs84(crs)
    xy = np.vstack([shapely.get_coordinates(f.geometry) for f in features])
    lon, lat = to_ll.transform(xy[:, 0], xy[:, 1])
    lon = np.asarray(lon)
    lat = np.asarray(lat)
    if not (np.all(np.isfinite(lon)) and np.all(np.isfinite(lat))):
        raise ConfigError(f"coordinates cannot be transformed from {crs} (wrong --crs?)", file=path)
    if np.any(np.abs(lon) > 180.0) or np.any(np.abs(lat) > 90.0):
        bad = xy[int(np.argmax((np.abs(lon) > 180.0) | (np.abs(lat) > 90.0)))]
        hint = "; give the file's projected CRS with --crs (e.g. EPSG:32632)" if crs == WGS84 else ""
        raise ConfigError(
            f"coordinate ({bad[0]:g}, {bad[1]:g}) is not a longitude/latitude in {crs} "
            f"(allowed: lon −180 … 180, lat −90 … 90){hint}",
            file=path,
        )
    return float(lon.min()), float(lat.min()), float(lon.max()), float(lat.max())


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
