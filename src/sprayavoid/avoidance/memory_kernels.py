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
#: the depth prior (:func:`_shadow_prior`: a guess of the unseen footprint, read by the shield
#: only — the machine's extents and the planning blobs stay with what was seen)
SHADOW, CHORD, RETURN, PRIOR = 0, 1, 2, 3
#: ``spare_ti`` of :func:`shield_rows` that leaves out the depth prior of every track
SPARE_ALL = -2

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
        if n < cap:
            best = n
            n += 1
        else:
            best = 0
            for i in range(1, n):
                if t[i] < t[best]:
                    best = i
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
def shield_rows(x, y, r, tix, surf, n, threat, px, py, reach_m, clearance_m, spare_ti):
    """Rows (K, 3) x, y, radius + clearance of the threat tracks' points within ``reach_m``
    (plus their radius) of (px, py), and their track indices (K,) — but the depth-prior points
    (``PRIOR``) of track ``spare_ti`` (−1: none; ``SPARE_ALL``: of every track), the obstacle the
    machine is passing by what it saw."""
    keep = np.zeros(n, dtype=np.bool_)
    k = 0
    for i in range(n):
        if threat[tix[i]] and not (surf[i] == PRIOR and (tix[i] == spare_ti or spare_ti == SPARE_ALL)):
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
def blob_rows(x, y, r, tix, surf, n, track_ix, fit_max_per_spread):
    """One disc (cx, cy, radius) per track of ``track_ix`` (NaN radius: fewer than 2 surface
    points) over its surface points: centred on their centroid and reaching the farthest of them
    (plus its radius) — or the circle fitted to them (:func:`circle_fit`) when that is at most
    ``fit_max_per_spread`` × twice the centroid disc's radius (the points lie on an arc) and
    larger than the centroid disc. Returns (T, 3)."""
    out = np.full((track_ix.shape[0], 3), np.nan)
    for q in range(track_ix.shape[0]):
        ti = track_ix[q]
        m = 0
        for i in range(n):
            if tix[i] == ti and (surf[i] == CHORD or surf[i] == RETURN):
                m += 1
        if m < 2:
            continue
        px, py, pr = np.empty(m), np.empty(m), np.empty(m)
        k = 0
        for i in range(n):
            if tix[i] == ti and (surf[i] == CHORD or surf[i] == RETURN):
                px[k], py[k], pr[k] = x[i], y[i], r[i]
                k += 1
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
        out[q, 0], out[q, 1], out[q, 2] = cx, cy, rad
    return out


#: a carved shadow point must lie this much nearer than the target's nearest return, m
CARVE_MARGIN_M = 0.1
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
    for j in range(new_x.shape[0]):
        qx, qy = new_x[j], new_y[j]
        best = -1
        best_d = math.inf
        for i in range(n0):
            if tix[i] == ti:
                dx, dy = x[i] - qx, y[i] - qy
                d = dx * dx + dy * dy
                if d < (m2 if surf[i] == PRIOR else s2) and d < best_d:
                    best, best_d = i, d
        if best >= 0:
            if t[best] > -math.inf:  # a point seen through (carved) stays carved
                t[best] = t_s
            continue
        if n < cap:
            best = n
            n += 1
        else:
            best = 0
            for i in range(1, n):
                if t[i] < t[best]:
                    best = i
        x[best], y[best], r[best], t[best], tix[best], surf[best] = qx, qy, radius, t_s, ti, kind
        changed = 1
    return n, changed


@njit(cache=True)
def round_rows(x, y, r, tix, surf, n, track_ix, max_rms_m, min_points):
    """The circle (cx, cy, radius) of each track of ``track_ix`` whose returns (kind ``RETURN``)
    lie on one — a pole or a tree seen from one side: at least ``min_points`` returns, their RMS
    distance to the fitted circle (:func:`circle_fit`) at most ``max_rms_m``, and the circle's
    radius at most the returns' spread (they cover at least a sixth of its turn; points on a flat
    face fit a huge circle and are refused) — NaN otherwise. The circle then stands for the whole
    obstacle, its unseen side included. Returns (T, 3)."""
    out = np.full((track_ix.shape[0], 3), np.nan)
    for q in range(track_ix.shape[0]):
        ti = track_ix[q]
        m = 0
        for i in range(n):
            if tix[i] == ti and surf[i] == RETURN:
                m += 1
        if m < min_points:
            continue
        px, py = np.empty(m), np.empty(m)
        k = 0
        for i in range(n):
            if tix[i] == ti and surf[i] == RETURN:
                px[k], py[k] = x[i], y[i]
                k += 1
        fx, fy, fr = circle_fit(px, py)
        if math.isnan(fr):
            continue
        spread = 0.0
        ss = 0.0
        for i in range(m):
            e = math.hypot(px[i] - fx, py[i] - fy) - fr
            ss += e * e
            for j in range(i + 1, m):
                spread = max(spread, math.hypot(px[i] - px[j], py[i] - py[j]))
        if math.sqrt(ss / m) > max_rms_m or fr > spread:
            continue
        out[q, 0], out[q, 1], out[q, 2] = fx, fy, fr
    return out
