"""Joins between legs planned around remembered obstacles (beyond the paper).

An avoidance can carry the vehicle past a leg's end; the straight flight back to the next
leg's start may then cross the obstacle just avoided. :func:`plan_join` plans the join from
where the vehicle is: straight when the segment keeps clear of every obstacle disc, otherwise
A* on an occupancy grid of the discs (8-connected, Euclidean costs and heuristic), shortened by
line of sight. :func:`free_leg_start` moves a leg start that lies within an obstacle's safe
distance along the leg to the first free point, so the alignment never aims into an obstacle.

Discs are rows (x, y, R) with R = point radius + safe distance (the shield's rows), m.
"""

from __future__ import annotations

import math

import numpy as np

from .join_kernels import astar, occupancy, segment_clear_kernel

#: occupancy grid cell, m
GRID_M = 0.25
#: extra room around the discs for the planned path (the shield keeps d_s; the plan keeps more), m
PLAN_MARGIN_M = 0.3
#: the grid extends this far beyond the start, the goal and the discs that matter, m
GRID_PAD_M = 6.0


def segment_clear(a, b, discs: np.ndarray, margin_m: float = 0.0) -> bool:
    """True when the segment a → b stays at least R + margin from every disc centre."""
    if len(discs) == 0:
        return True
    return segment_clear_kernel(
        float(a[0]), float(a[1]), float(b[0]), float(b[1]), np.ascontiguousarray(discs, dtype=np.float64),
        float(margin_m),
    )


def point_free(p, discs: np.ndarray, margin_m: float = 0.0) -> bool:
    return segment_clear(p, p, discs, margin_m)


def free_leg_start(start, direction, length_m: float, discs: np.ndarray, step_m: float = 0.25) -> tuple[float, float] | None:
    """The first point along the leg (start + s·direction, 0 ≤ s < length) outside every disc
    (with the planning margin), or None when the whole leg lies within obstacles' safe distance."""
    sx, sy = float(start[0]), float(start[1])
    ux, uy = float(direction[0]), float(direction[1])
    n = int(length_m / step_m)
    for i in range(n + 1):
        s = i * step_m
        if s >= length_m and i > 0:
            break
        p = (sx + s * ux, sy + s * uy)
        if point_free(p, discs, PLAN_MARGIN_M):
            return p
    return None


def plan_join(start, goal, discs: np.ndarray, margin_m: float = PLAN_MARGIN_M) -> list[tuple[float, float]] | None:
    """Via points from ``start`` to ``goal`` (the goal last) keeping R + margin from every disc.

    Returns ``[goal]`` when the straight segment is clear, a shortened A* path otherwise, or
    None when no path exists on the grid (the goal enclosed, or the start boxed in).
    """
    start = (float(start[0]), float(start[1]))
    goal = (float(goal[0]), float(goal[1]))
    if segment_clear(start, goal, discs, margin_m):
        return [goal]
    lo = np.minimum(start, goal) - GRID_PAD_M
    hi = np.maximum(start, goal) + GRID_PAD_M
    near = (discs[:, 0] + discs[:, 2] >= lo[0]) & (discs[:, 0] - discs[:, 2] <= hi[0])
    near &= (discs[:, 1] + discs[:, 2] >= lo[1]) & (discs[:, 1] - discs[:, 2] <= hi[1])
    d = discs[near]
    if len(d):
        lo = np.minimum(lo, (d[:, :2] - d[:, 2:3]).min(axis=0) - GRID_M * 2)
        hi = np.maximum(hi, (d[:, :2] + d[:, 2:3]).max(axis=0) + GRID_M * 2)
    nx = int(math.ceil((hi[0] - lo[0]) / GRID_M)) + 1
    ny = int(math.ceil((hi[1] - lo[1]) / GRID_M)) + 1
    gx = lo[0] + GRID_M * np.arange(nx)
    gy = lo[1] + GRID_M * np.arange(ny)
    blocked = occupancy(gx, gy, np.ascontiguousarray(d, dtype=np.float64), float(margin_m))

    def cell(p):
        return (int(round((p[0] - lo[0]) / GRID_M)), int(round((p[1] - lo[1]) / GRID_M)))

    s_c, g_c = cell(start), cell(goal)
    if point_free(goal, d, margin_m):
        blocked[g_c] = False  # the goal is free; its cell centre may not be
    if blocked[g_c]:
        return None
    escape: list[tuple[float, float]] = []
    if blocked[s_c]:
        # the vehicle is inside a margin (an avoidance ended close): leave by the nearest free cell
        free = _nearest_free(blocked, s_c)
        if free is None:
            return None
        escape = [(float(gx[free[0]]), float(gy[free[1]]))]
        s_c = free
    path = astar(blocked, s_c[0], s_c[1], g_c[0], g_c[1])
    if len(path) == 0:
        return None
    pts = escape + [(float(gx[i]), float(gy[j])) for i, j in path.tolist()]
    pts[-1] = goal
    # shorten by line of sight (greedy string pulling)
    out: list[tuple[float, float]] = escape[:1]
    cur = escape[0] if escape else start
    i = 1 if escape else 0
    while i < len(pts):
        j = len(pts) - 1
        while j > i and not segment_clear(cur, pts[j], d, margin_m * 0.5):
            j -= 1
        out.append(pts[j])
        cur = pts[j]
        i = j + 1
    return out


_MOVES = tuple((di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj)


def _nearest_free(blocked: np.ndarray, s: tuple[int, int]) -> tuple[int, int] | None:
    """The free cell nearest to ``s`` (breadth first through blocked cells), or None."""
    nx, ny = blocked.shape
    seen = {s}
    frontier = [s]
    while frontier:
        nxt = []
        for cur in frontier:
            for di, dj, _w in _MOVES:
                n = (cur[0] + di, cur[1] + dj)
                if not (0 <= n[0] < nx and 0 <= n[1] < ny) or n in seen:
                    continue
                if not blocked[n]:
                    return n
                seen.add(n)
                nxt.append(n)
        frontier = nxt
    return None
