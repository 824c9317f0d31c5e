"""Reading GIS files: the geometries of a GeoJSON, KML or WKT file, in the file's coordinates.

Each geometry becomes a :class:`Feature` with its properties (GeoJSON ``properties``, KML
``ExtendedData`` and ``name``) and a label naming it in error messages (``features[3]``,
``Placemark[0] 'North paddock'``, ``geometry[1]``). Projection and the field's checks are in
:mod:`sprayavoid.mission.gis_crs` and :mod:`sprayavoid.mission.gis`.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import shapely
import shapely.wkt
from shapely.geometry import MultiPolygon, Point, Polygon, shape
from shapely.geometry.base import BaseGeometry

from ..errors import ConfigError

#: File suffixes and their formats.
FORMATS = {".geojson": "geojson", ".json": "geojson", ".kml": "kml", ".wkt": "wkt", ".txt": "wkt"}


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
