"""Collision shield (runtime assurance), compiled: limit a horizontal velocity request so that the
predicted stop keeps a clearance from every remembered obstacle point. Beyond the paper.

Predicted path. The guidance shapes every change of the velocity reference at the tilt limit,
a = g tan θ_max(P_LQ) (the braking Eq 17 assumes), and the vehicle follows with a lag. From
position p, flying at v_c and asked for v, the vehicle is predicted to

1. keep v_c for the response lag t_r,
2. change from v_c to v at a (a parabola, taken through its midpoint),
3. and stop from v at a — the stop that the next tick could still command,

so the stop distance from a speed v alone is L(v) = v t_r + v² / (2 a) (Eq 17 with the lag).
An obstacle point c (its disc R = point radius + clearance) is threatened when that path comes
closer than R; a vehicle already inside R (an avoidance ended close, a gust) may slide out but
never get closer than it is.

Limit (slide). For a threatened point only the request's component toward it is lowered — to
the largest value whose path keeps clear (bisection), down to a retreat at the requested speed
when even that is late; the component along it is kept. The pass over all points is repeated
so that a slide past one cannot push the path into another; if a path still enters a disc after
that, the shield commands a hover (no safe motion exists).

ArduPilot's AC_Avoid and PX4's collision prevention limit the velocity toward an obstacle in the
same spirit (stopping distance from the braking acceleration, removal of the component toward
it); here for point obstacles remembered in the world frame, with the lag and the current
velocity in the prediction.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: bisection steps of the slide (α resolution 2⁻¹²)
SLIDE_ITERATIONS = 12
#: passes over the points before the shield gives up and hovers
SHIELD_PASSES = 3
SH_NONE, SH_SLIDE, SH_HOVER = 0, 1, 2


@njit(cache=True, inline="always")
def stop_distance(speed, t_r, a):
    """L(v) = v t_r + v² / (2 a): distance to a stop after the lag t_r, braking at a, m."""
    return speed * t_r + speed * speed / (2.0 * a)


@njit(cache=True, inline="always")
def _segment_gap2(ax, ay, bx, by, cx, cy):
    """Squared distance from (cx, cy) to the segment a → b."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    u = 0.0
    if L2 > 1e-18:
        u = ((cx - ax) * dx + (cy - ay) * dy) / L2
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
    qx, qy = ax + u * dx - cx, ay + u * dy - cy
    return qx * qx + qy * qy


@njit(cache=True, inline="always")
def _corners(px, py, cvx, cvy, vx, vy, t_r, a):
    """The predicted path's corners after (px, py), in scalars: the end of the response lag, the
    midpoint and the end of the change to the request, the stop (see :func:`predicted_path`)."""
    x1, y1 = px + cvx * t_r, py + cvy * t_r
    dvx, dvy = vx - cvx, vy - cvy
    T2 = math.sqrt(dvx * dvx + dvy * dvy) / a
    xm = x1 + T2 * (3.0 * cvx + vx) / 8.0
    ym = y1 + T2 * (3.0 * cvy + vy) / 8.0
    x2, y2 = x1 + T2 * (cvx + vx) / 2.0, y1 + T2 * (cvy + vy) / 2.0
    T3 = math.sqrt(vx * vx + vy * vy) / a
    return x1, y1, xm, ym, x2, y2, x2 + vx * T3 / 2.0, y2 + vy * T3 / 2.0


@njit(cache=True)
def predicted_path(px, py, cvx, cvy, vx, vy, t_r, a):
    """Corner points (5, 2) of the predicted path when the vehicle, flying at (cvx, cvy), is
    asked for (vx, vy) and then for a stop: the response lag t_r at the current velocity, the
    change to the request at a (its midpoint included, the path is a parabola there), then the
    stop from the request at a."""
    x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
    out = np.empty((5, 2))
    out[0, 0], out[0, 1] = px, py
    out[1, 0], out[1, 1] = x1, y1
    out[2, 0], out[2, 1] = xm, ym
    out[3, 0], out[3, 1] = x2, y2
    out[4, 0], out[4, 1] = x3, y3
    return out


