"""Compiled (numba) geometry kernels over the packed obstacle arrays of a :class:`World`.

Packed layout (built by :func:`pack`):

``obs`` (n, 7) float64, one row per obstacle
    0 kind (0 circle, 1 convex polygon), 1–2 bounding-circle centre x, y, 3 radius (exact for
    a circle, bounding for a polygon), 4 height, 5 first edge row in ``edges``, 6 edge count.
``edges`` (m, 5) float64, one row per polygon edge (vertices counter-clockwise)
    0–1 outward unit normal n, 2 offset d = n · v (inside: n · p ≤ d), 3–4 start vertex v.

Ray semantics (shared by every kernel): the first parameter t ≥ 0 at which the ray enters
a closed prism; tangent rays hit; hits beyond ``max_range`` are ignored; a ray whose origin
is strictly inside an obstacle reads t = 0 on that obstacle ("contact"). Directions must be
unit vectors so that t is a distance in metres.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .obstacles import KIND_CIRCLE, KIND_POLYGON, Cylinder, Obstacle, PolygonPrism

OBS_COLS = 7
EDGE_COLS = 5


def pack(obstacles: list[Obstacle]) -> tuple[np.ndarray, np.ndarray]:
    """Pack obstacles into the flat (obs, edges) arrays the kernels read."""
    obs = np.zeros((len(obstacles), OBS_COLS), dtype=np.float64)
    rows: list[np.ndarray] = []
    n_edges = 0
    for k, o in enumerate(obstacles):
        if isinstance(o, Cylinder):
            obs[k] = (KIND_CIRCLE, o.center_m[0], o.center_m[1], o.radius_m, o.height_m, 0, 0)
        elif isinstance(o, PolygonPrism):
            bx, by, br = o.bounding_circle
            normals, offsets = o.half_planes
            verts = o.vertices_m
            m = len(offsets)
            # inflate the bounding circle so that its quick rejection never rounds away a hit
            obs[k] = (KIND_POLYGON, bx, by, br * (1.0 + 1e-9) + 1e-9, o.height_m, n_edges, m)
            rows.append(np.column_stack((normals, offsets, verts)))
            n_edges += m
        else:  # pragma: no cover - only the shapes above exist
            raise TypeError(f"cannot pack obstacle of type {type(o).__name__}")
    edges = np.concatenate(rows) if rows else np.zeros((0, EDGE_COLS), dtype=np.float64)
    return np.ascontiguousarray(obs), np.ascontiguousarray(edges)


@njit(cache=True, error_model="numpy")
def cast_rays_kernel(origins, directions, max_range, obs, edges, out_d, out_i):
    """First hit of each ray into out_d (N,) (inf: miss) and out_i (N,) (−1: miss).

    ``directions`` is (N, 3) of unit vectors; ``origins`` is (N, 3), or (1, 3) for one origin
    shared by all rays (the radar). Written as one flat loop on purpose: numba calls to a
    per-obstacle helper returning tuples cost several times the whole arithmetic here.

    Per obstacle: a division-free rejection on the bounding circle first (most rays miss most
    obstacles), then the exact circle interval, the z slab [0, h], and for polygons
    Cyrus–Beck clipping against each edge's half-plane n · p ≤ d. Obstacles that cannot be
    entered before the best hit so far are skipped.
    """
    shared = origins.shape[0] == 1
    for i in range(directions.shape[0]):
        j = 0 if shared else i
        ox = origins[j, 0]
        oy = origins[j, 1]
        oz = origins[j, 2]
        ux = directions[i, 0]
        uy = directions[i, 1]
        uz = directions[i, 2]
        a = ux * ux + uy * uy
        best = np.inf
        idx = -1
        for k in range(obs.shape[0]):
            bound = best if best < max_range else max_range
            # bounding circle (exact circle for a cylinder)
            dx = ox - obs[k, 1]
            dy = oy - obs[k, 2]
            r = obs[k, 3]
            b = dx * ux + dy * uy
            c = dx * dx + dy * dy - r * r
            disc = b * b - a * c
            if c > 0.0 and (b >= 0.0 or disc < 0.0):
                continue  # outside the circle and moving away from it or passing it
            if a == 0.0:  # vertical ray (or ux² + uy² underflows): inside the circle or not at all
                if c > 0.0:
                    continue
                t0 = -np.inf
                t1 = np.inf
            else:
                sq = math.sqrt(disc)
                t0 = (-b - sq) / a
                t1 = (-b + sq) / a
            if t0 > bound:
                continue
            # z slab [0, h]
            h = obs[k, 4]
            if uz == 0.0:
                if oz < 0.0 or oz > h:
                    continue
            else:
                ta = -oz / uz
                tb = (h - oz) / uz
                if ta > tb:
                    ta, tb = tb, ta
                if ta > t0:
                    t0 = ta
                if tb < t1:
                    t1 = tb
            if t0 > t1 or t1 <= 0.0 or t0 > bound:
                continue
            if obs[k, 0] != 0.0:
                # convex polygon: Cyrus–Beck
                e0 = int(obs[k, 5])
                e1 = e0 + int(obs[k, 6])
                for e in range(e0, e1):
                    nx = edges[e, 0]
                    ny = edges[e, 1]
                    num = edges[e, 2] - (nx * ox + ny * oy)
                    den = nx * ux + ny * uy
                    if den == 0.0:
                        if num < 0.0:  # parallel to this edge and outside it
                            t0 = np.inf
                            break
                        continue
                    t = num / den
                    if den > 0.0:
                        if t < t1:
                            t1 = t
                    elif t > t0:
                        t0 = t
                    if t0 > t1:
                        break
                if t0 > t1 or t1 <= 0.0:
                    continue
            if t0 < 0.0:  # origin strictly inside: contact
                best = 0.0
                idx = k
                break
            if t0 <= max_range and t0 < best:
                best = t0 + 0.0  # no −0.0
                idx = k
        out_d[i] = best
        out_i[i] = idx


@njit(cache=True)
def distances_kernel(points, obs, edges):
    """3-D distance (N, n_obstacles) from each point (N, 3) to each solid, 0 inside.

    The solid is footprint × [0, h], so d = hypot(d_footprint(x, y), d_[0,h](z)); for a
    polygon d_footprint is 0 inside all half-planes, else the distance to the nearest edge
    segment. (One flat loop, like :func:`cast_rays_kernel`, for speed.)
    """
    n = obs.shape[0]
    out = np.empty((points.shape[0], n))
    for i in range(points.shape[0]):
        for k in range(n):
            out[i, k] = prism_distance(points[i, 0], points[i, 1], points[i, 2], obs, edges, k)
    return out


@njit(cache=True, inline="always")
def slab_gap(z, h):
    """Vertical distance from height z to the slab [0, h] of a prism (0 inside it), m."""
    if z < 0.0:
        return -z
    if z > h:
        return z - h
    return 0.0


@njit(cache=True)
def prism_distance(x, y, z, obs, edges, k):
    """Exact 3-D distance of (x, y, z) to obstacle k's prism (footprint × [0, height]), 0 inside, m."""
    if obs[k, 0] == 0.0:
        dx = x - obs[k, 1]
        dy = y - obs[k, 2]
        d2 = math.sqrt(dx * dx + dy * dy) - obs[k, 3]
        if d2 < 0.0:
            d2 = 0.0
    else:
        e0 = int(obs[k, 5])
        e1 = e0 + int(obs[k, 6])
        inside = True
        for e in range(e0, e1):
            if edges[e, 0] * x + edges[e, 1] * y > edges[e, 2]:
                inside = False
                break
        d2 = 0.0
        if not inside:
            best2 = np.inf
            for e in range(e0, e1):
                ax = edges[e, 3]
                ay = edges[e, 4]
                nxt = e + 1 if e + 1 < e1 else e0
                ex = edges[nxt, 3] - ax
                ey = edges[nxt, 4] - ay
                s = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
                if s < 0.0:
                    s = 0.0
                elif s > 1.0:
                    s = 1.0
                qx = x - ax - s * ex
                qy = y - ay - s * ey
                q2 = qx * qx + qy * qy
                if q2 < best2:
                    best2 = q2
            d2 = math.sqrt(best2)
    dz = slab_gap(z, obs[k, 4])
    return math.sqrt(d2 * d2 + dz * dz)
