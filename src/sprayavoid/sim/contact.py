"""Collision test of the arms against the obstacles, compiled, for stopping a run at contact.

SPEC §9 counts a collision when an arm tip (l_DA from the centre, in the rotor plane) enters an
obstacle; a thin pole can pass between the tips and through the hub, so the whole arm, from
the centre to the tip, is tested here (as :mod:`sprayavoid.metrics.safety` does exactly). The
arms are sampled every ``ARM_SAMPLE_M`` — thinner than any obstacle worth simulating.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..world.kernels import distances_kernel

#: spacing of the test points along each arm, m
ARM_SAMPLE_M = 0.01


def arm_points(tips: np.ndarray, spacing_m: float = ARM_SAMPLE_M) -> np.ndarray:
    """Body-frame (x, y) test points along each arm from the centre (included once) to the tip."""
    n = max(1, int(np.ceil(np.hypot(*tips[0]) / spacing_m)))
    f = np.arange(1, n + 1) / n
    pts = [np.zeros((1, 2))] + [np.outer(f, tip) for tip in tips]
    return np.ascontiguousarray(np.vstack(pts))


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
