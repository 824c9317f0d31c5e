"""The compiled collision and clearance tests of the vehicle body (numba, ``cache=True``).

The kernels behind :mod:`sprayavoid.vehicle.body`: the arms-only test (:func:`arm_tip_points`,
:func:`first_contact`), the whole body's first contact along a dense log
(:func:`first_body_contact`), and the per-sample contact masks and smallest clearance the
metrics use (:func:`body_contact_kernel`, :func:`body_clearance_kernel`). Bodies are the
``points`` and ``prims`` arrays of a :class:`~sprayavoid.vehicle.body.BodyModel`; packed
obstacles are the layout of :mod:`sprayavoid.world.kernels` (``obs``, ``edges``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..world.kernels import distances_kernel, prism_distance, slab_gap


@njit(cache=True)
def arm_tip_points(rows, tips):
    """World positions (N·M, 3) of M body points (x, y in the rotor plane) for dense-log rows
    (t, x, y, z, vx, vy, vz, qw..qz, ...)."""
    n = rows.shape[0]
    out = np.empty((n * tips.shape[0], 3))
    for i in range(n):
        w, x, y, z = rows[i, 7], rows[i, 8], rows[i, 9], rows[i, 10]
        b1x, b1y, b1z = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)
        b2x, b2y, b2z = 2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)
        for j in range(tips.shape[0]):
            k = i * tips.shape[0] + j
            out[k, 0] = rows[i, 1] + tips[j, 0] * b1x + tips[j, 1] * b2x
            out[k, 1] = rows[i, 2] + tips[j, 0] * b1y + tips[j, 1] * b2y
            out[k, 2] = rows[i, 3] + tips[j, 0] * b1z + tips[j, 1] * b2z
    return out


@njit(cache=True)
def first_contact(rows, tips, obs, edges):
    """Index of the first row whose body points ``tips`` (e.g. :func:`arm_points`) touch or
    enter an obstacle, or −1.

    Rows whose centre is farther than the farthest body point from every obstacle cannot touch
    and are skipped before the body points are tested.
    """
    n = rows.shape[0]
    if n == 0 or obs.shape[0] == 0:
        return -1
    reach = 0.0
    for j in range(tips.shape[0]):
        r = np.sqrt(tips[j, 0] ** 2 + tips[j, 1] ** 2)
        if r > reach:
            reach = r
    centres = np.empty((n, 3))
    for i in range(n):
        centres[i, 0] = rows[i, 1]
        centres[i, 1] = rows[i, 2]
        centres[i, 2] = rows[i, 3]
    dc = distances_kernel(centres, obs, edges)
    m = tips.shape[0]
    for i in range(n):
        near = False
        for k in range(obs.shape[0]):
            if dc[i, k] <= reach:
                near = True
                break
        if not near:
            continue
        d = distances_kernel(arm_tip_points(rows[i : i + 1], tips), obs, edges)
        for j in range(m):
            for k in range(obs.shape[0]):
                if d[j, k] <= 0.0:
                    return i
    return -1


# --- compiled body tests -------------------------------------------------------------------
@njit(cache=True)
def _rot_quat(w, x, y, z, R):
    """Body→world rotation of a unit quaternion into R (3, 3)."""
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def _rot_euler(roll, pitch, yaw, R):
    """Body→world rotation R = Rz(yaw) Ry(pitch) Rx(roll) into R (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr


@njit(cache=True, inline="always")
def _to_world(R, px, py, pz, bx, by, bz):
    """A body-frame point (bx, by, bz) in the world for the drone centre (px, py, pz) and the
    rotation R (body → world), m."""
    return (
        px + R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz,
        py + R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz,
        pz + R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz,
    )


@njit(cache=True)
def _lower_bound(x, y, z, obs, k):
    """A lower bound of the 3-D distance of (x, y, z) to obstacle k (exact for a circle), m."""
    dx = x - obs[k, 1]
    dy = y - obs[k, 2]
    dh = math.sqrt(dx * dx + dy * dy) - obs[k, 3]
    if dh < 0.0:
        dh = 0.0
    dz = slab_gap(z, obs[k, 4])
    return math.sqrt(dh * dh + dz * dz)


@njit(cache=True)
def _contains(x, y, z, obs, edges, k):
    """Whether (x, y, z) lies in obstacle k's closed prism (footprint × [0, height])."""
    if z < 0.0 or z > obs[k, 4]:
        return False
    dx = x - obs[k, 1]
    dy = y - obs[k, 2]
    if dx * dx + dy * dy > obs[k, 3] * obs[k, 3]:
        return False
    if obs[k, 0] == 0.0:
        return True
    e0 = int(obs[k, 5])
    inside = True
    for e in range(e0, e0 + int(obs[k, 6])):
        if edges[e, 0] * x + edges[e, 1] * y > edges[e, 2]:
            inside = False
            break
    return inside


@njit(cache=True)
def _touching_parts(px, py, pz, R, points, prims, obs, edges, k):
    """Bit mask (1 << part code) of the parts with a sample point in obstacle k, for the body at
    (px, py, pz) with rotation R."""
    mask = 0
    for q in range(prims.shape[0]):
        part = int(prims[q, 6])
        bit = 1 << part
        if mask & bit:
            continue
        bx, by, bz = prims[q, 0], prims[q, 1], prims[q, 2]
        cx, cy, cz = _to_world(R, px, py, pz, bx, by, bz)
        r = prims[q, 3]
        if _lower_bound(cx, cy, cz, obs, k) > r or prism_distance(cx, cy, cz, obs, edges, k) > r:
            continue  # the primitive's bounding sphere is clear of the obstacle
        j0 = int(prims[q, 4])
        for j in range(j0, j0 + int(prims[q, 5])):
            ux, uy, uz = points[j, 0], points[j, 1], points[j, 2]
            x, y, z = _to_world(R, px, py, pz, ux, uy, uz)
            if _contains(x, y, z, obs, edges, k):
                mask |= bit
                break
    return mask


@njit(cache=True)
def first_body_contact(rows, points, prims, reach, obs, edges):
    """``(row, part, obstacle)`` of the first dense-log row (t, x, y, z, vx, vy, vz, qw, qx, qy,
    qz, ...) at which a body part touches an obstacle, or ``(-1, -1, -1)``.

    When several parts touch in that row, the first in part order is reported (then the lowest
    obstacle index). Rows whose centre is farther than ``reach`` from every obstacle are skipped
    before any body point is transformed.
    """
    R = np.empty((3, 3))
    for i in range(rows.shape[0]):
        px, py, pz = rows[i, 1], rows[i, 2], rows[i, 3]
        near = False
        for k in range(obs.shape[0]):
            if _lower_bound(px, py, pz, obs, k) <= reach:
                near = True
                break
        if not near:
            continue
        _rot_quat(rows[i, 7], rows[i, 8], rows[i, 9], rows[i, 10], R)
        best_part = -1
        best_k = -1
        for k in range(obs.shape[0]):
            if _lower_bound(px, py, pz, obs, k) > reach:
                continue
            mask = _touching_parts(px, py, pz, R, points, prims, obs, edges, k)
            if mask == 0:
                continue
            p = 0
            while not (mask >> p) & 1:
                p += 1
            if best_part < 0 or p < best_part:
                best_part = p
                best_k = k
        if best_k >= 0:
            return i, best_part, best_k
    return -1, -1, -1


@njit(cache=True)
def body_contact_kernel(pos, euler, points, prims, reach, obs, edges):
    """(N, n_obstacles) int64 bit masks (1 << part code) of the parts touching each obstacle at
    each sample ``pos`` (N, 3), ``euler`` (N, 3) roll, pitch, yaw (R = Rz Ry Rx)."""
    n, m = pos.shape[0], obs.shape[0]
    out = np.zeros((n, m), dtype=np.int64)
    R = np.empty((3, 3))
    for i in range(n):
        px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
        rotated = False
        for k in range(m):
            if _lower_bound(px, py, pz, obs, k) > reach:
                continue
            if not rotated:
                _rot_euler(euler[i, 0], euler[i, 1], euler[i, 2], R)
                rotated = True
            out[i, k] = _touching_parts(px, py, pz, R, points, prims, obs, edges, k)
    return out


#: edge of the cells the body's sample points are grouped into for the clearance search, m
CHUNK_CELL_M = 0.05


@njit(cache=True)
def body_chunks(points, prims, cell_m):
    """The body's sample points grouped, within each primitive, into the cells of a ``cell_m``
    grid: (the points reordered so that each chunk's are contiguous (P, 3), chunks (C, 6): centre
    x, y, z (body frame, m), radius (largest distance of its points from the centre, m), first
    row, count; per primitive its first chunk and chunk count (Q, 2))."""
    n_pts, n_prims = points.shape[0], prims.shape[0]
    out = np.empty((n_pts, 3))
    chunks = np.empty((n_pts, 6))
    spans = np.zeros((n_prims, 2), dtype=np.int64)
    c = 0
    for q in range(n_prims):
        j0, cnt = int(prims[q, 4]), int(prims[q, 5])
        spans[q, 0] = c
        if cnt == 0:
            continue
        keys = np.empty(cnt, dtype=np.int64)
        for j in range(cnt):
            ix = int(math.floor(points[j0 + j, 0] / cell_m)) + 1_000
            iy = int(math.floor(points[j0 + j, 1] / cell_m)) + 1_000
            iz = int(math.floor(points[j0 + j, 2] / cell_m)) + 1_000
            keys[j] = (ix * 2_048 + iy) * 2_048 + iz
        order = np.argsort(keys, kind="mergesort")
        a = 0
        while a < cnt:
            b = a
            while b < cnt and keys[order[b]] == keys[order[a]]:
                b += 1
            mx = my = mz = 0.0
            for t in range(a, b):
                src = j0 + order[t]
                out[j0 + t, 0], out[j0 + t, 1], out[j0 + t, 2] = points[src, 0], points[src, 1], points[src, 2]
                mx += points[src, 0]
                my += points[src, 1]
                mz += points[src, 2]
            mx, my, mz = mx / (b - a), my / (b - a), mz / (b - a)
            r = 0.0
            for t in range(a, b):
                d = math.sqrt((out[j0 + t, 0] - mx) ** 2 + (out[j0 + t, 1] - my) ** 2 + (out[j0 + t, 2] - mz) ** 2)
                if d > r:
                    r = d
            chunks[c, 0], chunks[c, 1], chunks[c, 2] = mx, my, mz
            chunks[c, 3] = r * (1.0 + 1e-12) + 1e-12  # a true bound despite rounding
            chunks[c, 4], chunks[c, 5] = j0 + a, b - a
            c += 1
            a = b
        spans[q, 1] = c - spans[q, 0]
    return out, chunks[:c], spans


@njit(cache=True)
def body_clearance_kernel(pos, euler, points, prims, reach, obs, edges):
    """``(distance m, sample, obstacle, part code)`` of the smallest 3-D distance from any body
    sample point to any obstacle over the samples ``pos`` (N, 3), ``euler`` (N, 3); 0 in contact;
    ``(inf, -1, -1, -1)`` without samples or obstacles.

    Samples are visited in increasing order of a lower bound (centre bound minus the body's
    reach) and the search stops when that bound reaches the best distance found; within a
    sample, primitives, chunks of points (:func:`body_chunks`) and points whose cheap bounds
    cannot beat it are skipped. Every skip is exact (a distance is 1-Lipschitz in the point), so
    the answer is the smallest distance over all sample points.
    """
    n, m = pos.shape[0], obs.shape[0]
    best = np.inf
    bi, bk, bp = -1, -1, -1
    if n == 0 or m == 0:
        return best, bi, bk, bp
    pts, chunks, spans = body_chunks(points, prims, CHUNK_CELL_M)
    lb = np.empty(n)
    for i in range(n):
        v = np.inf
        for k in range(m):
            d = _lower_bound(pos[i, 0], pos[i, 1], pos[i, 2], obs, k)
            if d < v:
                v = d
        lb[i] = v - reach
    # only the samples whose bound is below an upper bound of the answer can matter (the search
    # stops there at the latest): sort those alone. The bound: at the sample with the lowest
    # bound, each chunk's points lie within its radius of its centre
    i0 = np.argmin(lb)
    R = np.empty((3, 3))
    _rot_euler(euler[i0, 0], euler[i0, 1], euler[i0, 2], R)
    upper = np.inf
    for c in range(chunks.shape[0]):
        x, y, z = _to_world(R, pos[i0, 0], pos[i0, 1], pos[i0, 2], chunks[c, 0], chunks[c, 1], chunks[c, 2])
        for k in range(m):
            d = prism_distance(x, y, z, obs, edges, k) + chunks[c, 3]
            if d < upper:
                upper = d
    cand = np.flatnonzero(lb <= upper)
    order = cand[np.argsort(lb[cand], kind="mergesort")]
    for i in order:
        if lb[i] >= best:
            break
        px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
        rotated = False
        for k in range(m):
            if _lower_bound(px, py, pz, obs, k) - reach >= best:
                continue
            if prism_distance(px, py, pz, obs, edges, k) - reach >= best:
                continue
            if not rotated:
                _rot_euler(euler[i, 0], euler[i, 1], euler[i, 2], R)
                rotated = True
            for q in range(prims.shape[0]):
                cx, cy, cz = _to_world(R, px, py, pz, prims[q, 0], prims[q, 1], prims[q, 2])
                r = prims[q, 3]
                if _lower_bound(cx, cy, cz, obs, k) - r >= best:
                    continue
                if prism_distance(cx, cy, cz, obs, edges, k) - r >= best:
                    continue
                for c in range(spans[q, 0], spans[q, 0] + spans[q, 1]):
                    hx, hy, hz = _to_world(R, px, py, pz, chunks[c, 0], chunks[c, 1], chunks[c, 2])
                    rc = chunks[c, 3]
                    if _lower_bound(hx, hy, hz, obs, k) - rc >= best:
                        continue
                    if prism_distance(hx, hy, hz, obs, edges, k) - rc >= best:
                        continue
                    j0 = int(chunks[c, 4])
                    for j in range(j0, j0 + int(chunks[c, 5])):
                        x, y, z = _to_world(R, px, py, pz, pts[j, 0], pts[j, 1], pts[j, 2])
                        if _lower_bound(x, y, z, obs, k) >= best:
                            continue
                        d = prism_distance(x, y, z, obs, edges, k)
                        if d < best:
                            best = d
                            bi, bk, bp = i, k, int(prims[q, 6])
                            if best == 0.0:
                                return best, bi, bk, bp
    return best, bi, bk, bp
