"""Geometry of the safety metrics (:mod:`sprayavoid.metrics.safety`): rotations, arm tips, exact
distances to obstacle prisms, arm contact, and the obstacles packed for the compiled kernels.

Obstacles are ``(footprint polygon, height m)`` pairs (:data:`ObstacleGeometry`), vertical prisms
z ∈ [0, height]. Distances are exact (to the polygon); contact tests use a bounding circle per
obstacle to pick the few samples that can touch it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

ObstacleGeometry = tuple[Polygon, float]


def rotation_matrices(euler: np.ndarray) -> np.ndarray:
    """Body→world rotations (N, 3, 3) from roll, pitch, yaw (N, 3), Z-Y-X: R = Rz(ψ) Ry(θ) Rx(φ)."""
    e = np.asarray(euler, dtype=float).reshape(-1, 3)
    cr, sr = np.cos(e[:, 0]), np.sin(e[:, 0])
    cp, sp = np.cos(e[:, 1]), np.sin(e[:, 1])
    cy, sy = np.cos(e[:, 2]), np.sin(e[:, 2])
    R = np.empty((len(e), 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def arm_tips(pos: np.ndarray, euler: np.ndarray, arm_length_m: float, arm_angle_rad: float = math.pi / 4) -> np.ndarray:
    """World positions (N, 4, 3) of the arm tips: front-left, back-left, back-right, front-right."""
    a = arm_angle_rad
    angles = np.array([a, math.pi - a, math.pi + a, -a])
    body = arm_length_m * np.column_stack((np.cos(angles), np.sin(angles), np.zeros(4)))  # (4, 3)
    R = rotation_matrices(euler)
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    return p[:, None, :] + np.einsum("nij,kj->nki", R, body)


def _bounding_circle(poly: Polygon) -> tuple[float, float, float]:
    """(cx, cy, R): a point inside the polygon and the radius of a circle about it holding the polygon."""
    rp = poly.representative_point() if not poly.convex_hull.equals(poly) else poly.centroid
    cx, cy = rp.x, rp.y
    ring = np.asarray(poly.exterior.coords)
    return cx, cy, float(np.max(np.hypot(ring[:, 0] - cx, ring[:, 1] - cy)))


def footprint_distance(poly: Polygon, xy: np.ndarray) -> np.ndarray:
    """Exact horizontal distance (n,) of points ``xy`` (n, 2) to a polygon footprint; 0 inside."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    out = np.zeros(len(xy))
    if len(xy) == 0:
        return out
    rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
    best = np.full(len(xy), np.inf)
    for ring in rings:
        a, b = ring[:-1], ring[1:]
        d = b - a
        dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        for start in range(0, len(xy), 4096):
            p = xy[start : start + 4096]
            rel = p[:, None, :] - a[None, :, :]
            s = np.clip(np.einsum("nij,ij->ni", rel, d) / dd, 0.0, 1.0)
            q = rel - s[..., None] * d[None, :, :]
            dist = np.sqrt(np.min(np.einsum("nij,nij->ni", q, q), axis=1))
            best[start : start + 4096] = np.minimum(best[start : start + 4096], dist)
    inside = shapely.intersects_xy(poly, xy[:, 0], xy[:, 1])
    out = np.where(inside, 0.0, best)
    return out


def prism_distance(poly: Polygon, height_m: float, pos: np.ndarray) -> np.ndarray:
    """3-D distance (n,) of points ``pos`` (n, 3) to the prism ``poly`` × [0, height]; 0 inside."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    dh = footprint_distance(poly, p[:, :2])
    dz = np.maximum(0.0, p[:, 2] - height_m)
    return np.hypot(dh, dz)


def clearance(pos: np.ndarray, obstacles: Sequence[ObstacleGeometry]) -> np.ndarray:
    """Clearance (N,) of every sample to the nearest obstacle, m (inf without obstacles). Exact, O(N × edges)."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    out = np.full(len(p), np.inf)
    for poly, h in obstacles:
        out = np.minimum(out, prism_distance(poly, h, p))
    return out


def _convex_pieces(poly: Polygon) -> list[Polygon]:
    """The polygon itself if convex, else its constrained Delaunay triangles (holes respected)."""
    if not poly.interiors and poly.convex_hull.area - poly.area <= 1e-12 * max(1.0, poly.area):
        return [poly]
    tris = shapely.constrained_delaunay_triangles(poly)
    return [t for t in tris.geoms if t.area > 0.0]


