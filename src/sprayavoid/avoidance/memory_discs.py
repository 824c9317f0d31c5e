"""Compiled (numba) disc fits of the obstacle memory's tracks: the planning blob over a track's
surface points and the circle through its radar returns (:mod:`sprayavoid.avoidance.memory_views`),
memoised per track while its surface points stay the same.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .memory_kernels import CHORD, RETURN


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
