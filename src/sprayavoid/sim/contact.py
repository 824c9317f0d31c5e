"""Collision test of the arm tips against the obstacles, compiled (SPEC §9: a collision is any
arm tip — l_DA from the centre, in the rotor plane — inside an obstacle)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..world.kernels import distances_kernel


@njit(cache=True)
def arm_tip_points(rows, tips):
    """World positions (N·4, 3) of the arm tips for dense-log rows (t, x, y, z, vx, vy, vz, qw..qz, ...)."""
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
    """Index of the first row whose arm tips touch or enter an obstacle, or −1."""
    if rows.shape[0] == 0 or obs.shape[0] == 0:
        return -1
    d = distances_kernel(arm_tip_points(rows, tips), obs, edges)
    m = tips.shape[0]
    for i in range(rows.shape[0]):
        for j in range(m):
            for k in range(obs.shape[0]):
                if d[i * m + j, k] <= 0.0:
                    return i
    return -1
