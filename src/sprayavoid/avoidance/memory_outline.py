"""Compiled (numba) kernels of a radar target's outline in the obstacle memory
(:mod:`sprayavoid.avoidance.memory`): its returns, chords and shadow point, and the depth prior —
the unseen footprint guessed behind it for the shield, dropped where a later look sees through it;
and the free space the lasers see through (:func:`carve_beams`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .memory_kernels import CHORD, PRIOR, RETURN, SHADOW, expire_points, file_row, insert_points, take_row, track_rows

#: a carved shadow point must lie this much nearer than the target's nearest return, m
CARVE_MARGIN_M = 0.1
#: a laser beam sees through a remembered point when it passes within this of the point (the
#: point's radius, ``MemoryConfig.min_radius_m`` by default)…, m
LASER_CARVE_RADIUS_M = 0.05
#: …and reads at least this much farther (the readings' noise is a few cm; a point refreshed by a
#: later return stays where the surface was first seen, on that surface), m
LASER_CARVE_MARGIN_M = 0.15
#: only a beam this close to horizontal carves (|vertical component| of its unit direction): the
#: points are horizontal positions, and a tilted beam passes over or under what stands there
LASER_CARVE_MAX_SLOPE = 0.1
#: largest spacing of the prior's shadow points, m; a shadow point this close to one the track
#: already has only refreshes it
PRIOR_SPACING_M = 0.5
#: a shadow point this close to a surface point of its track adds nothing, m
SHADOW_ON_SURFACE_M = 0.15


@njit(cache=True)
def carve_shadows(x, y, t, tix, surf, n, outline, px, py, c, s, ti):
    """Free space seen through: a ``PRIOR`` point of track ``ti`` inside the azimuth span of the
    target's outline (heading frame, from the drone centre at (px, py)) and nearer than its
    nearest return by ``CARVE_MARGIN_M`` lies where the radar's rays passed on to the target — it
    is dropped (its time set to −inf, so the next :func:`expire_points` removes it). Returns 1 if
    any point was dropped."""
    k = outline.shape[0]
    if k < 3:
        return 0
    a_left = math.atan2(outline[1, 1], outline[1, 0])
    a_right = math.atan2(outline[2, 1], outline[2, 0])
    lo, hi = min(a_left, a_right) - 1e-6, max(a_left, a_right) + 1e-6  # the silhouette rays included
    r0 = math.hypot(outline[0, 0], outline[0, 1]) - CARVE_MARGIN_M
    dropped = 0
    for i in range(n):
        if tix[i] != ti or surf[i] != PRIOR:
            continue
        dx, dy = x[i] - px, y[i] - py
        f, lat = dx * c + dy * s, -dx * s + dy * c
        if f > 0.0 and math.hypot(f, lat) < r0 and lo <= math.atan2(lat, f) <= hi:
            t[i] = -math.inf
            dropped = 1
    return dropped


@njit(cache=True)
def _shadow_prior(outline, depth_max_m, shadow_depth_m):
    """Points (m, 2) (heading frame) of the depth prior, the obstacle's unseen footprint: the back
    of a footprint as deep as the target is wide (a square prior, at most ``depth_max_m``), placed
    on the plane that far behind the nearest return across the view, behind each outline point
    along the nearest return's ray, and along the two sides of the shadow (behind the leftmost and
    rightmost returns) at most ``PRIOR_SPACING_M`` apart. None (0 rows) for a target not wider
    than ``shadow_depth_m`` (or without left and right returns): its single shadow point covers it."""
    k = outline.shape[0]
    f0, l0 = outline[0, 0], outline[0, 1]
    d0 = math.hypot(f0, l0)
    width = math.hypot(outline[1, 0] - outline[2, 0], outline[1, 1] - outline[2, 1]) if k >= 3 else 0.0
    depth = min(width, depth_max_m)
    if d0 < 1e-6 or depth <= shadow_depth_m:
        return np.empty((0, 2))
    ux, uy = f0 / d0, l0 / d0
    back = d0 + depth  # the back plane, along u
    # the back edge from leftmost over nearest to rightmost, and the two sides
    nb = int(math.ceil(width / PRIOR_SPACING_M)) + 1
    ns = int(math.ceil(depth / PRIOR_SPACING_M))
    out = np.empty((2 * nb + 2 * ns + k, 2))
    m = 0
    for a, b in ((1, 0), (0, 2)):
        for i in range(nb):
            w = i / (nb - 1) if nb > 1 else 0.0
            qf = outline[a, 0] + w * (outline[b, 0] - outline[a, 0])
            ql = outline[a, 1] + w * (outline[b, 1] - outline[a, 1])
            go = back - (qf * ux + ql * uy)
            if go > 0.0:
                out[m, 0], out[m, 1] = qf + go * ux, ql + go * uy
                m += 1
    for a in (1, 2):
        go_end = back - (outline[a, 0] * ux + outline[a, 1] * uy)
        for i in range(1, ns):
            g = go_end * i / ns
            if g > 0.0:
                out[m, 0], out[m, 1] = outline[a, 0] + g * ux, outline[a, 1] + g * uy
                m += 1
    for a in range(3, k):
        go = back - (outline[a, 0] * ux + outline[a, 1] * uy)
        if go > 0.0:
            out[m, 0], out[m, 1] = outline[a, 0] + go * ux, outline[a, 1] + go * uy
            m += 1
    return out[:m]


@njit(cache=True)
def insert_outline(x, y, r, t, tix, surf, n, outline, px, py, c, s, radius, ti, t_s, merge_m, shadow_depth_m,
                   prior_depth_max_m):
    """Merge one confirmed radar target of track ``ti`` (:func:`insert_points`): its outline
    (k, 2) — nearest, leftmost, rightmost, farthest-forward return, heading frame (forward,
    lateral) from the drone centre at (px, py), heading (cos, sin) = (c, s) — plus points on the
    chords leftmost → nearest → rightmost at most ``merge_m`` apart (for a convex obstacle a chord
    between two of its surface points lies inside it: they close the gaps between returns, a box
    face seen only at its corners; kind ``CHORD``); a shadow point ``shadow_depth_m`` farther
    along the nearest return's ray (the obstacle's unseen depth; the leftmost and rightmost
    returns graze the outline, a shadow along their rays would leave it); and, for a target wider
    than that, the depth prior (:func:`_shadow_prior`, kind ``PRIOR``, :func:`insert_shadows`: a
    footprint as deep as it is wide, at most ``prior_depth_max_m``, for the shield). Prior points
    of earlier looks that this look sees through are dropped first (:func:`carve_shadows`).
    Returns the new row count and the changed flag of :func:`insert_points`."""
    k = outline.shape[0]
    carved = carve_shadows(x, y, t, tix, surf, n, outline, px, py, c, s, ti)
    n_chord = 0
    if k >= 3:
        for a, b in ((1, 0), (0, 2)):
            d = math.hypot(outline[b, 0] - outline[a, 0], outline[b, 1] - outline[a, 1])
            n_chord += int(d / merge_m)
    prior = _shadow_prior(outline, prior_depth_max_m, shadow_depth_m)
    m = k + n_chord + 1 + prior.shape[0]
    pf = np.empty(m)
    pl = np.empty(m)
    on = np.full(m, RETURN, dtype=np.int8)
    for i in range(k):
        pf[i], pl[i] = outline[i, 0], outline[i, 1]
    j = k
    if k >= 3:
        for a, b in ((1, 0), (0, 2)):
            d = math.hypot(outline[b, 0] - outline[a, 0], outline[b, 1] - outline[a, 1])
            q = int(d / merge_m)
            for i in range(1, q + 1):
                u = i / (q + 1)
                pf[j] = outline[a, 0] + u * (outline[b, 0] - outline[a, 0])
                pl[j] = outline[a, 1] + u * (outline[b, 1] - outline[a, 1])
                on[j] = CHORD
                j += 1
    f, lat = outline[0, 0], outline[0, 1]
    d = math.hypot(f, lat)
    if shadow_depth_m > 0.0 and d > 1e-6:
        pf[j] = f + shadow_depth_m * f / d
        pl[j] = lat + shadow_depth_m * lat / d
        on[j] = SHADOW
        j += 1
    n_seen = j
    for i in range(prior.shape[0]):
        pf[j], pl[j] = prior[i, 0], prior[i, 1]
        on[j] = PRIOR
        j += 1
    wx = np.empty(j)
    wy = np.empty(j)
    for i in range(j):
        wx[i] = px + pf[i] * c - pl[i] * s
        wy[i] = py + pf[i] * s + pl[i] * c
    n, changed = insert_points(x, y, r, t, tix, surf, n, wx[:n_seen], wy[:n_seen], radius, ti, t_s, merge_m,
                               on[:n_seen])
    n, changed_prior = insert_shadows(x, y, r, t, tix, surf, n, wx[n_seen:], wy[n_seen:], radius, ti, t_s, PRIOR)
    return n, max(changed, changed_prior, carved)


@njit(cache=True)
def insert_shadows(x, y, r, t, tix, surf, n, new_x, new_y, radius, ti, t_s, kind):
    """Merge the shadow points (new_x, new_y) of one look at track ``ti``: the shadow is a guess
    that moves a little with every look, so a new shadow point within ``PRIOR_SPACING_M`` of a
    shadow point the track already had (or within ``SHADOW_ON_SURFACE_M`` of a surface point)
    only refreshes that point's time; the others are
    appended (or replace the oldest row when the arrays are full), of ``kind``. The points of
    one look never merge with each other (they are spaced by :func:`_shadow_prior`). So the shadow
    neither piles up points nor changes the geometry at every scan. Returns the new row count and
    the changed flag (a point added)."""
    cap = x.shape[0]
    n0 = n
    m2 = PRIOR_SPACING_M * PRIOR_SPACING_M
    s2 = SHADOW_ON_SURFACE_M * SHADOW_ON_SURFACE_M
    changed = 0
    rows, m = track_rows(tix, n0, ti, new_x.shape[0])  # the track's own rows among the first n0
    for j in range(new_x.shape[0]):
        qx, qy = new_x[j], new_y[j]
        best = -1
        best_d = math.inf
        for q in range(m):
            i = rows[q]
            dx, dy = x[i] - qx, y[i] - qy
            d = dx * dx + dy * dy
            if d < (m2 if surf[i] == PRIOR else s2) and d < best_d:
                best, best_d = i, d
        if best >= 0:
            if t[best] > -math.inf:  # a point seen through (carved) stays carved
                t[best] = t_s
            continue
        best, n = take_row(t, n, cap)
        x[best], y[best], r[best], t[best], tix[best], surf[best] = qx, qy, radius, t_s, ti, kind
        if best < n0:  # an old row taken over (the arrays full) is now one of the track's first n0
            m = file_row(rows, m, best)
        changed = 1
    return n, changed


@njit(cache=True)
def clear_prior_around(x, y, t, surf, n, px, py, radius_m):
    """The vehicle is where it flies: ``PRIOR`` points within ``radius_m`` of (px, py) lie in free
    space and are dropped (time set to −inf, removed at the next :func:`expire_points`). Returns
    1 if any was dropped."""
    r2 = radius_m * radius_m
    dropped = 0
    for i in range(n):
        if surf[i] == PRIOR and t[i] > -math.inf:
            dx, dy = x[i] - px, y[i] - py
            if dx * dx + dy * dy < r2:
                t[i] = -math.inf
                dropped = 1
    return dropped


@njit(cache=True)
def expire_tick(x, y, r, t, tix, surf, n, px, py, radius_m, t_min):
    """A tick's expiry in one call: :func:`clear_prior_around` (when ``radius_m`` > 0), then
    :func:`~.memory_kernels.expire_points`. Returns the new row count."""
    if radius_m > 0.0:
        clear_prior_around(x, y, t, surf, n, px, py, radius_m)
    return expire_points(x, y, r, t, tix, surf, n, t_min)


@njit(cache=True, inline="always")
def _beam(pos_b, dirs_b, nav, R, k, reading, margin, max_slope):
    """Laser ``k``'s horizontal beam in the world at pose (``nav``, ``R``) with its reading: origin
    x, y, unit direction x, y and the free length before the reading less ``margin`` (≤ 0: none)."""
    ox = nav[0] + R[0, 0] * pos_b[k, 0] + R[0, 1] * pos_b[k, 1] + R[0, 2] * pos_b[k, 2]
    oy = nav[1] + R[1, 0] * pos_b[k, 0] + R[1, 1] * pos_b[k, 1] + R[1, 2] * pos_b[k, 2]
    ux = R[0, 0] * dirs_b[k, 0] + R[0, 1] * dirs_b[k, 1] + R[0, 2] * dirs_b[k, 2]
    uy = R[1, 0] * dirs_b[k, 0] + R[1, 1] * dirs_b[k, 1] + R[1, 2] * dirs_b[k, 2]
    uz = R[2, 0] * dirs_b[k, 0] + R[2, 1] * dirs_b[k, 1] + R[2, 2] * dirs_b[k, 2]
    h = math.sqrt(ux * ux + uy * uy)
    if not (math.isfinite(reading) and abs(uz) <= max_slope and h > 0.0):
        return ox, oy, 1.0, 0.0, -1.0
    return ox, oy, ux / h, uy / h, (reading - margin) * h


@njit(cache=True)
def carve_beams(x, y, t, tix, n, ti, pos_b, dirs_b, nav, R, readings, prev_nav, prev_R, prev_readings, margin, max_slope,
                radius_m):
    """Free space the lasers see through: a point of track ``ti`` lying within ``radius_m`` of laser
    k's beam both now (pose ``nav``, ``R``, its reading ``readings[k]``) and at its previous reading
    (``prev_*``) — each beam level within ``max_slope`` and taken up to its reading less ``margin``
    (horizontal; ``pos_b``, ``dirs_b``: the lasers' mounts and unit directions in the body frame) —
    is dropped (time set to −inf, removed by the next :func:`~.memory_kernels.expire_points`).
    Returns 1 if any was."""
    r2 = radius_m * radius_m
    dropped = 0
    for k in range(pos_b.shape[0]):
        now = _beam(pos_b, dirs_b, nav, R, k, readings[k], margin, max_slope)
        before = _beam(pos_b, dirs_b, prev_nav, prev_R, k, prev_readings[k], margin, max_slope)
        if not (now[4] > 0.0 and before[4] > 0.0):
            continue
        for i in range(n):
            if tix[i] != ti or t[i] == -math.inf:
                continue
            inside = True
            for ox, oy, ux, uy, reach in (now, before):
                dx, dy = x[i] - ox, y[i] - oy
                s = min(max(dx * ux + dy * uy, 0.0), reach)
                ex, ey = dx - s * ux, dy - s * uy
                if ex * ex + ey * ey > r2:
                    inside = False
                    break
            if inside:
                t[i] = -math.inf
                dropped = 1
    return dropped
