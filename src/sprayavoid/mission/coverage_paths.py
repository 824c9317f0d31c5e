"""Shortest paths inside a coverage plan's transit region (a polygon with holes).

The connections between cells, and turns that leave the line region, follow the shortest path
inside the region: a visibility graph over its reflex vertices searched by Dijkstra
(:class:`_Visibility`), cached per region (:func:`_visibility_of`).
"""

from __future__ import annotations

import functools
import heapq
import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from .coverage_slices import INSIDE_TOL_M


class _Visibility:
    """Shortest paths inside a polygon with holes: a visibility graph over its reflex vertices."""

    def __init__(self, region: Polygon):
        self.region = region
        self._test_geom = region.buffer(INSIDE_TOL_M, quad_segs=1, join_style="mitre")
        shapely.prepare(self._test_geom)
        # shortest paths bend only at reflex vertices (interior angle > 180°), so only those are nodes
        pts = []
        oriented = shapely.geometry.polygon.orient(region, 1.0)  # region on the left of every ring
        for ring in [oriented.exterior, *oriented.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            prev, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
            a, b = xy - prev, nxt - xy
            cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            pts.extend(xy[cross < 0.0])
        self.nodes = np.asarray(pts, dtype=float).reshape(-1, 2)
        n = len(self.nodes)
        self.adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        if n:
            i, j = np.triu_indices(n, 1)
            ok = self._visible(self.nodes[i], self.nodes[j])
            for a, b in zip(i[ok], j[ok], strict=True):
                d = float(math.dist(self.nodes[a], self.nodes[b]))
                self.adj[a].append((b, d))
                self.adj[b].append((a, d))

    def _visible(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        q = np.atleast_2d(q)
        p, q = np.broadcast_arrays(p, q)
        lines = shapely.linestrings(np.stack([p, q], axis=1))
        return np.asarray(shapely.covers(self._test_geom, lines), dtype=bool)

    def path(self, a: Sequence[float], b: Sequence[float]) -> np.ndarray:
        """The shortest path from ``a`` to ``b`` inside the region, (K ≥ 2, 2)."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        if bool(self._visible(a, b)[0]):
            return np.array([a, b])
        n = len(self.nodes)
        from_a = self._visible(a, self.nodes) if n else np.zeros(0, dtype=bool)
        to_b = self._visible(b, self.nodes) if n else np.zeros(0, dtype=bool)
        # Dijkstra: node n is a, the target is b
        dist = np.full(n + 1, np.inf)
        prev = np.full(n + 1, -1)
        heap: list[tuple[float, int]] = []
        for k in np.flatnonzero(from_a):
            dist[k] = math.dist(a, self.nodes[k])
            prev[k] = n
            heapq.heappush(heap, (dist[k], int(k)))
        best, best_k = math.inf, -1
        done = np.zeros(n, dtype=bool)
        while heap:
            d, k = heapq.heappop(heap)
            if done[k] or d > dist[k]:
                continue
            if d >= best:
                break
            done[k] = True
            if to_b[k]:
                tot = d + math.dist(self.nodes[k], b)
                if tot < best:
                    best, best_k = tot, k
            for m, w in self.adj[k]:
                if d + w < dist[m]:
                    dist[m] = d + w
                    prev[m] = k
                    heapq.heappush(heap, (dist[m], m))
        if best_k < 0:
            raise ValueError(f"no path inside the field from ({a[0]:.3f}, {a[1]:.3f}) to ({b[0]:.3f}, {b[1]:.3f})")
        chain = [b]
        k = best_k
        while k != n:
            chain.append(self.nodes[k])
            k = int(prev[k])
        chain.append(a)
        return np.array(chain[::-1])


@functools.lru_cache(maxsize=8)
def _visibility_of(region_wkb: bytes) -> _Visibility:
    """The visibility graph of a region, cached (``"auto"`` plans several directions in one region)."""
    return _Visibility(shapely.from_wkb(region_wkb))


def _path_length(p: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))