def pack_footprints(obstacles: Sequence[ObstacleGeometry]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack ``(footprint, height)`` pairs into the compiled kernels' layout
    (:mod:`sprayavoid.world.kernels`): ``(obs, edges, owner)``.

    A non-convex footprint is split into convex pieces (triangles), each packed as a convex
    polygon of the obstacle's height; ``owner`` (n_pieces,) gives each piece's obstacle index.
    The distance to an obstacle is the smallest over its pieces, so it stays exact.
    """
    obs_rows: list[tuple[float, ...]] = []
    edge_rows: list[np.ndarray] = []
    owner: list[int] = []
    n_edges = 0
    for j, (poly, h) in enumerate(obstacles):
        for piece in _convex_pieces(poly):
            ring = np.asarray(shapely.orient_polygons(piece).exterior.coords)[:-1]
            keep = np.any(ring != np.roll(ring, -1, axis=0), axis=1)  # drop repeated vertices
            v = ring[keep]
            e = np.roll(v, -1, axis=0) - v
            normals = np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None]
            offsets = np.einsum("ij,ij->i", normals, v)
            c = v.mean(axis=0)
            r = float(np.max(np.hypot(v[:, 0] - c[0], v[:, 1] - c[1])))
            obs_rows.append((1.0, c[0], c[1], r * (1.0 + 1e-9) + 1e-9, float(h), n_edges, len(v)))
            edge_rows.append(np.column_stack((normals, offsets, v)))
            n_edges += len(v)
            owner.append(j)
    obs = np.array(obs_rows, dtype=np.float64).reshape(-1, 7)
    edges = np.concatenate(edge_rows) if edge_rows else np.zeros((0, 5))
    return np.ascontiguousarray(obs), np.ascontiguousarray(edges), np.array(owner, dtype=np.int64)


def _arms_touch(poly: Polygon, height_m: float, centre: np.ndarray, tips: np.ndarray) -> np.ndarray:
    """(n,) whether any arm (centre (n, 3) → tips (n, 4, 3)) meets the prism."""
    n = len(centre)
    if n == 0:
        return np.zeros(0, dtype=bool)
    c = np.repeat(centre[:, None, :], 4, axis=1).reshape(-1, 3)
    e = tips.reshape(-1, 3)
    dz = e[:, 2] - c[:, 2]
    # clip each arm to the slab 0 ≤ z ≤ height: parameter range [t0, t1] ⊂ [0, 1]
    flat = dz == 0.0
    in_slab = (c[:, 2] >= 0.0) & (c[:, 2] <= height_m)
    safe_dz = np.where(flat, 1.0, dz)
    ta = (0.0 - c[:, 2]) / safe_dz
    tb = (height_m - c[:, 2]) / safe_dz
    t0 = np.where(flat, 0.0, np.maximum(np.minimum(ta, tb), 0.0))
    t1 = np.where(flat, 1.0, np.minimum(np.maximum(ta, tb), 1.0))
    ok = np.where(flat, in_slab, t0 <= t1)
    hit = np.zeros(len(c), dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size:
        p0 = c[idx, :2] + t0[idx, None] * (e[idx, :2] - c[idx, :2])
        p1 = c[idx, :2] + t1[idx, None] * (e[idx, :2] - c[idx, :2])
        segs = shapely.linestrings(np.stack((p0, p1), axis=1))
        same = np.all(p0 == p1, axis=1)
        inter = np.empty(idx.size, dtype=bool)
        if np.any(~same):
            inter[~same] = shapely.intersects(poly, segs[~same])
        if np.any(same):
            inter[same] = shapely.intersects_xy(poly, p0[same, 0], p0[same, 1])
        hit[idx] = inter
    return hit.reshape(n, 4).any(axis=1)


def _touching(poly: Polygon, h: float, p: np.ndarray, e: np.ndarray, near: np.ndarray, arm: float, alpha: float) -> np.ndarray:
    """(len(near),) contact of the samples ``near`` with one obstacle."""
    if near.size == 0:
        return np.zeros(0, dtype=bool)
    shapely.prepare(poly)
    tips = arm_tips(p[near], e[near], arm, alpha)
    return _arms_touch(poly, h, p[near], tips)


def contact(
    pos: np.ndarray,
    euler: np.ndarray,
    obstacles: Sequence[ObstacleGeometry],
    arm_length_m: float,
    arm_angle_rad: float = math.pi / 4,
) -> np.ndarray:
    """(N, M) bool: sample i touches obstacle j (an arm of the vehicle meets its prism)."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    e = np.asarray(euler, dtype=float).reshape(-1, 3)
    out = np.zeros((len(p), len(obstacles)), dtype=bool)
    for j, (poly, h) in enumerate(obstacles):
        cx, cy, R = _bounding_circle(poly)
        reach = (arm_length_m * (1.0 + 1e-9) + R) ** 2
        near = np.flatnonzero((p[:, 0] - cx) ** 2 + (p[:, 1] - cy) ** 2 <= reach)
        out[near, j] = _touching(poly, h, p, e, near, arm_length_m, arm_angle_rad)
    return out
