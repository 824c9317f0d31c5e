"""Compiled (numba) kernels of the radar S0 and the lasers S1–S4 over a packed world.

Both take the world's packed arrays (:attr:`World.packed <sprayavoid.world.world.World.packed>`)
and do the whole scan in one call: rotate the body-frame rays by R_wb, cast them with
:func:`~sprayavoid.world.kernels.cast_rays_kernel`, and reduce the returns.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..world.kernels import cast_rays_kernel


@njit(cache=True, error_model="numpy")
def _body_to_world(R, v):
    """R @ v for a (3,) vector, as a (1, 3) array."""
    out = np.empty((1, 3))
    for r in range(3):
        out[0, r] = R[r, 0] * v[0] + R[r, 1] * v[1] + R[r, 2] * v[2]
    return out


@njit(cache=True, error_model="numpy")
def radar_kernel(dirs_b, az_b, R, position, mount, cos_psi, sin_psi, max_range, obs, edges, n_el=1, el_step=0.0):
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
    origin = _body_to_world(R, mount)
    for c in range(3):
        origin[0, c] += position[c]
    dirs_w = np.empty((n_rays, 3))
    for i in range(n_rays):
        bx = dirs_b[i, 0]
        by = dirs_b[i, 1]
        bz = dirs_b[i, 2]
        for r in range(3):
            dirs_w[i, r] = R[r, 0] * bx + R[r, 1] * by + R[r, 2] * bz
    dist = np.empty(n_rays)
    hit = np.empty(n_rays, dtype=np.int64)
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
        elif hit[i + 1] != k and i - n_el >= 0 and i + n_el < n_rays and hit[i - n_el] == k and hit[i + n_el] == k:
            # the highest return of an interior column (both neighbours at this elevation hit the
            # same obstacle): the ray above passed over the obstacle, not beside it, so its height
            # there bounds the top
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
def laser_kernel(pos_b, dirs_b, R, position, max_range, obs, edges):
    """Readings (L,) of L single-point lasers at body points ``pos_b`` (L, 3) facing unit body
    directions ``dirs_b`` (L, 3): the first hit distance, or exactly ``max_range`` without a
    return within range, m."""
    n = pos_b.shape[0]
    origins = np.empty((n, 3))
    dirs_w = np.empty((n, 3))
    for i in range(n):
        for r in range(3):
            origins[i, r] = position[r] + R[r, 0] * pos_b[i, 0] + R[r, 1] * pos_b[i, 1] + R[r, 2] * pos_b[i, 2]
            dirs_w[i, r] = R[r, 0] * dirs_b[i, 0] + R[r, 1] * dirs_b[i, 1] + R[r, 2] * dirs_b[i, 2]
    dist = np.empty(n)
    hit = np.empty(n, dtype=np.int64)
    cast_rays_kernel(origins, dirs_w, max_range, obs, edges, dist, hit)
    for i in range(n):
        if hit[i] < 0 or dist[i] > max_range:
            dist[i] = max_range
    return dist