#: relative and absolute slack of the bounding-box test of :func:`_path_enters`, m² (the
#: segment points rounded a few ulps outside the box can then never be missed)
_BOX_SLACK_REL, _BOX_SLACK_ABS = 1e-9, 1e-12


@njit(cache=True, inline="always")
def _box(px, py, x1, y1, xm, ym, x2, y2, x3, y3):
    """Bounding box (x min, x max, y min, y max) of the predicted path's corners."""
    return min(px, x1, xm, x2, x3), max(px, x1, xm, x2, x3), min(py, y1, ym, y2, y3), max(py, y1, ym, y2, y3)


@njit(cache=True, inline="always")
def _clear_of_box(px, py, box, cx, cy, R):
    """(clear, lim2): whether (cx, cy) is clear of the path for lack of reaching the corners'
    bounding box ``box`` (:func:`_box`) — its gap to the box exceeds R, or the vehicle's own
    distance when it is inside R — and the squared limit the segments are held to."""
    dx, dy = cx - px, cy - py
    d2 = dx * dx + dy * dy
    lim2 = R * R
    if d2 < lim2:
        d = math.sqrt(d2) - 1e-3
        lim2 = d * d if d > 0.0 else 0.0
    gx = max(box[0] - cx, cx - box[1], 0.0)
    gy = max(box[2] - cy, cy - box[3], 0.0)
    return gx * gx + gy * gy > lim2 * (1.0 + _BOX_SLACK_REL) + _BOX_SLACK_ABS, lim2


@njit(cache=True, inline="always")
def _path_enters_box(px, py, x1, y1, xm, ym, x2, y2, x3, y3, box, cx, cy, R):
    """:func:`_path_enters` with the corners' bounding box already computed (:func:`_box`)."""
    clear, lim2 = _clear_of_box(px, py, box, cx, cy, R)
    if clear:
        return False
    return (
        _segment_gap2(px, py, x1, y1, cx, cy) < lim2
        or _segment_gap2(x1, y1, xm, ym, cx, cy) < lim2
        or _segment_gap2(xm, ym, x2, y2, cx, cy) < lim2
        or _segment_gap2(x2, y2, x3, y3, cx, cy) < lim2
    )


@njit(cache=True, inline="always")
def _path_enters(px, py, x1, y1, xm, ym, x2, y2, x3, y3, cx, cy, R):
    """:func:`stop_enters` on the path's corners (from :func:`_corners`): a point whose gap to the
    corners' bounding box already exceeds R (or the vehicle's own distance, inside R) is clear
    without the four segment distances."""
    box = _box(px, py, x1, y1, xm, ym, x2, y2, x3, y3)
    return _path_enters_box(px, py, x1, y1, xm, ym, x2, y2, x3, y3, box, cx, cy, R)


@njit(cache=True, inline="always")
def stop_enters(px, py, cvx, cvy, vx, vy, cx, cy, R, t_r, a):
    """True when the predicted path (:func:`predicted_path`) comes closer to (cx, cy) than R —
    or, already inside R, closer than the vehicle is now (it may slide out, never in).

    The corners come from :func:`_corners` as scalars, not an array: this runs for every near row
    at every guidance step, and an array per call cost most of the flight's time.
    """
    x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
    return _path_enters(px, py, x1, y1, xm, ym, x2, y2, x3, y3, cx, cy, R)


@njit(cache=True, inline="always")
def _beyond(dx, dy, R, reach):
    """dist − R > reach for the offset (dx, dy) (dist = its length), without the square root when
    the squared distance settles it with room to spare."""
    d2 = dx * dx + dy * dy
    lim = reach + R
    if lim >= 0.0 and d2 > lim * lim * (1.0 + 1e-9) + 1e-12:
        return True
    return math.sqrt(d2) - R > reach


