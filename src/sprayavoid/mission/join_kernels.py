"""Compiled grid search of the join planner (:mod:`sprayavoid.mission.join`).

The occupancy grid of the obstacle discs and an 8-connected A* over it, with Euclidean step
costs and heuristic (consistent, so the first time the goal is popped its path is shortest).
Cells are numbered ``i * ny + j``; the open list is a binary heap of (f, g, cell), so ties
break toward the smaller g, then the smaller cell number.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

_DI = np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64)
_DJ = np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64)


@njit(cache=True)
def segment_clear_kernel(ax, ay, bx, by, discs, margin_m):
    """True when the segment a → b stays at least R + margin from every disc (x, y, R) centre."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    for k in range(discs.shape[0]):
        cx, cy, R = discs[k, 0], discs[k, 1], discs[k, 2] + margin_m
        qx, qy = ax, ay
        if L2 >= 1e-12:
            u = ((cx - ax) * dx + (cy - ay) * dy) / L2
            u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            qx, qy = ax + u * dx, ay + u * dy
        if not math.hypot(qx - cx, qy - cy) >= R:
            return False
    return True


@njit(cache=True)
def occupancy(gx, gy, discs, margin_m):
    """(nx, ny) bool grid: cell (i, j) at (gx[i], gy[j]) is blocked when it lies closer than
    R + margin to a disc (x, y, R) of ``discs`` (K, 3), m."""
    nx, ny = gx.shape[0], gy.shape[0]
    blocked = np.zeros((nx, ny), dtype=np.bool_)
    for k in range(discs.shape[0]):
        cx, cy, R = discs[k, 0], discs[k, 1], discs[k, 2] + margin_m
        R2 = R * R
        for i in range(nx):
            dx = gx[i] - cx
            if dx * dx >= R2:
                continue
            for j in range(ny):
                dy = gy[j] - cy
                if dx * dx + dy * dy < R2:
                    blocked[i, j] = True
    return blocked


@njit(cache=True)
def astar(blocked, si, sj, gi, gj):
    """Shortest 8-connected path of free cells from (si, sj) to (gi, gj): (m, 2) cell indices,
    start first, or a (0, 2) array when the goal cannot be reached."""
    nx, ny = blocked.shape
    n = nx * ny
    cost = np.full(n, np.inf)
    came = np.full(n, -1, dtype=np.int64)
    s = si * ny + sj
    g = gi * ny + gj
    cost[s] = 0.0
    heap = [(math.sqrt(float((gi - si) ** 2 + (gj - sj) ** 2)), 0.0, s)]
    while len(heap) > 0:
        _f, c, cur = heapq.heappop(heap)
        if cur == g:
            m = 1
            k = cur
            while came[k] >= 0:
                k = came[k]
                m += 1
            out = np.empty((m, 2), dtype=np.int64)
            k = cur
            for q in range(m - 1, -1, -1):
                out[q, 0] = k // ny
                out[q, 1] = k % ny
                k = came[k]
            return out
        if c > cost[cur]:
            continue
        ci, cj = cur // ny, cur % ny
        for d in range(8):
            ni, nj = ci + _DI[d], cj + _DJ[d]
            if ni < 0 or ni >= nx or nj < 0 or nj >= ny or blocked[ni, nj]:
                continue
            nk = ni * ny + nj
            nc = c + math.sqrt(float(_DI[d] * _DI[d] + _DJ[d] * _DJ[d]))
            if nc < cost[nk]:
                cost[nk] = nc
                came[nk] = cur
                heapq.heappush(heap, (nc + math.sqrt(float((gi - ni) ** 2 + (gj - nj) ** 2)), nc, nk))
    return np.empty((0, 2), dtype=np.int64)
