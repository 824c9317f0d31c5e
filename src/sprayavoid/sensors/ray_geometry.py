"""Compiled (numba) ray geometry of the radar S0: its rays rotated into the world, and the
culling of the obstacles out of its view.

:func:`~sprayavoid.sensors.kernels.radar_kernel` rotates only the rays it reads
(:func:`rotate_rays`, :func:`rotate_boundary`) and casts them only against the obstacles
:func:`in_view` keeps, with the bounded fast arctangent :func:`view_atan2` comparing azimuths.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def body_to_world(R, v):
    """R @ v for a (3,) vector, as a (1, 3) array."""
    out = np.empty((1, 3))
    for r in range(3):
        out[0, r] = R[r, 0] * v[0] + R[r, 1] * v[1] + R[r, 2] * v[2]
    return out


#: |error| bound of :func:`view_atan2`, rad (Abramowitz & Stegun 4.4.49 gives 1e-5 on [0, 1]; the
#: octant's reflections add rounding: 1.15e-5 measured over 10⁶ random directions)
VIEW_ATAN2_ERROR_RAD = 2e-5


@njit(cache=True, inline="always")
def view_atan2(y, x):
    """atan2(y, x) within ``VIEW_ATAN2_ERROR_RAD``, rad, for the radar's culling tests only (five
    times cheaper than libm's; both culls are conservative by margins ≥ 50 × the error, so a scan's
    hits do not depend on it): the minimax polynomial of Abramowitz & Stegun 4.4.49 on the octant."""
    ax = abs(x)
    ay = abs(y)
    if ax == 0.0 and ay == 0.0:
        return 0.0
    swap = ay > ax
    z = ax / ay if swap else ay / ax
    z2 = z * z
    a = z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * (-0.0851330 + z2 * 0.0208351))))
    if swap:
        a = 0.5 * math.pi - a
    if x < 0.0:
        a = math.pi - a
    return -a if y < 0.0 else a


@njit(cache=True, error_model="numpy")
def rotate_rays(R, dirs_b, dirs_w, i0, i1, step=1):
    """dirs_w[i] = R @ dirs_b[i] for i in range(i0, i1, step) (the rays are rotated only where they
    are needed: a scan's rays that no obstacle can reach are never cast)."""
    for i in range(i0, i1, step):
        bx = dirs_b[i, 0]
        by = dirs_b[i, 1]
        bz = dirs_b[i, 2]
        for r in range(3):
            dirs_w[i, r] = R[r, 0] * bx + R[r, 1] * by + R[r, 2] * bz


@njit(cache=True, error_model="numpy")
def rotate_boundary(R, dirs_b, dirs_w, n_el):
    """Rotate the rays :func:`in_view` and the column spans of :func:`cast_by_columns` read: the
    first and last azimuth columns, the bottom and top rows of every column and the middle ray."""
    n_rays = dirs_b.shape[0]
    n_az = n_rays // n_el
    rotate_rays(R, dirs_b, dirs_w, 0, n_el)
    rotate_rays(R, dirs_b, dirs_w, (n_az - 1) * n_el, n_rays)
    rotate_rays(R, dirs_b, dirs_w, 0, n_rays, n_el)
    rotate_rays(R, dirs_b, dirs_w, n_el - 1, n_rays, n_el)
    mid = (n_az // 2) * n_el + n_el // 2
    rotate_rays(R, dirs_b, dirs_w, mid, mid + 1)


#: the horizontal wedge of the radar's rays is widened by this much on each side, rad
VIEW_MARGIN_RAD = math.radians(3.0)
#: no wedge test when the body's z axis is tilted further than this from vertical (cos), —
VIEW_MAX_TILT_COS = math.cos(math.radians(40.0))


@njit(cache=True, error_model="numpy")
def in_view(origin, dirs_w, n_el, max_range, cos_tilt, obs):
    """Indices (ascending) of the obstacles a scan's rays can reach: those whose bounding circle
    comes within ``max_range`` of the radar and overlaps the horizontal wedge of the rays.

    The wedge is measured on the ray grid's boundary (first and last azimuth columns, bottom
    and top rows; ``dirs_w`` (K, 3) world directions, azimuth-major with ``n_el`` rays per
    column) around the horizontal projection of the middle ray, widened by ``VIEW_MARGIN_RAD``:
    for a vehicle tilted less than 40° the horizontal azimuth grows monotonically across the
    grid, so its extremes lie on the boundary. Tilted more (``cos_tilt`` = R[2, 2] below
    ``VIEW_MAX_TILT_COS``), or with a ray nearly vertical, only the range test is applied.
    An obstacle whose circle contains the radar is always kept.
    """
    n_rays = dirs_w.shape[0]
    n_az = n_rays // n_el
    ox = origin[0, 0]
    oy = origin[0, 1]
    mid = (n_az // 2) * n_el + n_el // 2
    bx = dirs_w[mid, 0]
    by = dirs_w[mid, 1]
    bn = math.sqrt(bx * bx + by * by)
    wedge = cos_tilt >= VIEW_MAX_TILT_COS and bn > 0.2
    lo = np.inf
    hi = -np.inf
    if wedge:
        bx /= bn
        by /= bn
        for c in range(n_az):
            edge = c == 0 or c == n_az - 1
            for e in range(0, n_el, 1 if edge else max(1, n_el - 1)):  # the grid's boundary only
                i = c * n_el + e
                rx = dirs_w[i, 0]
                ry = dirs_w[i, 1]
                if rx * rx + ry * ry < 0.04:
                    wedge = False
                a = view_atan2(bx * ry - by * rx, bx * rx + by * ry)
                lo = min(lo, a)
                hi = max(hi, a)
        lo -= VIEW_MARGIN_RAD
        hi += VIEW_MARGIN_RAD
        wedge = wedge and hi - lo < math.pi
    keep = np.empty(obs.shape[0], dtype=np.int64)
    m = 0
    for k in range(obs.shape[0]):
        dx = obs[k, 1] - ox
        dy = obs[k, 2] - oy
        r = obs[k, 3]
        dc = math.sqrt(dx * dx + dy * dy)
        if dc - r > max_range:
            continue
        if wedge and dc > r:
            half = math.asin(r / dc)
            a = view_atan2(bx * dy - by * dx, bx * dx + by * dy)
            if a + half < lo or a - half > hi:
                continue
        keep[m] = k
        m += 1
    return keep[:m]
