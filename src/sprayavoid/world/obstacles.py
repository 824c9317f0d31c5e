"""Obstacles: vertical prisms standing on the ground, z ∈ [0, height] (docs/method.md §5).

Three shapes, all in the world frame (ENU, metres):

- :class:`Cylinder` — a circular footprint (a pole, a tree trunk);
- :class:`PolygonPrism` — any convex polygonal footprint, stored as half-planes;
- :class:`Box` — a rectangle of length × width rotated by a yaw; a :class:`PolygonPrism`.

Each answers a ray query (:meth:`Obstacle.ray_hit`, first hit distance along a 3-D ray)
and a distance query (:meth:`Obstacle.distance`, 3-D distance from a point to the solid,
0 inside), and gives its footprint as a shapely polygon for plots and coverage.

These methods are plain Python and serve as the readable reference implementation. For
many rays or points use :class:`~sprayavoid.world.world.World`, whose compiled kernels work
on the same geometry packed into flat arrays (circles and half-planes).

Rays starting inside
--------------------
A ray whose origin lies strictly inside the solid has no well-defined "first hit":
:meth:`Obstacle.ray_hit` rejects it with :class:`ValueError`. A ray starting exactly on
the surface and pointing into the solid hits at distance 0; one pointing away misses.
(:meth:`World.cast_rays <sprayavoid.world.world.World.cast_rays>` is used by sensors in the
loop and cannot raise per ray: there an origin inside reads distance 0, i.e. contact.)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from .specs import BoxSpec, CylinderSpec, PolygonSpec

#: Segments per quarter circle of a cylinder's footprint polygon (128-gon in total).
CYLINDER_QUAD_SEGS = 32

#: Kind codes of the packed geometry used by the compiled kernels.
KIND_CIRCLE = 0
KIND_POLYGON = 1


def _vec3(v: Sequence[float] | np.ndarray, what: str) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be 3 finite numbers, got {v!r}")
    return float(a[0]), float(a[1]), float(a[2])


def _unit3(v: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    x, y, z = _vec3(v, "direction")
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        raise ValueError("direction must be non-zero")
    if abs(n - 1.0) <= 1e-12:  # already unit: keep the caller's bits (same input as the kernels)
        return x, y, z
    return x / n, y / n, z / n


def _z_interval(oz: float, uz: float, height: float) -> tuple[float, float]:
    """Parameter interval where the ray's z lies in [0, height]; empty if t0 > t1."""
    if uz == 0.0:
        if 0.0 <= oz <= height:
            return -math.inf, math.inf
        return math.inf, -math.inf
    ta = -oz / uz
    tb = (height - oz) / uz
    return (ta, tb) if ta <= tb else (tb, ta)


def _resolve_interval(t0: float, t1: float, max_range: float) -> float:
    """First hit from the closed interval [t0, t1] of ray parameters inside the solid."""
    if t0 > t1 or t1 <= 0.0:
        return math.inf
    if t0 < 0.0:
        raise ValueError("the ray starts inside the obstacle; a first hit is not defined")
    return t0 + 0.0 if t0 <= max_range else math.inf  # + 0.0: no −0.0


class Obstacle(ABC):
    """A vertical prism on the ground, z ∈ [0, ``height_m``]."""

    height_m: float
    name: str

    @property
    @abstractmethod
    def footprint(self) -> Polygon:
        """Horizontal footprint as a shapely polygon (world x, y), m."""

    @property
    @abstractmethod
    def bounding_circle(self) -> tuple[float, float, float]:
        """(x, y, radius) of a circle containing the footprint, m."""

    @abstractmethod
    def _xy_interval(self, ox: float, oy: float, ux: float, uy: float) -> tuple[float, float]:
        """Parameter interval where the ray's horizontal projection is in the footprint."""

    @abstractmethod
    def footprint_distance(self, x: float, y: float) -> float:
        """2-D distance from (x, y) to the footprint, 0 inside, m."""

    def ray_hit(self, origin: Sequence[float], direction: Sequence[float], max_range: float = math.inf) -> float:
        """Distance along the ray to the first point of the solid, m.

        Parameters
        ----------
        origin: ray start (3,), world frame, m
        direction: ray direction (3,), any non-zero length (normalised here)
        max_range: hits farther than this are ignored, m

        Returns
        -------
        The distance, or ``inf`` when the ray misses within ``max_range``. Grazing (tangent)
        rays count as hits. Raises :class:`ValueError` when the origin is strictly inside.
        """
        ox, oy, oz = _vec3(origin, "origin")
        ux, uy, uz = _unit3(direction)
        t0, t1 = self._xy_interval(ox, oy, ux, uy)
        z0, z1 = _z_interval(oz, uz, self.height_m)
        return _resolve_interval(max(t0, z0), min(t1, z1), max_range)

    def distance(self, point: Sequence[float]) -> float:
        """3-D Euclidean distance from ``point`` (3,) to the solid, 0 inside or on it, m.

        The solid is footprint × [0, h], so the distance separates:
        ``hypot(d_footprint(x, y), d_[0,h](z))``.
        """
        x, y, z = _vec3(point, "point")
        d2 = self.footprint_distance(x, y)
        dz = max(0.0, -z, z - self.height_m)
        return math.hypot(d2, dz)

    def contains(self, point: Sequence[float]) -> bool:
        """True when ``point`` is inside the closed solid."""
        return self.distance(point) == 0.0

    @staticmethod
    def from_spec(spec: CylinderSpec | BoxSpec | PolygonSpec) -> Obstacle:
        """Build the obstacle a scenario-file spec describes (dispatch on its type)."""
        if isinstance(spec, CylinderSpec):
            return Cylinder.from_spec(spec)
        if isinstance(spec, BoxSpec):
            return Box.from_spec(spec)
        if isinstance(spec, PolygonSpec):
            return PolygonPrism.from_spec(spec)
        raise TypeError(f"not an obstacle spec: {type(spec).__name__}")


