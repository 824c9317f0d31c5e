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
    for j in range(new_x.shape[0]):
        qx, qy, on_surface = new_x[j], new_y[j], surface[j]
        best = -1
        best_d = m2
        for i in range(n):
            if tix[i] != ti:
                continue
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
        changed = 1
    return n, changed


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
def track_views(x, y, tix, surf, n, n_tracks, px, py, c, s, mount_f, half_fov, max_range, behind_m, reach_m):
    """Per-track reductions of the points in the heading frame (forward f, lateral l from the
    drone centre) — one row per track index (points of the depth prior, kind ``PRIOR``, left out:
    the machine plans with what was seen):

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


@njit(cache=True)
def circle_fit(x, y):
    """Least-squares circle through points (Kåsa's algebraic fit): (cx, cy, r), or r = NaN when
    ill-posed (fewer than 5 points, nearly collinear)."""
    m = x.shape[0]
    if m < 5:
        return 0.0, 0.0, math.nan
    A = np.empty((m, 3))
    b = np.empty(m)
    for i in range(m):
        A[i, 0], A[i, 1], A[i, 2] = x[i], y[i], 1.0
        b[i] = x[i] * x[i] + y[i] * y[i]
    sol, _res, rank, sv = np.linalg.lstsq(A, b)
    if rank < 3 or sv[-1] < 1e-6 * sv[0]:
        return 0.0, 0.0, math.nan
    cx, cy = sol[0] / 2.0, sol[1] / 2.0
    r2 = sol[2] + cx * cx + cy * cy
    if not r2 > 0.0:
        return 0.0, 0.0, math.nan
    return cx, cy, math.sqrt(r2)


@njit(cache=True)
def blob_of(px, py, pr, fit_max_per_spread):
    """The planning blob (cx, cy, radius) over one track's surface points (px, py, radius pr;
    NaN radius: fewer than 2): centred on their centroid and reaching the farthest of them (plus
    its radius) — or the circle fitted to them (:func:`circle_fit`) when that is at most
    ``fit_max_per_spread`` × twice the centroid disc's radius (the points lie on an arc) and
    larger than the centroid disc."""
    m = px.shape[0]
    if m < 2:
        return math.nan, math.nan, math.nan
    cx, cy = px.mean(), py.mean()
    rad = 0.0
    for i in range(m):
        rad = max(rad, math.hypot(px[i] - cx, py[i] - cy) + pr[i])
    fx, fy, fr = circle_fit(px, py)
    if fr == fr and fr <= fit_max_per_spread * 2.0 * rad:
        for i in range(m):
            fr = max(fr, math.hypot(px[i] - fx, py[i] - fy) + pr[i])
        if fr > rad:
            cx, cy, rad = fx, fy, fr
    return cx, cy, rad


@njit(cache=True)
def round_of(px, py, max_rms_m, min_points):
    """The circle (cx, cy, radius) of one track's returns (px, py) when they lie on one — a pole
    or a tree seen from one side: at least ``min_points`` returns, their RMS distance to the
    fitted circle (:func:`circle_fit`) at most ``max_rms_m``, and the circle's radius at most the
    returns' spread (they cover at least a sixth of its turn; points on a flat face fit a huge
    circle and are refused) — NaN otherwise. The circle then stands for the whole obstacle, its
    unseen side included."""
    m = px.shape[0]
    if m < min_points:
        return math.nan, math.nan, math.nan
    fx, fy, fr = circle_fit(px, py)
    if math.isnan(fr):
        return math.nan, math.nan, math.nan
    spread = 0.0
    ss = 0.0
    for i in range(m):
        e = math.hypot(px[i] - fx, py[i] - fy) - fr
        ss += e * e
        for j in range(i + 1, m):
            spread = max(spread, math.hypot(px[i] - px[j], py[i] - py[j]))
    if math.sqrt(ss / m) > max_rms_m or fr > spread:
        return math.nan, math.nan, math.nan
    return fx, fy, fr


@njit(cache=True)
def _same_points(pts, start, m, memo_pts, memo_start, memo_len):
    """Whether pts[start : start + m] equals the memo's segment (same values, same order)."""
    if memo_len != m:
        return False
    for j in range(m):
        for c in range(4):
            if pts[start + j, c] != memo_pts[memo_start + j, c]:
                return False
    return True


@njit(cache=True)
def disc_rows(x, y, r, tix, surf, n, track_ix, fit_max_per_spread, max_rms_m, min_points, memo_start, memo_len, memo_pts,
              memo_out):
    """Planning blobs (:func:`blob_of`, over the surface points: kinds ``CHORD`` and ``RETURN``)
    and round circles (:func:`round_of`, over the returns) of the tracks ``track_ix``: (T, 3)
    each, NaN radius where there is none.

    Memoised per track index: ``memo_start``, ``memo_len`` (−1: none) locate in ``memo_pts``
    (rows x, y, radius, kind) the surface points of the last answer, ``memo_out`` (tracks, 6)
    holds it (blob, circle); a track whose surface points are the same values in the same order
    gets that answer again without a new fit (the same answer: the fits are deterministic).
    ``memo_out`` is updated in place; returns (blobs, circles, the new start, length and points
    of the memo) — tracks not asked for leave the memo."""
    n_t = track_ix.shape[0]
    blobs = np.full((n_t, 3), np.nan)
    rounds = np.full((n_t, 3), np.nan)
    pts = np.empty((n, 4))
    new_start = np.zeros(memo_start.shape[0], dtype=np.int64)
    new_len = np.full(memo_len.shape[0], -1, dtype=np.int64)
    w = 0
    for q in range(n_t):
        ti = track_ix[q]
        start = w
        n_ret = 0
        for i in range(n):
            if tix[i] == ti and (surf[i] == CHORD or surf[i] == RETURN):
                pts[w, 0], pts[w, 1], pts[w, 2], pts[w, 3] = x[i], y[i], r[i], surf[i]
                if surf[i] == RETURN:
                    n_ret += 1
                w += 1
        m = w - start
        if not _same_points(pts, start, m, memo_pts, memo_start[ti], memo_len[ti]):
            px, py, pr = np.empty(m), np.empty(m), np.empty(m)
            rx, ry = np.empty(n_ret), np.empty(n_ret)
            k = 0
            for j in range(m):
                px[j], py[j], pr[j] = pts[start + j, 0], pts[start + j, 1], pts[start + j, 2]
                if pts[start + j, 3] == RETURN:
                    rx[k], ry[k] = px[j], py[j]
                    k += 1
            memo_out[ti, 0], memo_out[ti, 1], memo_out[ti, 2] = blob_of(px, py, pr, fit_max_per_spread)
            memo_out[ti, 3], memo_out[ti, 4], memo_out[ti, 5] = round_of(rx, ry, max_rms_m, min_points)
        for c in range(3):
            blobs[q, c] = memo_out[ti, c]
            rounds[q, c] = memo_out[ti, 3 + c]
        new_start[ti], new_len[ti] = start, m
    return blobs, rounds, new_start, new_len, pts[:w]
