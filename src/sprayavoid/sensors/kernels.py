"""Compiled (numba) kernels of the radar S0 and the lasers S1–S4 over a packed world.

Both take the world's packed arrays (:attr:`World.packed <sprayavoid.world.world.World.packed>`)
and do the whole scan in one call: rotate the body-frame rays by R_wb, cast them with
:func:`~sprayavoid.world.kernels.cast_rays_kernel`, and reduce the returns.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..world.kernels import cast_rays_kernel
from .ray_geometry import VIEW_MAX_TILT_COS, body_to_world, in_view, rotate_boundary, rotate_rays, view_atan2

#: an obstacle's angular extent, seen from the radar, is widened by this much on each side before a
#: column of rays is left out for it (50 × the error of :func:`view_atan2`, whose angles it compares:
#: any miss it decides is a clear miss), rad
CULL_MARGIN_RAD = 1e-3
#: no column culling where the horizontal trace of a column's rays comes closer than this to the
#: vertical (a nearly vertical ray has no meaningful azimuth), — (unit: the trace at cos(elevation) = 1)
CULL_MIN_TRACE = 0.2


@njit(cache=True, error_model="numpy")
def _column_span(dirs_b, dirs_w, i0, i1, bx, by):
    """Azimuths (lo, hi) relative to the boresight (bx, by) of the horizontal directions of the rays
    of one column, from its end rays ``i0`` and ``i1``, and whether they bound the column.

    The rays of a column share a body azimuth; their world directions are cos e · h + sin e · z
    (h, z: the column's body-horizontal direction and the body z axis in the world), so their
    horizontal traces, scaled by 1 / cos e, lie on the segment between the end rays' — and the
    azimuth along a segment that stays clear of the origin is monotonic: the end rays bound it."""
    c0 = math.sqrt(dirs_b[i0, 0] * dirs_b[i0, 0] + dirs_b[i0, 1] * dirs_b[i0, 1])
    c1 = math.sqrt(dirs_b[i1, 0] * dirs_b[i1, 0] + dirs_b[i1, 1] * dirs_b[i1, 1])
    if c0 < 1e-6 or c1 < 1e-6:
        return 0.0, 0.0, False
    x0, y0 = dirs_w[i0, 0] / c0, dirs_w[i0, 1] / c0
    x1, y1 = dirs_w[i1, 0] / c1, dirs_w[i1, 1] / c1
    # distance from the origin to the segment (x0, y0)–(x1, y1)
    ex, ey = x1 - x0, y1 - y0
    ee = ex * ex + ey * ey
    u = 0.0 if ee == 0.0 else min(1.0, max(0.0, -(x0 * ex + y0 * ey) / ee))
    qx, qy = x0 + u * ex, y0 + u * ey
    if qx * qx + qy * qy < CULL_MIN_TRACE * CULL_MIN_TRACE:
        return 0.0, 0.0, False
    a0 = view_atan2(bx * y0 - by * x0, bx * x0 + by * y0)
    a1 = view_atan2(bx * y1 - by * x1, bx * x1 + by * y1)
    return min(a0, a1), max(a0, a1), True


@njit(cache=True, error_model="numpy")
def cast_by_columns(origin, dirs_b, dirs_w, n_el, max_range, cos_tilt, obs, sel, edges, dist, hit, R):
    """:func:`~sprayavoid.world.kernels.cast_rays_kernel` of the radar's rays (azimuth-major,
    ``n_el`` per column) against the obstacles ``sel`` (indices into ``obs``, ascending), each
    column against only those whose angular extent seen from the radar (bounding circle, widened by
    ``CULL_MARGIN_RAD``) overlaps the column's azimuths (:func:`_column_span`): the same hits, bit
    for bit — an obstacle left out for a column cannot be hit by its rays, and the others are
    tried in the same order. ``hit`` holds indices into ``obs``. Tilted more than 40° (``cos_tilt``
    = R[2, 2] below ``VIEW_MAX_TILT_COS``), with a nearly vertical ray, or for a column whose
    trace passes near the vertical, every obstacle of ``sel`` is tried.

    Only the boundary rays of ``dirs_w`` need be rotated on entry (:func:`rotate_boundary`): the
    rays of the columns that are cast are rotated here by R (3, 3), body → world; a run of columns
    no obstacle can reach gets misses without a cast (what the cast against nothing writes)."""
    n_rays = dirs_w.shape[0]
    n_az = n_rays // n_el
    m = sel.shape[0]
    sub = obs[sel]
    mid = (n_az // 2) * n_el + n_el // 2
    bx, by = dirs_w[mid, 0], dirs_w[mid, 1]
    bn = math.sqrt(bx * bx + by * by)
    if m == 0 or cos_tilt < VIEW_MAX_TILT_COS or bn < CULL_MIN_TRACE or n_az * n_el != n_rays:
        rotate_rays(R, dirs_b, dirs_w, 0, n_rays)
        cast_rays_kernel(origin, dirs_w, max_range, sub, edges, dist, hit)
        for i in range(n_rays):
            if hit[i] >= 0:
                hit[i] = sel[hit[i]]
        return
    bx /= bn
    by /= bn
    ox, oy = origin[0, 0], origin[0, 1]
    lo = np.empty(m)
    hi = np.empty(m)
    for j in range(m):
        dx, dy, r = sub[j, 1] - ox, sub[j, 2] - oy, sub[j, 3]
        dc = math.sqrt(dx * dx + dy * dy)
        if dc <= r + 1e-6:
            lo[j], hi[j] = -np.inf, np.inf  # the radar within (or at) its circle: every column
            continue
        a = view_atan2(bx * dy - by * dx, bx * dx + by * dy)
        half = math.asin(min(1.0, r / dc))
        lo[j], hi[j] = a - half - CULL_MARGIN_RAD, a + half + CULL_MARGIN_RAD
    mask = np.zeros(m, dtype=np.bool_)
    run_mask = np.zeros(m, dtype=np.bool_)
    run_start = 0
    for c in range(n_az + 1):
        if c < n_az:
            clo, chi, bounded = _column_span(dirs_b, dirs_w, c * n_el, c * n_el + n_el - 1, bx, by)
            for j in range(m):
                mask[j] = (not bounded) or (hi[j] >= clo and lo[j] <= chi)
            if c > 0:
                same = True
                for j in range(m):
                    if mask[j] != run_mask[j]:
                        same = False
                        break
                if same:
                    continue
        if c > 0:
            # cast the run of columns run_start .. c - 1 against its obstacles
            # (no obstacle for the run: the cast writes misses)
            a0, a1 = run_start * n_el, c * n_el
            idx = sel[run_mask]
            if idx.shape[0] == 0:
                for i in range(a0, a1):
                    dist[i] = np.inf
                    hit[i] = -1
            else:
                rotate_rays(R, dirs_b, dirs_w, a0, a1)
                cast_rays_kernel(origin, dirs_w[a0:a1], max_range, obs[idx], edges, dist[a0:a1], hit[a0:a1])
                for i in range(a0, a1):
                    if hit[i] >= 0:
                        hit[i] = idx[hit[i]]
        if c < n_az:
            run_start = c
            for j in range(m):
                run_mask[j] = mask[j]


@njit(cache=True, error_model="numpy")
def radar_kernel(
    dirs_b, az_b, R, position, mount, cos_psi, sin_psi, max_range, obs, edges, n_el=1, el_step=0.0, prefilter=True
):
    """One radar scan, reduced per obstacle.

    Parameters
    ----------
    dirs_b: (K, 3) unit ray directions in the body frame (FLU)
    az_b: (K,) azimuth of each ray in the body frame, atan2(y, x), rad
    R: (3, 3) body → world rotation
    position: (3,) drone centre, world, m
    mount: (3,) radar mount point in the body frame, m
    cos_psi, sin_psi: heading (yaw-only frame) used for the lateral offsets
    max_range: m
    obs, edges: packed world
    n_el: rays per azimuth column (the grid is azimuth-major); the last one is the top row
    el_step: elevation spacing of the rows, rad (for the top estimate)
    prefilter: cast the rays only against the obstacles :func:`in_view` keeps, each column of rays
        only against those it can reach (:func:`cast_by_columns`) — the same result, faster: most
        of a field's obstacles are out of range or outside the field of view, and each fills a few
        columns of it; the rays are rotated to the world only where they are read (a scan with
        nothing in view rotates the grid's boundary alone: 11 → ≈ 1 µs)

    Returns
    -------
    (m, 13) array, one row per obstacle seen, sorted by range: obstacle index, d0 (range of the
    nearest return, m), φ (its azimuth, rad), smallest |lateral offset| of all that obstacle's
    returns from the vehicle's centre line in the heading frame, m; then, in the heading frame
    relative to the drone centre (forward, lateral), m: the nearest return, the leftmost
    return, the rightmost return and the farthest-forward return (the obstacle's outline as
    seen); and the estimated top height above ground, m — an upper bound: the highest return
    plus one row spacing at its range (inf when the top row still hits: the top is not seen).
    """
    n_rays = dirs_b.shape[0]
    origin = body_to_world(R, mount)
    for c in range(3):
        origin[0, c] += position[c]
    dirs_w = np.empty((n_rays, 3))
    dist = np.empty(n_rays)
    hit = np.empty(n_rays, dtype=np.int64)
    if prefilter and n_el >= 1 and (n_rays // n_el) * n_el == n_rays:
        rotate_boundary(R, dirs_b, dirs_w, n_el)  # the rest only where a column is cast
        sel = in_view(origin, dirs_w, n_el, max_range, R[2, 2], obs)
        if sel.shape[0] == 0:
            return np.empty((0, 13))  # nothing in view: no return (what the full cast finds)
        cast_by_columns(origin, dirs_b, dirs_w, n_el, max_range, R[2, 2], obs, sel, edges, dist, hit, R)
    else:
        rotate_rays(R, dirs_b, dirs_w, 0, n_rays)
        cast_rays_kernel(origin, dirs_w, max_range, obs, edges, dist, hit)

    n = obs.shape[0]
    d0 = np.full(n, np.inf)
    phi = np.zeros(n)
    lat = np.full(n, np.inf)
    pts = np.zeros((n, 8))  # nearest, leftmost, rightmost, farthest-forward (f, l)
    top = np.full(n, -np.inf)
    top_lo = np.full(n, -np.inf)  # highest return of each obstacle, m
    ox = origin[0, 0] - position[0]
    oy = origin[0, 1] - position[1]
    tan_step = np.tan(el_step)
    for i in range(n_rays):
        k = hit[i]
        if k < 0:
            continue
        t = dist[i]
        hx = ox + t * dirs_w[i, 0]
        hy = oy + t * dirs_w[i, 1]
        f = cos_psi * hx + sin_psi * hy
        sl = -sin_psi * hx + cos_psi * hy
        first = d0[k] == np.inf
        if t < d0[k]:
            d0[k] = t
            phi[k] = az_b[i]
            pts[k, 0] = f
            pts[k, 1] = sl
        if first or sl > pts[k, 3]:
            pts[k, 2] = f
            pts[k, 3] = sl
        if first or sl < pts[k, 5]:
            pts[k, 4] = f
            pts[k, 5] = sl
        if first or f > pts[k, 6]:
            pts[k, 6] = f
            pts[k, 7] = sl
        la = abs(sl)
        if la < lat[k]:
            lat[k] = la
        zh = origin[0, 2] + t * dirs_w[i, 2]
        if zh > top_lo[k]:
            top_lo[k] = zh
        if n_el > 1 and i % n_el == n_el - 1:
            top[k] = np.inf  # the top row hits: the top is above the field of view
        elif (hit[i + 1] != k and (hit[i + 1] < 0 or dist[i + 1] > t) and i - n_el >= 0 and i + n_el < n_rays
              and hit[i - n_el] == k and hit[i + n_el] == k):
            # the highest return of an interior column (both neighbours at this elevation hit the
            # same obstacle): the ray above passed over the obstacle, not beside it, so its height
            # there bounds the top — unless something nearer stopped it first (an occluder says
            # nothing about the top behind it: measured, a pole in front of a 2.3 m tree made
            # the bound 1.0 m and the tree was flown over with 0.07 m to spare)
            zt = zh + t * tan_step
            if zt > top[k]:
                top[k] = zt

    m = 0
    for k in range(n):
        if d0[k] < np.inf:
            m += 1
    out = np.empty((m, 13))
    j = 0
    for k in range(n):
        if d0[k] < np.inf:
            # insertion by range (m is the number of obstacles seen: small)
            p = j
            while p > 0 and out[p - 1, 1] > d0[k]:
                out[p] = out[p - 1]
                p -= 1
            out[p, 0] = k
            out[p, 1] = d0[k]
            out[p, 2] = phi[k]
            out[p, 3] = lat[k]
            for c in range(8):
                out[p, 4 + c] = pts[k, c]
            # no interior column hit it: the top is unknown
            out[p, 12] = max(top[k], top_lo[k]) if top[k] > -np.inf else np.inf
            j += 1
    return out


@njit(cache=True, error_model="numpy")
def laser_kernel(pos_b, dirs_b, R, position, max_range, obs, edges, dist):
    """Readings of L single-point lasers at body points ``pos_b`` (L, 3) facing unit body
    directions ``dirs_b`` (L, 3), written into ``dist`` (L,): the first hit distance, or exactly
    ``max_range`` without a return within range, m. (Written into an array the caller keeps: a
    returned array costs numba ≈ 0.8 µs to box, a quarter of the call.)"""
    n = pos_b.shape[0]
    origins = np.empty((n, 3))
    dirs_w = np.empty((n, 3))
    for i in range(n):
        for r in range(3):
            origins[i, r] = position[r] + R[r, 0] * pos_b[i, 0] + R[r, 1] * pos_b[i, 1] + R[r, 2] * pos_b[i, 2]
            dirs_w[i, r] = R[r, 0] * dirs_b[i, 0] + R[r, 1] * dirs_b[i, 1] + R[r, 2] * dirs_b[i, 2]
    hit = np.empty(n, dtype=np.int64)
    cast_rays_kernel(origins, dirs_w, max_range, obs, edges, dist, hit)
    for i in range(n):
        if hit[i] < 0 or dist[i] > max_range:
            dist[i] = max_range
