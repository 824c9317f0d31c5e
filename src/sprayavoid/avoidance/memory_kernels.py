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

#: a merged return replaces a remembered point when its radius (half the beam width at its range)
#: is below this fraction of the point's: seen from less than half as far
CLOSER_LOOK = 0.5


@njit(cache=True)
def insert_points(x, y, r, t, tix, surf, n, new_x, new_y, radius, ti, t_s, merge_m, surface):
    """Merge points (new_x, new_y) of track ``ti`` into the first ``n`` rows: a point within
    ``merge_m`` of a point of the same track refreshes that point (its time) without moving it —
    the outline seen first stays, later returns from about as far (a canopy's top seen once its
    near face is below the field of view) do not pull it inward — unless the new return comes
    from a much closer look (radius below ``CLOSER_LOOK`` times the old one: a point first seen
    from far, with the far look's angular error, is replaced); others are appended, or replace
    the oldest row when the arrays are full. ``surf`` marks the rows that are returns on the surface
    (not shadow points behind them). Returns the new row count."""
    cap = x.shape[0]
    m2 = merge_m * merge_m
    for j in range(new_x.shape[0]):
        qx, qy = new_x[j], new_y[j]
        best = -1
        best_d = m2
        for i in range(n):
            if tix[i] != ti:
                continue
            dx, dy = x[i] - qx, y[i] - qy
            d = dx * dx + dy * dy
            if d <= best_d:
                best, best_d = i, d
        if best >= 0:
            t[best] = t_s
            if radius < CLOSER_LOOK * r[best]:
                # a much closer look (half the beam width or less) is much more accurate: it wins
                x[best], y[best], r[best], surf[best] = qx, qy, radius, surface
            elif surface:
                surf[best] = True
            continue
        if n < cap:
            best = n
            n += 1
        else:
            best = 0
            for i in range(1, n):
                if t[i] < t[best]:
                    best = i
        x[best], y[best], r[best], t[best], tix[best], surf[best] = qx, qy, radius, t_s, ti, surface
    return n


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
def shield_rows(x, y, r, tix, n, threat, px, py, reach_m, clearance_m):
    """Rows (K, 3) x, y, radius + clearance of the threat tracks' points within ``reach_m``
    (plus their radius) of (px, py), and their track indices (K,)."""
    keep = np.zeros(n, dtype=np.bool_)
    k = 0
    for i in range(n):
        if threat[tix[i]]:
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


@njit(cache=True)
def track_views(x, y, tix, n, n_tracks, px, py, c, s, mount_f, half_fov, max_range, behind_m, reach_m):
    """Per-track reductions of the points in the heading frame (forward f, lateral l from the
    drone centre) — one row per track index:

    0 farthest forward f of all its points (−inf: none)
    1–4 extent over the points with −behind ≤ f ≤ reach and |l| ≤ reach: f min, f max, l min,
      l max (nan: none)
    5–7 the nearest point inside the radar's horizontal field of view (from the mount point
      ``mount_f`` ahead of the centre, within ``max_range``): range, azimuth (nan: none), and
      the smallest |l| of the points in view
    """
    out = np.empty((n_tracks, 8))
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
    return out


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
