"""The world: obstacles (vertical prisms) and the field, with fast ray and distance queries.

:class:`World` holds the obstacles in the order given (that order is the obstacle index
returned by ray queries and used by the radar as its track id) and packs them once into flat
arrays for the compiled kernels of :mod:`sprayavoid.world.kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from pydantic import TypeAdapter
from shapely.geometry import Polygon

from .field import Field
from .kernels import cast_rays_kernel, distances_kernel, pack
from .obstacles import Obstacle
from .specs import FieldSpec, ObstacleSpec

_SPEC_ADAPTER: TypeAdapter[Any] = TypeAdapter(ObstacleSpec)


class World:
    """Obstacles standing on the ground (z = 0) plus an optional field boundary.

    Parameters
    ----------
    obstacles: the obstacles; their order defines the obstacle index
    field: the field boundary, if any
    """

    def __init__(self, obstacles: Iterable[Obstacle] = (), field: Field | None = None):
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        for o in self.obstacles:
            if not isinstance(o, Obstacle):
                raise TypeError(f"not an obstacle: {o!r}")
        self.field = field
        obs, edges = pack(list(self.obstacles))
        obs.setflags(write=False)
        edges.setflags(write=False)
        self._obs = obs
        self._edges = edges
        self.heights = np.array([o.height_m for o in self.obstacles], dtype=np.float64)
        self.heights.setflags(write=False)

    @classmethod
    def from_specs(cls, specs: Iterable[Any], field_spec: FieldSpec | None = None) -> World:
        """Build from obstacle specs (:class:`~sprayavoid.world.specs.CylinderSpec`, ``BoxSpec``,
        ``PolygonSpec``, or plain dicts in the scenario-file format, validated here)."""
        obstacles = []
        for s in specs:
            spec = _SPEC_ADAPTER.validate_python(s) if isinstance(s, dict) else s
            obstacles.append(Obstacle.from_spec(spec))
        return cls(obstacles, None if field_spec is None else Field.from_spec(field_spec))

    # --- plain properties ---------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.obstacles)

    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    @property
    def footprints(self) -> list[Polygon]:
        """Footprint polygons of the obstacles, in obstacle order."""
        return [o.footprint for o in self.obstacles]

    @property
    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The read-only (obs, edges) arrays the compiled kernels use (layout in
        :mod:`sprayavoid.world.kernels`); sensors pass them to their own kernels."""
        return self._obs, self._edges

    # --- rays ---------------------------------------------------------------------------
    def cast_rays(
        self, origins: np.ndarray, directions: np.ndarray, max_range: float = math.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """First hit of many rays (compiled).

        Parameters
        ----------
        origins: (N, 3) ray starts, world frame, m
        directions: (N, 3) **unit** directions (not normalised here, for speed)
        max_range: hits farther than this are ignored, m

        Returns
        -------
        dist: (N,) distance to the first hit, m; ``inf`` for a miss
        obstacle_index: (N,) int64 index of the obstacle hit; −1 for a miss

        Tangent rays hit. A ray starting inside an obstacle reads 0 on that obstacle (contact);
        the ground is not an obstacle (rays below z = 0 simply find nothing).
        """
        o = np.ascontiguousarray(origins, dtype=np.float64)
        u = np.ascontiguousarray(directions, dtype=np.float64)
        if o.ndim != 2 or o.shape[1] != 3 or u.shape != o.shape:
            raise ValueError(f"origins and directions must both be (N, 3), got {o.shape} and {u.shape}")
        n = o.shape[0]
        dist = np.empty(n, dtype=np.float64)
        idx = np.empty(n, dtype=np.int64)
        cast_rays_kernel(o, u, float(max_range), self._obs, self._edges, dist, idx)
        return dist, idx

    def first_hit(self, origin: Sequence[float], direction: Sequence[float], max_range: float = math.inf) -> tuple[float, int]:
        """(distance m, obstacle index) of one ray's first hit, (inf, −1) for none.

        ``direction`` may have any non-zero length (normalised here). Same semantics as
        :meth:`cast_rays`.
        """
        o = np.asarray(origin, dtype=np.float64).reshape(1, 3)
        u = np.asarray(direction, dtype=np.float64).reshape(1, 3)
        norm = float(np.linalg.norm(u))
        if not norm > 0.0:
            raise ValueError("direction must be non-zero")
        d, k = self.cast_rays(o, u / norm, max_range)
        return float(d[0]), int(k[0])

    # --- distances ----------------------------------------------------------------------
    def distances_many(self, points: np.ndarray) -> np.ndarray:
        """3-D distance from each point (N, 3) to each obstacle's solid, (N, n_obstacles), m; 0 inside."""
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points must be (N, 3), got {p.shape}")
        return distances_kernel(p, self._obs, self._edges)

    def distances(self, point: Sequence[float]) -> np.ndarray:
        """3-D distance from ``point`` (3,) to each obstacle's solid, (n_obstacles,), m; 0 inside."""
        return self.distances_many(np.asarray(point, dtype=np.float64).reshape(1, 3))[0]

    def min_distance(self, point: Sequence[float]) -> float:
        """Distance from ``point`` to the nearest obstacle surface, m (``inf`` with no obstacles)."""
        d = self.distances(point)
        return float(d.min()) if d.size else math.inf

    def __repr__(self) -> str:
        return f"World({len(self.obstacles)} obstacles, field={'yes' if self.field else 'no'})"