class Cylinder(Obstacle):
    """Vertical cylinder: axis at ``center_m`` (world x, y), ``diameter_m``, ``height_m``."""

    def __init__(self, center_m: Sequence[float], diameter_m: float, height_m: float, name: str = ""):
        cx, cy = (float(c) for c in center_m)
        if not (math.isfinite(cx) and math.isfinite(cy)):
            raise ValueError("cylinder centre must be finite")
        if not (diameter_m > 0.0 and height_m > 0.0):
            raise ValueError(f"cylinder diameter and height must be > 0, got {diameter_m}, {height_m}")
        self.center_m = (cx, cy)
        self.diameter_m = float(diameter_m)
        self.height_m = float(height_m)
        self.name = name

    @classmethod
    def from_spec(cls, spec: CylinderSpec) -> Cylinder:
        return cls(spec.center_m, spec.diameter_m, spec.height_m, spec.name)

    @property
    def radius_m(self) -> float:
        return 0.5 * self.diameter_m

    @property
    def footprint(self) -> Polygon:
        """A regular 128-gon inscribed in the circle (vertices on the circle)."""
        return Point(self.center_m).buffer(self.radius_m, quad_segs=CYLINDER_QUAD_SEGS)

    @property
    def bounding_circle(self) -> tuple[float, float, float]:
        return (self.center_m[0], self.center_m[1], self.radius_m)

    def _xy_interval(self, ox: float, oy: float, ux: float, uy: float) -> tuple[float, float]:
        dx = ox - self.center_m[0]
        dy = oy - self.center_m[1]
        r = self.radius_m
        a = ux * ux + uy * uy
        c = dx * dx + dy * dy - r * r
        if a == 0.0:  # vertical ray
            return (-math.inf, math.inf) if c <= 0.0 else (math.inf, -math.inf)
        b = dx * ux + dy * uy  # half of the usual b
        disc = b * b - a * c
        if disc < 0.0:
            return math.inf, -math.inf
        sq = math.sqrt(disc)
        return (-b - sq) / a, (-b + sq) / a

    def footprint_distance(self, x: float, y: float) -> float:
        return max(0.0, math.hypot(x - self.center_m[0], y - self.center_m[1]) - self.radius_m)

    def __repr__(self) -> str:
        return f"Cylinder(center_m={self.center_m}, diameter_m={self.diameter_m}, height_m={self.height_m})"