@njit(cache=True)
def shield_velocity(px, py, vx, vy, cvx, cvy, obs, t_r, a):
    """Limit the horizontal velocity request (vx, vy) at (px, py), flying at (cvx, cvy) now,
    against obstacle rows ``obs`` (K, 3): x, y, R (radius + kept clearance), m.

    For each row whose predicted path (:func:`stop_enters`) comes too close, the request's
    component toward it is lowered — down to a retreat at the requested speed — to the largest
    value whose path keeps clear (bisection); the component along it is kept (slide). The pass
    over the rows is repeated, so a slide past one cannot push the path into another; if a path
    still enters after that, the shield commands a hover.

    Returns ``(vx, vy, kind, index)``: the limited velocity, ``SH_NONE`` / ``SH_SLIDE`` /
    ``SH_HOVER`` and the row that limited it last (−1: none).
    """
    k = obs.shape[0]
    if k == 0 or a <= 0.0:
        return vx, vy, SH_NONE, -1
    kind = SH_NONE
    last = -1
    cur = math.sqrt(cvx * cvx + cvy * cvy)
    speed = max(math.sqrt(vx * vx + vy * vy), cur, 0.5)
    for _ in range(SHIELD_PASSES):
        changed = False
        reach = cur * t_r + stop_distance(speed, t_r, a) + speed * speed / a
        # the request's path (and its corners' box), recomputed only when a slide changes the request
        x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
        box = _box(px, py, x1, y1, xm, ym, x2, y2, x3, y3)
        for i in range(k):
            cx, cy, R = obs[i, 0], obs[i, 1], obs[i, 2]
            dx, dy = cx - px, cy - py
            if _beyond(dx, dy, R, reach):
                continue
            if not _path_enters_box(px, py, x1, y1, xm, ym, x2, y2, x3, y3, box, cx, cy, R):
                continue
            dist = math.sqrt(dx * dx + dy * dy)
            if dist < 1e-9:
                vx, vy = 0.0, 0.0
                kind, last, changed = SH_SLIDE, i, True
                x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
                box = _box(px, py, x1, y1, xm, ym, x2, y2, x3, y3)
                continue
            nx, ny = dx / dist, dy / dist
            vn = vx * nx + vy * ny
            tx, ty = vx - vn * nx, vy - vn * ny
            # the component toward the row: from a retreat (as fast as the speed budget allows
            # beside the kept component along it) up to the request
            lo, hi = -math.sqrt(max(speed * speed - tx * tx - ty * ty, 0.0)), vn
            if stop_enters(px, py, cvx, cvy, tx + lo * nx, ty + lo * ny, cx, cy, R, t_r, a):
                b = lo  # late: even a retreat does not keep clear — retreat as fast as asked
            else:
                for _j in range(SLIDE_ITERATIONS):
                    mid = 0.5 * (lo + hi)
                    if stop_enters(px, py, cvx, cvy, tx + mid * nx, ty + mid * ny, cx, cy, R, t_r, a):
                        hi = mid
                    else:
                        lo = mid
                b = lo
            vx, vy = tx + b * nx, ty + b * ny
            kind, last, changed = SH_SLIDE, i, True
            x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
            box = _box(px, py, x1, y1, xm, ym, x2, y2, x3, y3)
        if not changed:
            return vx, vy, kind, last
    x1, y1, xm, ym, x2, y2, x3, y3 = _corners(px, py, cvx, cvy, vx, vy, t_r, a)
    for i in range(k):
        if _path_enters(px, py, x1, y1, xm, ym, x2, y2, x3, y3, obs[i, 0], obs[i, 1], obs[i, 2]):
            hx, hy = retreat_velocity(px, py, obs)
            return hx, hy, SH_HOVER, i
    return vx, vy, kind, last


