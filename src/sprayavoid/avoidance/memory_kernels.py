"""Compiled (numba) array kernels of the obstacle memory (:mod:`sprayavoid.avoidance.memory`).

The memory keeps its points in flat arrays — x, y, radius, time last seen, track index — and
these kernels do the per-tick work over them: merging new points, selecting the shield's rows
and reducing the points per track in the heading frame. Track indices are small integers
(0 .. number of tracks − 1); the memory maps them to radar track keys.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: kinds of remembered points (``surf``): a shadow point behind a return, a point on a chord
#: between returns (inside a convex obstacle), a return on the obstacle's surface, and a point of
#: the depth prior (:mod:`.memory_outline`: a guess of the unseen footprint, read by the shield
#: only — the machine's extents and the planning blobs stay with what was seen)
SHADOW, CHORD, RETURN, PRIOR = 0, 1, 2, 3

#: a merged return replaces a remembered point when its radius (half the beam width at its range)
#: is below this fraction of the point's: seen from less than half as far
CLOSER_LOOK = 0.5


@njit(cache=True, inline="always")
def take_row(t, n, cap):
    """The row a new point goes to: the next free one (the count grows), or the oldest (the one
    seen longest ago) when all ``cap`` rows are taken. Returns (row, new count)."""
    if n < cap:
        return n, n + 1
    best = 0
    for i in range(1, n):
        if t[i] < t[best]:
            best = i
    return best, n


@njit(cache=True)
def insert_points(x, y, r, t, tix, surf, n, new_x, new_y, radius, ti, t_s, merge_m, surface):
    """Merge points (new_x, new_y) of track ``ti`` into the first ``n`` rows: a point within
    ``merge_m`` of a point of the same track refreshes that point (its time) without moving it —
    the outline seen first stays, later returns from about as far (a canopy's top seen once its
    near face is below the field of view) do not pull it inward — unless the new return comes
    from a much closer look (radius below ``CLOSER_LOOK`` times the old one: a point first seen
    from far, with the far look's angular error, is replaced); others are appended, or replace
    the oldest row when the arrays are full. ``surf`` holds each row's kind (``SHADOW``, ``CHORD``,
    ``RETURN``; a shadow point merged with a surface point becomes ``CHORD``: only points placed
    by a return are ``RETURN``), ``surface`` (len(new_x),) the new points' kinds. Points of the
    depth prior (``PRIOR``) take no part in the merging: a surface point drops those of its track
    within ``merge_m`` (the surface has been seen there).
    Returns the new row count and whether any row changed besides its time (0 or 1: a point
    added, moved or of another kind; refreshing times alone changes no geometry)."""
    cap = x.shape[0]
    m2 = merge_m * merge_m
    changed = 0
    rows, m = track_rows(tix, n, ti, new_x.shape[0])  # only the track's own rows can merge
    for j in range(new_x.shape[0]):
        qx, qy, on_surface = new_x[j], new_y[j], surface[j]
        best = -1
        best_d = m2
        for q in range(m):
            i = rows[q]
            dx, dy = x[i] - qx, y[i] - qy
            d = dx * dx + dy * dy
            if surf[i] == PRIOR:
                if d <= m2 and on_surface != SHADOW and t[i] > -math.inf:
                    t[i] = -math.inf  # the guess gives way to what was seen (dropped at the next expiry)
                    changed = 1
                continue
            if d <= best_d:
                best, best_d = i, d
        if best >= 0:
            t[best] = t_s
            if radius < CLOSER_LOOK * r[best]:
                # a much closer look (half the beam width or less) is much more accurate: it wins
                x[best], y[best], r[best], surf[best] = qx, qy, radius, on_surface
                changed = 1
            elif on_surface != SHADOW and surf[best] == SHADOW:
                # a shadow point met by the surface is on it, but not where a return was: it counts
                # as surface for the blobs, never as a return for the circle of a round obstacle
                surf[best] = CHORD
                changed = 1
            continue
        best, n = take_row(t, n, cap)
        x[best], y[best], r[best], t[best], tix[best], surf[best] = qx, qy, radius, t_s, ti, on_surface
        m = file_row(rows, m, best)
        changed = 1
    return n, changed


@njit(cache=True, inline="always")
def track_rows(tix, n, ti, extra):
    """The rows of track ``ti`` among the first ``n``, ascending, in an array with room for
    ``extra`` more (:func:`file_row`), and their count: the merging kernels visit only those,
    in the order a pass over all rows would."""
    rows = np.empty(n + extra, dtype=np.int64)
    m = 0
    for i in range(n):
        if tix[i] == ti:
            rows[m] = i
            m += 1
    return rows, m


@njit(cache=True, inline="always")
def file_row(rows, m, row):
    """Add ``row`` (just given to the track) to its ``m`` ascending rows, unless it is one of them
    already (an old row of its own taken over); returns the new count."""
    q = m
    while q > 0 and rows[q - 1] > row:
        q -= 1
    if q > 0 and rows[q - 1] == row:
        return m
    for k in range(m, q, -1):
        rows[k] = rows[k - 1]
    rows[q] = row
    return m + 1


@njit(cache=True)
def expire_points(x, y, r, t, tix, surf, n, t_min):
    """Drop the rows last seen before ``t_min`` (order kept). Returns the new row count."""
    m = 0
    for i in range(n):
        if t[i] >= t_min:
            if m != i:
                x[m], y[m], r[m], t[m], tix[m], surf[m] = x[i], y[i], r[i], t[i], tix[i], surf[i]
            m += 1
    return m


@njit(cache=True)
def shield_rows(x, y, r, tix, surf, n, threat, px, py, reach_m, clearance_m, with_prior):
    """Rows (K, 3) x, y, radius + clearance of the threat tracks' points within ``reach_m``
    (plus their radius) of (px, py), and their track indices (K,); the depth-prior points
    (``PRIOR``) only ``with_prior``."""
    keep = np.zeros(n, dtype=np.bool_)
    k = 0
    for i in range(n):
        if threat[tix[i]] and (with_prior or surf[i] != PRIOR):
            dx, dy = x[i] - px, y[i] - py
            lim = reach_m + r[i]
            if dx * dx + dy * dy <= lim * lim:
                keep[i] = True
                k += 1
    rows = np.empty((k, 3))
    idx = np.empty(k, dtype=np.int64)
    j = 0
    for i in range(n):
        if keep[i]:
            rows[j, 0], rows[j, 1], rows[j, 2] = x[i], y[i], r[i] + clearance_m
            idx[j] = tix[i]
            j += 1
    return rows, idx


@njit(cache=True, inline="always")
def _put_row(rows, keys, k, x, y, big_r, key, relax_key, relax_by, px, py, reach_m):
    """Append the disc (x, y, ``big_r``) of track ``key`` to rows[k] when its edge lies within
    ``reach_m`` of (px, py) — after lifting ``relax_by`` from the discs of track ``relax_key``.
    Returns the new row count."""
    if key == relax_key and relax_key >= 0 and relax_by > 0.0:
        big_r -= relax_by
    dx, dy = x - px, y - py
    if math.sqrt(dx * dx + dy * dy) - big_r <= reach_m:
        rows[k, 0], rows[k, 1], rows[k, 2] = x, y, big_r
        keys[k] = key
        k += 1
    return k


@njit(cache=True)
def tick_rows(x, y, r, tix, surf, n, threat, track_keys, discs, disc_keys, prov, prov_key, walls, wall_keys, px, py,
              clearance_m, with_prior, relax_key, relax_by, reach_m, near_m):
    """The shield's rows of one tick in one pass, and whether a threat lies near the centre.

    Rows (K, 3) x, y, radius + ``clearance_m`` and their track keys (K,), in this order: the threat
    tracks' points (the depth prior, ``PRIOR``, only ``with_prior``; ``track_keys``: track index →
    key), the discs ``discs`` (M, 3) of radius R (round-obstacle circles) with keys ``disc_keys``,
    the unconfirmed returns ``prov`` (P, 3: x, y, radius) with key ``prov_key``, and the walls
    ``walls`` (W, 3; their radius already holds the clearance) with keys ``wall_keys``. The
    rows of track ``relax_key`` (≥ 0) keep ``relax_by`` less (the margin beyond d_s lifted from the obstacle avoided);
    only rows whose edge lies within ``reach_m`` of (px, py) are kept
    (:func:`~sprayavoid.control.shield.rows_within`).

    ``near``: whether a threat point (not of the prior), a disc or an unconfirmed return — at no
    clearance — has its edge closer than ``near_m`` to (px, py) (the heading hold,
    :func:`~sprayavoid.sim.shield_input.hold_yaw`)."""
    cap = n + discs.shape[0] + prov.shape[0] + walls.shape[0]
    rows = np.empty((cap, 3))
    keys = np.empty(cap, dtype=np.int64)
    k = 0
    near = False
    for i in range(n):
        if not threat[tix[i]]:
            continue
        is_prior = surf[i] == PRIOR
        if not is_prior:
            dx, dy = x[i] - px, y[i] - py
            if math.sqrt(dx * dx + dy * dy) - r[i] < near_m:
                near = True
        if with_prior or not is_prior:
            k = _put_row(rows, keys, k, x[i], y[i], r[i] + clearance_m, track_keys[tix[i]], relax_key, relax_by, px, py,
                         reach_m)
    for group in range(2):
        src = discs if group == 0 else prov
        for i in range(src.shape[0]):
            dx, dy = src[i, 0] - px, src[i, 1] - py
            if math.sqrt(dx * dx + dy * dy) - src[i, 2] < near_m:
                near = True
            key = disc_keys[i] if group == 0 else prov_key
            k = _put_row(rows, keys, k, src[i, 0], src[i, 1], src[i, 2] + clearance_m, key, relax_key, relax_by, px, py,
                         reach_m)
    for i in range(walls.shape[0]):
        k = _put_row(rows, keys, k, walls[i, 0], walls[i, 1], walls[i, 2], wall_keys[i], relax_key, relax_by, px, py,
                     reach_m)
    return rows[:k], keys[:k], near


@njit(cache=True)
def track_views(x, y, tix, surf, n, n_tracks, px, py, c, s, mount_f, half_fov, max_range, behind_m, reach_m, out):
    """Per-track reductions of the points in the heading frame (forward f, lateral l from the
    drone centre), written into the first ``n_tracks`` rows of ``out`` (≥ n_tracks, 8; an array
    the caller keeps: a returned array costs numba ≈ 0.8 µs to box) — one row per track index
    (points of the depth prior, kind ``PRIOR``, left out: the machine plans with what was seen):

    0 farthest forward f of all its points (−inf: none)
    1–4 extent over the points with −behind ≤ f ≤ reach and |l| ≤ reach: f min, f max, l min,
      l max (nan: none)
    5–7 the nearest point inside the radar's horizontal field of view (from the mount point
      ``mount_f`` ahead of the centre, within ``max_range``): range, azimuth (nan: none), and
      the smallest |l| of the points in view
    """
    for k in range(n_tracks):
        out[k, 0] = -np.inf
        out[k, 1] = np.nan
        out[k, 2] = np.nan
        out[k, 3] = np.nan
        out[k, 4] = np.nan
        out[k, 5] = np.nan
        out[k, 6] = np.nan
        out[k, 7] = np.inf
    for i in range(n):
        if surf[i] == PRIOR:
            continue
        k = tix[i]
        dx, dy = x[i] - px, y[i] - py
        f = dx * c + dy * s
        lat = -dx * s + dy * c
        if f > out[k, 0]:
            out[k, 0] = f
        if -behind_m <= f <= reach_m and abs(lat) <= reach_m:
            if not (out[k, 1] <= f):
                out[k, 1] = f
            if not (out[k, 2] >= f):
                out[k, 2] = f
            if not (out[k, 3] <= lat):
                out[k, 3] = lat
            if not (out[k, 4] >= lat):
                out[k, 4] = lat
        fr = f - mount_f
        if fr > 0.0:
            rng = math.sqrt(fr * fr + lat * lat)
            az = math.atan2(lat, fr)
            if abs(az) <= half_fov and rng <= max_range:
                if not (out[k, 5] <= rng):
                    out[k, 5] = rng
                    out[k, 6] = az
                if abs(lat) < out[k, 7]:
                    out[k, 7] = abs(lat)


@njit(cache=True)
def nearest_row(x, y, r, n, px, py):
    """Index of the point whose disc edge is nearest (px, py), and that distance (−1, inf: none)."""
    best = -1
    best_d = np.inf
    for i in range(n):
        d = math.sqrt((x[i] - px) ** 2 + (y[i] - py) ** 2) - r[i]
        if d < best_d:
            best, best_d = i, d
    return best, best_d
