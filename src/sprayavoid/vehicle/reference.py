"""Plain-Python/numpy reference of one dynamics step, written independently of the compiled
one (rotation matrices and vector algebra instead of expanded scalar formulas).

Used only by tests to cross-check :func:`sprayavoid.vehicle.dynamics.rk4_step`.
"""

from __future__ import annotations

import numpy as np

from . import dynamics as d
from .quat import quat_to_matrix


def _quat_omega_matrix(w: np.ndarray) -> np.ndarray:
    """Ω(ω) with q̇ = ½ Ω(ω) q for scalar-first quaternions."""
    wx, wy, wz = w
    return np.array([[0.0, -wx, -wy, -wz], [wx, 0.0, wz, -wy], [wy, -wz, 0.0, wx], [wz, wy, -wx, 0.0]])


def reference_derivative(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """ẋ(x, u) by rigid-body mechanics in matrix form (Eqs 1–2)."""
    v = x[d.S_V : d.S_V + 3]
    q = x[d.S_Q : d.S_Q + 4]
    w = x[d.S_W : d.S_W + 3]
    T = x[d.S_T : d.S_T + 4]
    m = p[d.P_MASS]
    J = np.diag(p[d.P_JX : d.P_JZ + 1])
    R = quat_to_matrix(q)
    v_air = v - p[d.P_WIND : d.P_WIND + 3]
    f_drag = -p[d.P_CLIN : d.P_CLIN + 3] * v_air - p[d.P_CQUAD : d.P_CQUAD + 3] * np.abs(v_air) * v_air
    force = R @ np.array([0.0, 0.0, T.sum()]) + f_drag + p[d.P_FEXT : d.P_FEXT + 3]
    acc = force / m - np.array([0.0, 0.0, p[d.P_G]])
    # torque = Σ r_i × (0, 0, T_i) + yaw reaction
    torque = np.zeros(3)
    for i in range(4):
        r = np.array([p[d.P_ROTX + i], p[d.P_ROTY + i], -p[d.P_COMZ]])
        torque += np.cross(r, np.array([0.0, 0.0, T[i]]))
        torque[2] += p[d.P_SPIN + i] * p[d.P_KM] * T[i]
    wdot = np.linalg.solve(J, torque - np.cross(w, J @ w))
    qdot = 0.5 * _quat_omega_matrix(w) @ q
    u_c = np.clip(u, 0.0, p[d.P_UMAX])
    tdot = (u_c - T) / p[d.P_TAU]
    return np.concatenate([v, acc, qdot, wdot, tdot])


def reference_step(x: np.ndarray, u: np.ndarray, p: np.ndarray, dt: float) -> np.ndarray:
    """One classical RK4 step, quaternion renormalised; returns the new state."""
    k1 = reference_derivative(x, u, p)
    k2 = reference_derivative(x + 0.5 * dt * k1, u, p)
    k3 = reference_derivative(x + 0.5 * dt * k2, u, p)
    k4 = reference_derivative(x + dt * k3, u, p)
    out = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    out[d.S_Q : d.S_Q + 4] /= np.linalg.norm(out[d.S_Q : d.S_Q + 4])
    return out
