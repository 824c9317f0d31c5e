"""Rotor geometry and the X-configuration mixer (docs/method.md §1, §2).

Rotors are numbered 0 front-left, 1 back-left, 2 back-right, 3 front-right, at
(±l_DA cos α, ±l_DA sin α) in the body frame (FLU). Diagonal pairs spin the same way; the
yaw reaction torque of rotor i is ``spin[i] * k_m/k_f * T_i`` (N m).

The allocation matrix maps rotor thrusts to [collective thrust, τx, τy, τz]::

    T   = Σ T_i
    τx  = Σ  y_i T_i
    τy  = Σ −x_i T_i
    τz  = Σ s_i k T_i
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SPIN = np.array([1.0, -1.0, 1.0, -1.0])  # yaw-torque sign of rotors FL, BL, BR, FR


def rotor_positions(arm_length_m: float, arm_angle_rad: float) -> np.ndarray:
    """(4, 2) body x, y of the rotors FL, BL, BR, FR, m."""
    c, s = arm_length_m * math.cos(arm_angle_rad), arm_length_m * math.sin(arm_angle_rad)
    return np.array([[c, s], [-c, s], [-c, -s], [c, -s]])


def allocation_matrix(arm_length_m: float, arm_angle_rad: float, drag_ratio_m: float) -> np.ndarray:
    """(4, 4) matrix A with [T, τx, τy, τz] = A @ thrusts."""
    pos = rotor_positions(arm_length_m, arm_angle_rad)
    return np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], SPIN * drag_ratio_m])


def mixer_matrix(arm_length_m: float, arm_angle_rad: float, drag_ratio_m: float) -> np.ndarray:
    """(4, 4) inverse of the allocation matrix: thrusts = M @ [T, τx, τy, τz]."""
    A = allocation_matrix(arm_length_m, arm_angle_rad, drag_ratio_m)
    if drag_ratio_m == 0.0:
        # no yaw authority: use the least-squares inverse (τz ignored)
        return np.linalg.pinv(A)
    return np.linalg.inv(A)


@njit(cache=True, inline="always")
def mix(M, thrust, tx, ty, tz, u_max, out):
    """Rotor thrust commands for a wrench, within [0, u_max] (N).

    Saturation policy: collective thrust and roll/pitch torque come first (a sprayer holding
    its line needs them); the yaw torque is scaled down to the largest part of it that the
    remaining rotor headroom allows (possibly none); then each rotor is clipped.

    Returns the share of the yaw torque delivered, in [0, 1] (1: not limited), so the yaw
    rate loop can stop integrating while it is limited.
    """
    scale = 1.0
    for i in range(4):
        base = M[i, 0] * thrust + M[i, 1] * tx + M[i, 2] * ty
        out[i] = base
        yaw = M[i, 3] * tz
        if yaw > 0.0 and base + yaw > u_max:
            s = (u_max - base) / yaw
            scale = min(scale, max(s, 0.0))
        elif yaw < 0.0 and base + yaw < 0.0:
            s = -base / yaw
            scale = min(scale, max(s, 0.0))
    for i in range(4):
        u = out[i] + scale * M[i, 3] * tz
        if u < 0.0:
            u = 0.0
        elif u > u_max:
            u = u_max
        out[i] = u
    return scale