#: a velocity request stays this far below the larger of the mission speed and the current speed
#: (cross-track corrections add to the along-track speed), m/s
SPEED_ALLOWANCE_MPS = 1.0


def reach_bound_m(speed_cap, t_r, a, horizon_s):
    """Largest distance from the vehicle (to a disc's edge) at which a row can matter to
    :func:`shield_velocity` within the next ``horizon_s`` seconds, m: the shield's own reach,
    cur · t_r + L(s) + s² / a, at speeds up to ``speed_cap`` + ``SPEED_ALLOWANCE_MPS``, plus the
    distance flown meanwhile. Rows beyond it can be left out of the shield's input for that time
    without changing its answer (it skips them itself)."""
    s = speed_cap + SPEED_ALLOWANCE_MPS
    # (called per tick from Python: the plain function, the compiled one's arithmetic, without its dispatch)
    return s * t_r + stop_distance.py_func(s, t_r, a) + s * s / a + s * horizon_s


@njit(cache=True)
def _near_rows(rows, px, py, reach_m):
    keep = np.empty(rows.shape[0], dtype=np.int64)
    m = 0
    for i in range(rows.shape[0]):
        dx, dy = rows[i, 0] - px, rows[i, 1] - py
        if math.sqrt(dx * dx + dy * dy) - rows[i, 2] <= reach_m:
            keep[m] = i
            m += 1
    return keep[:m]


@njit(cache=True)
def any_row_within(rows, px, py, reach_m):
    """Whether a row (x, y, R) has its disc edge closer than ``reach_m`` to (px, py) (compiled:
    a per-tick question on a few rows, where numpy's per-call cost would dominate)."""
    for i in range(rows.shape[0]):
        dx, dy = rows[i, 0] - px, rows[i, 1] - py
        if math.sqrt(dx * dx + dy * dy) - rows[i, 2] < reach_m:
            return True
    return False


def rows_within(rows, keys, px, py, reach_m):
    """The rows (K, 3: x, y, R) whose disc edge lies within ``reach_m`` of (px, py), and their keys."""
    if len(rows) == 0:
        return rows, keys
    keep = _near_rows(rows, float(px), float(py), float(reach_m))
    if len(keep) == len(rows):
        return rows, keys
    return rows[keep], keys[keep]


#: speed of the retreat while hovering inside obstacle discs, m/s (a hover holds no position: a
#: slow push away from what is too close keeps it from creeping in)
RETREAT_MPS = 0.15


#: a disc whose edge is this close counts as one the retreat must not move toward, m
RETREAT_NEAR_M = 0.3


@njit(cache=True)
def retreat_velocity(px, py, obs):
    """Hover velocity: a slow push away from every disc the vehicle is inside, weighted by how far
    inside, without a component toward any disc it is in or within ``RETREAT_NEAR_M`` of (zero
    when outside them all or when no such direction is left)."""
    sx = sy = 0.0
    for i in range(obs.shape[0]):
        dx, dy = px - obs[i, 0], py - obs[i, 1]
        d = math.sqrt(dx * dx + dy * dy)
        depth = obs[i, 2] - d
        if depth > 0.0 and d > 1e-9:
            sx += depth * dx / d
            sy += depth * dy / d
    n = math.sqrt(sx * sx + sy * sy)
    if n < 1e-6:
        return 0.0, 0.0
    sx, sy = sx / n, sy / n
    # never toward another disc the vehicle is in or near: the component toward it is removed
    for _ in range(2):
        for i in range(obs.shape[0]):
            dx, dy = px - obs[i, 0], py - obs[i, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d > 1e-9 and d < obs[i, 2] + RETREAT_NEAR_M:
                away = (sx * dx + sy * dy) / d
                if away < 0.0:
                    sx, sy = sx - away * dx / d, sy - away * dy / d
    n = math.sqrt(sx * sx + sy * sy)
    if n < 1e-3:
        return 0.0, 0.0
    return RETREAT_MPS * sx / n, RETREAT_MPS * sy / n