def _convex_ccw(vertices: Sequence[Sequence[float]]) -> np.ndarray:
    """Vertices as a (n, 2) array, counter-clockwise, without repeated points; checks convexity."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or not np.all(np.isfinite(v)):
        raise ValueError("polygon vertices must be a list of finite (x, y) pairs")
    keep = [p for i, p in enumerate(v) if np.hypot(*(p - v[i - 1])) > 1e-12]
    v = np.array(keep, dtype=np.float64).reshape(-1, 2)
    if len(v) < 3:
        raise ValueError("a polygon needs at least 3 distinct vertices")
    x, y = v[:, 0], v[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if abs(area2) < 1e-12:
        raise ValueError("the polygon has zero area")
    if area2 < 0.0:
        v = v[::-1].copy()
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    scale = float(np.max(np.hypot(e[:, 0], e[:, 1]))) ** 2
    if np.any(cross < -1e-12 * scale):
        raise ValueError("the polygon footprint must be convex with vertices in order")
    return v


class PolygonPrism(Obstacle):
    """Vertical prism over a convex polygon footprint.

    Stored as half-planes ``n_i · p ≤ d_i`` (one per edge, outward unit normals ``n_i``,
    vertices counter-clockwise), which is also how the compiled kernels see it.
    """

    def __init__(self, vertices_m: Sequence[Sequence[float]], height_m: float, name: str = ""):
        if not height_m > 0.0:
            raise ValueError(f"polygon prism height must be > 0, got {height_m}")
        v = _convex_ccw(vertices_m)
        e = np.roll(v, -1, axis=0) - v
        length = np.hypot(e[:, 0], e[:, 1])
        normals = np.column_stack((e[:, 1] / length, -e[:, 0] / length))
        self._vertices = v
        self._normals = normals
        self._offsets = np.einsum("ij,ij->i", normals, v)
        self.height_m = float(height_m)
        self.name = name
        centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
        self._bc = (float(centre[0]), float(centre[1]), float(np.max(np.hypot(*(v - centre).T))))

    @classmethod
    def from_spec(cls, spec: PolygonSpec) -> PolygonPrism:
        return cls(spec.vertices_m, spec.height_m, spec.name)

    @property
    def vertices_m(self) -> np.ndarray:
        """Footprint vertices (n, 2), counter-clockwise, m (a copy)."""
        return self._vertices.copy()

    @property
    def half_planes(self) -> tuple[np.ndarray, np.ndarray]:
        """(normals (n, 2), offsets (n,)): the footprint is {p : normals @ p ≤ offsets}."""
        return self._normals.copy(), self._offsets.copy()

    @property
    def footprint(self) -> Polygon:
        return Polygon(self._vertices)

    @property
    def bounding_circle(self) -> tuple[float, float, float]:
        return self._bc

    def _xy_interval(self, ox: float, oy: float, ux: float, uy: float) -> tuple[float, float]:
        # Cyrus–Beck clipping of the line against each half-plane.
        t0, t1 = -math.inf, math.inf
        for (nx, ny), d in zip(self._normals.tolist(), self._offsets.tolist(), strict=True):
            num = d - (nx * ox + ny * oy)
            den = nx * ux + ny * uy
            if den == 0.0:
                if num < 0.0:
                    return math.inf, -math.inf
                continue
            t = num / den
            if den > 0.0:
                t1 = min(t1, t)
            else:
                t0 = max(t0, t)
        return t0, t1

    def footprint_distance(self, x: float, y: float) -> float:
        if all(nx * x + ny * y <= d for (nx, ny), d in zip(self._normals.tolist(), self._offsets.tolist(), strict=True)):
            return 0.0
        best = math.inf
        v = self._vertices.tolist()
        for i in range(len(v)):
            (ax, ay), (bx, by) = v[i], v[(i + 1) % len(v)]
            ex, ey = bx - ax, by - ay
            s = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
            s = min(1.0, max(0.0, s))
            best = min(best, math.hypot(x - ax - s * ex, y - ay - s * ey))
        return best

    def __repr__(self) -> str:
        return f"PolygonPrism(vertices_m={self._vertices.tolist()}, height_m={self.height_m})"


class Box(PolygonPrism):
    """Rectangular prism: ``length_m`` along world x and ``width_m`` along world y before the
    rotation by ``yaw_rad`` (counter-clockwise about z) around ``center_m``."""

    def __init__(
        self,
        center_m: Sequence[float],
        length_m: float,
        width_m: float,
        height_m: float,
        yaw_rad: float = 0.0,
        name: str = "",
    ):
        if not (length_m > 0.0 and width_m > 0.0):
            raise ValueError(f"box length and width must be > 0, got {length_m}, {width_m}")
        cx, cy = (float(c) for c in center_m)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        hl, hw = 0.5 * length_m, 0.5 * width_m
        corners = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
        verts = [(cx + c * px - s * py, cy + s * px + c * py) for px, py in corners]
        super().__init__(verts, height_m, name)
        self.center_m = (cx, cy)
        self.length_m = float(length_m)
        self.width_m = float(width_m)
        self.yaw_rad = float(yaw_rad)
        self._bc = (cx, cy, math.hypot(hl, hw))

    @classmethod
    def from_spec(cls, spec: BoxSpec) -> Box:  # type: ignore[override]
        return cls(spec.center_m, spec.length_m, spec.width_m, spec.height_m, math.radians(spec.yaw_deg), spec.name)

    def __repr__(self) -> str:
        return (
            f"Box(center_m={self.center_m}, length_m={self.length_m}, width_m={self.width_m}, "
            f"height_m={self.height_m}, yaw_rad={self.yaw_rad})"
        )


def obstacle_from_spec(spec: CylinderSpec | BoxSpec | PolygonSpec) -> Obstacle:
    """Build an obstacle from its scenario-file spec (same as :meth:`Obstacle.from_spec`)."""
    return Obstacle.from_spec(spec)


def footprints_union(obstacles: Sequence[Obstacle]) -> shapely.Geometry:
    """Union of the obstacles' footprints (empty geometry for no obstacles)."""
    return shapely.union_all([o.footprint for o in obstacles])
