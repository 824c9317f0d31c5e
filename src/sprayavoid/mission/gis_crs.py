"""Coordinate systems of imported fields: a file's CRS and the local east-north-up frame.

The source coordinates go to WGS84 longitude/latitude (EPSG:4326), then to geocentric Cartesian
and to the topocentric (ENU) frame at the origin (:class:`LocalFrame`, pyproj); :func:`to_lonlat`
maps local results back. See :mod:`sprayavoid.mission.gis`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..errors import ConfigError
from .gis_read import FORMATS, Feature

WGS84 = "EPSG:4326"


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
