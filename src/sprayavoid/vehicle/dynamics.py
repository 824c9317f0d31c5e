"""6-DOF rigid-body dynamics of the tank-carrying quadrotor (paper Eqs 1–2; SPEC §2).

State vector (17 float64, world ENU, body FLU)::

    0:3   p      position of the system centre of mass, m
    3:6   v      velocity of the system centre of mass, m/s
    6:10  q      attitude quaternion body → world [w, x, y, z]
    10:13 ω      body angular rate, rad/s
    13:17 T      rotor thrusts FL, BL, BR, FR, N (first-order lag toward the command)

Equations (thrust along body z through the rotor plane; CoM on the body z axis, so the
thrust makes no torque about the CoM other than the differential one):

    ṗ = v
    v̇ = (R(q) e3 ΣT + F_drag + F_ext) / M − g e3                       (Eq 1, world frame)
    q̇ = ½ q ⊗ (0, ω)
    ω̇ = J⁻¹ (τ − ω × J ω),  τ = (Σ y_i T_i, −Σ x_i T_i, Σ s_i k T_i)     (Eq 2)
    Ṫ_i = (u_i − T_i) / τ_m,  u_i ∈ [0, u_max]

Integrated with classical RK4 at a fixed step (1 kHz by default), command held over the step,
quaternion renormalised after each step. Drag is F = −c1 ⊙ v_air − c2 ⊙ |v_air| v_air with
v_air = v − wind (off by default).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import Vehicle
from .rotors import SPIN, rotor_positions
from .tank import mass_properties

N_STATE = 17
S_P, S_V, S_Q, S_W, S_T = 0, 3, 6, 10, 13

# plant parameter layout
P_MASS = 0
P_JX, P_JY, P_JZ = 1, 2, 3
P_G = 4
P_COMZ = 5  # system CoM z in the body frame relative to the drone centre, m (negative: below)
P_TAU = 6
P_UMAX = 7
P_KM = 8
P_ROTX = 9  # 4 values
P_ROTY = 13  # 4 values
P_SPIN = 17  # 4 values
P_CLIN = 21  # 3 values
P_CQUAD = 24  # 3 values
P_WIND = 27  # 3 values, m/s (world)
P_FEXT = 30  # 3 values, N (world) — external-force hook
N_PARAMS = 33


def plant_params(
    vehicle: Vehicle,
    level: float,
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
    external_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """Pack the plant parameters of ``vehicle`` at liquid level ``level`` into a flat array."""
    mp = mass_properties(vehicle, level)
    p = np.zeros(N_PARAMS)
    p[P_MASS] = mp.mass_kg
    p[P_JX : P_JZ + 1] = mp.inertia_kgm2
    p[P_G] = vehicle.gravity_mps2
    p[P_COMZ] = mp.com_z_m
    p[P_TAU] = vehicle.rotors.time_constant_s
    p[P_UMAX] = vehicle.rotors.max_thrust_n
    p[P_KM] = vehicle.rotors.drag_torque_ratio_m
    pos = rotor_positions(vehicle.frame.arm_length_m, vehicle.arm_angle_rad)
    p[P_ROTX : P_ROTX + 4] = pos[:, 0]
    p[P_ROTY : P_ROTY + 4] = pos[:, 1]
    p[P_SPIN : P_SPIN + 4] = SPIN
    p[P_CLIN : P_CLIN + 3] = vehicle.drag.linear_ns_per_m
    p[P_CQUAD : P_CQUAD + 3] = vehicle.drag.quadratic_ns2_per_m2
    p[P_WIND : P_WIND + 3] = wind_mps
    p[P_FEXT : P_FEXT + 3] = external_force_n
    return p


def hover_state(params: np.ndarray, centre_m=(0.0, 0.0, 0.0), yaw_rad: float = 0.0) -> np.ndarray:
    """State at rest with the drone centre at ``centre_m``, level, rotors at hover thrust."""
    x = np.zeros(N_STATE)
    x[S_P : S_P + 3] = centre_m
    x[S_P + 2] += params[P_COMZ]  # level attitude: CoM straight below the centre
    x[S_Q] = math.cos(yaw_rad / 2.0)
    x[S_Q + 3] = math.sin(yaw_rad / 2.0)
    x[S_T : S_T + 4] = params[P_MASS] * params[P_G] / 4.0
    return x


@njit(cache=True)
def derivative(x, u, p, dx):
    """Write ẋ(x, u) into ``dx`` (see the module docstring for the equations)."""
    m = p[P_MASS]
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    wx, wy, wz = x[10], x[11], x[12]
    t0, t1, t2, t3 = x[13], x[14], x[15], x[16]
    thrust = t0 + t1 + t2 + t3
    # body z axis in world
    bzx = 2.0 * (qx * qz + qw * qy)
    bzy = 2.0 * (qy * qz - qw * qx)
    bzz = 1.0 - 2.0 * (qx * qx + qy * qy)
    # drag relative to the air
    ax_ = x[3] - p[P_WIND]
    ay_ = x[4] - p[P_WIND + 1]
    az_ = x[5] - p[P_WIND + 2]
    fdx = -p[P_CLIN] * ax_ - p[P_CQUAD] * abs(ax_) * ax_
    fdy = -p[P_CLIN + 1] * ay_ - p[P_CQUAD + 1] * abs(ay_) * ay_
    fdz = -p[P_CLIN + 2] * az_ - p[P_CQUAD + 2] * abs(az_) * az_
    dx[0] = x[3]
    dx[1] = x[4]
    dx[2] = x[5]
    dx[3] = (bzx * thrust + fdx + p[P_FEXT]) / m
    dx[4] = (bzy * thrust + fdy + p[P_FEXT + 1]) / m
    dx[5] = (bzz * thrust + fdz + p[P_FEXT + 2]) / m - p[P_G]
    # q̇ = ½ q ⊗ (0, ω)
    dx[6] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    dx[7] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dx[8] = 0.5 * (qw * wy - qx * wz + qz * wx)
    dx[9] = 0.5 * (qw * wz + qx * wy - qy * wx)
    # torques about the CoM
    tx = p[P_ROTY] * t0 + p[P_ROTY + 1] * t1 + p[P_ROTY + 2] * t2 + p[P_ROTY + 3] * t3
    ty = -(p[P_ROTX] * t0 + p[P_ROTX + 1] * t1 + p[P_ROTX + 2] * t2 + p[P_ROTX + 3] * t3)
    tz = p[P_KM] * (p[P_SPIN] * t0 + p[P_SPIN + 1] * t1 + p[P_SPIN + 2] * t2 + p[P_SPIN + 3] * t3)
    jx, jy, jz = p[P_JX], p[P_JY], p[P_JZ]
    dx[10] = (tx - (wy * jz * wz - wz * jy * wy)) / jx
    dx[11] = (ty - (wz * jx * wx - wx * jz * wz)) / jy
    dx[12] = (tz - (wx * jy * wy - wy * jx * wx)) / jz
    inv_tau = 1.0 / p[P_TAU]
    umax = p[P_UMAX]
    for i in range(4):
        ui = u[i]
        if ui < 0.0:
            ui = 0.0
        elif ui > umax:
            ui = umax
        dx[13 + i] = (ui - x[13 + i]) * inv_tau


@njit(cache=True)
def rk4_step(x, u, p, dt, work):
    """Advance ``x`` in place by one RK4 step of ``dt`` s with rotor commands ``u`` held.

    ``work`` is a (5, 17) scratch array (k1..k4 and the stage state), so the step allocates
    nothing. The quaternion is renormalised afterwards.
    """
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    n = x.shape[0]
    derivative(x, u, p, k1)
    h = 0.5 * dt
    for i in range(n):
        xs[i] = x[i] + h * k1[i]
    derivative(xs, u, p, k2)
    for i in range(n):
        xs[i] = x[i] + h * k2[i]
    derivative(xs, u, p, k3)
    for i in range(n):
        xs[i] = x[i] + dt * k3[i]
    derivative(xs, u, p, k4)
    s = dt / 6.0
    for i in range(n):
        x[i] += s * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    qn = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    for i in range(6, 10):
        x[i] /= qn


def new_work() -> np.ndarray:
    """Scratch space for :func:`rk4_step`."""
    return np.zeros((5, N_STATE))
