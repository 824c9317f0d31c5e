"""Collision shield (runtime assurance), compiled: limit a horizontal velocity request so that the
predicted stop keeps the safe distance from every remembered obstacle point. Beyond the paper.

Model of the stop. From position p with a requested velocity v, the vehicle keeps going for the
response lag t_r and then brakes at a along −v̂ (the guidance shapes every reference change at
the tilt limit, a = g tan θ_max(P_LQ), Eq 17): it stops after

    L(v) = |v| t_r + |v|² / (2 a)

along v̂. An obstacle point c with radius r is threatened when that straight stop segment comes
closer than R = r + d_s to c (or when the vehicle is already inside R and moves toward c).

Limit (slide). For a threatened point, only the velocity component toward it is reduced:
v = v_t + α v_n n with n = (c − p)/|c − p|, the largest α ∈ [0, 1] whose stop segment stays
outside R (bisection), α = 0 (pure tangent, which never enters R from outside) when already
inside. Points are taken nearest first, and the whole pass is repeated so that a slide past one
point cannot push the stop into another; if some stop still enters a disc after that, the
shield commands a hover (v = 0: no safe motion exists).

This is how ArduPilot's AC_Avoid and PX4's collision prevention limit the velocity toward an
obstacle (stopping distance from the braking acceleration, component removal), written here for
point obstacles remembered in the world frame.
"""

from __future__ import annotations

import math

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


@njit(cache=True)
def stop_enters(px, py, vx, vy, cx, cy, R, t_r, a):
    """True when the predicted stop from (px, py) at (vx, vy) comes closer than R to (cx, cy).

    Inside R already: true when the velocity has a component toward the point.
    """
    dx, dy = cx - px, cy - py
    d2 = dx * dx + dy * dy
    if d2 < R * R:
        return vx * dx + vy * dy > 1e-9
    v2 = vx * vx + vy * vy
    if v2 < 1e-18:
        return False
    v = math.sqrt(v2)
    ux, uy = vx / v, vy / v
    s = dx * ux + dy * uy
    if s <= 0.0:
        return False
    L = stop_distance(v, t_r, a)
    if s > L:
        s = L
    qx, qy = px + ux * s - cx, py + uy * s - cy
    return qx * qx + qy * qy < R * R


@njit(cache=True)
def shield_velocity(px, py, vx, vy, obs, t_r, a):
    """Limit the horizontal velocity request (vx, vy) at (px, py) against obstacle rows
    ``obs`` (K, 3): x, y, R (radius + safe distance), m.

    Returns ``(vx, vy, kind, index)``: the limited velocity, ``SH_NONE`` / ``SH_SLIDE`` /
    ``SH_HOVER`` and the row that limited it last (−1: none).
    """
    k = obs.shape[0]
    if k == 0 or a <= 0.0:
        return vx, vy, SH_NONE, -1
    kind = SH_NONE
    last = -1
    for _ in range(SHIELD_PASSES):
        changed = False
        reach = stop_distance(math.sqrt(vx * vx + vy * vy), t_r, a)
        for i in range(k):
            cx, cy, R = obs[i, 0], obs[i, 1], obs[i, 2]
            dx, dy = cx - px, cy - py
            dist = math.sqrt(dx * dx + dy * dy)
            if dist - R > reach:
                continue
            if not stop_enters(px, py, vx, vy, cx, cy, R, t_r, a):
                continue
            if dist < 1e-9:
                vx, vy = 0.0, 0.0
            else:
                nx, ny = dx / dist, dy / dist
                vn = vx * nx + vy * ny
                tx, ty = vx - vn * nx, vy - vn * ny
                if dist < R:
                    alpha = 0.0
                else:
                    lo, hi = 0.0, 1.0
                    for _j in range(SLIDE_ITERATIONS):
                        mid = 0.5 * (lo + hi)
                        if stop_enters(px, py, tx + mid * vn * nx, ty + mid * vn * ny, cx, cy, R, t_r, a):
                            hi = mid
                        else:
                            lo = mid
                    alpha = lo
                vx, vy = tx + alpha * vn * nx, ty + alpha * vn * ny
            kind = SH_SLIDE
            last = i
            changed = True
        if not changed:
            return vx, vy, kind, last
    for i in range(k):
        if stop_enters(px, py, vx, vy, obs[i, 0], obs[i, 1], obs[i, 2], t_r, a):
            return 0.0, 0.0, SH_HOVER, i
    return vx, vy, kind, last
