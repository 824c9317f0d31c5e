"""6-DOF rigid-body dynamics of the tank-carrying quadrotor (paper Eqs 1–2; docs/method.md §2).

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
TINY = 1e-200  # magnitudes below this are flushed to zero (see rk4_step)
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


@njit(cache=True, inline="always")
def _unpack(p):
    """Plant constants used by the derivative, as a tuple (read once per step)."""
    return (
        1.0 / p[P_MASS], p[P_JX], p[P_JY], p[P_JZ], p[P_G], 1.0 / p[P_TAU],
        p[P_ROTX], p[P_ROTX + 1], p[P_ROTX + 2], p[P_ROTX + 3],
        p[P_ROTY], p[P_ROTY + 1], p[P_ROTY + 2], p[P_ROTY + 3],
        p[P_KM] * p[P_SPIN], p[P_KM] * p[P_SPIN + 1], p[P_KM] * p[P_SPIN + 2], p[P_KM] * p[P_SPIN + 3],
        p[P_CLIN], p[P_CLIN + 1], p[P_CLIN + 2], p[P_CQUAD], p[P_CQUAD + 1], p[P_CQUAD + 2],
        p[P_WIND], p[P_WIND + 1], p[P_WIND + 2], p[P_FEXT], p[P_FEXT + 1], p[P_FEXT + 2],
    )


@njit(cache=True, inline="always")
def _f(s, u0, u1, u2, u3, c):
    """ẋ as a 17-tuple for the state tuple ``s`` and clipped commands u0..u3 (see module doc)."""
    (inv_m, jx, jy, jz, g, inv_tau, rx0, rx1, rx2, rx3, ry0, ry1, ry2, ry3,
     k0, k1, k2, k3, cl0, cl1, cl2, cq0, cq1, cq2, wn0, wn1, wn2, fe0, fe1, fe2) = c
    qw, qx, qy, qz = s[6], s[7], s[8], s[9]
    wx, wy, wz = s[10], s[11], s[12]
    t0, t1, t2, t3 = s[13], s[14], s[15], s[16]
    thrust = t0 + t1 + t2 + t3
    bzx = 2.0 * (qx * qz + qw * qy)
    bzy = 2.0 * (qy * qz - qw * qx)
    bzz = 1.0 - 2.0 * (qx * qx + qy * qy)
    vax = s[3] - wn0
    vay = s[4] - wn1
    vaz = s[5] - wn2
    fdx = -cl0 * vax - cq0 * abs(vax) * vax + fe0
    fdy = -cl1 * vay - cq1 * abs(vay) * vay + fe1
    fdz = -cl2 * vaz - cq2 * abs(vaz) * vaz + fe2
    tx = ry0 * t0 + ry1 * t1 + ry2 * t2 + ry3 * t3
    ty = -(rx0 * t0 + rx1 * t1 + rx2 * t2 + rx3 * t3)
    tz = k0 * t0 + k1 * t1 + k2 * t2 + k3 * t3
    return (
        s[3], s[4], s[5],
        (bzx * thrust + fdx) * inv_m,
        (bzy * thrust + fdy) * inv_m,
        (bzz * thrust + fdz) * inv_m - g,
        0.5 * (-qx * wx - qy * wy - qz * wz),
        0.5 * (qw * wx + qy * wz - qz * wy),
        0.5 * (qw * wy - qx * wz + qz * wx),
        0.5 * (qw * wz + qx * wy - qy * wx),
        (tx - (wy * jz * wz - wz * jy * wy)) / jx,
        (ty - (wz * jx * wx - wx * jz * wz)) / jy,
        (tz - (wx * jy * wy - wy * jx * wx)) / jz,
        (u0 - t0) * inv_tau, (u1 - t1) * inv_tau, (u2 - t2) * inv_tau, (u3 - t3) * inv_tau,
    )


@njit(cache=True, inline="always")
def _clip(v, hi):
    return 0.0 if v < 0.0 else (hi if v > hi else v)


@njit(cache=True)
def derivative(x, u, p, dx):
    """Write ẋ(x, u) into ``dx`` (see the module docstring for the equations)."""
    umax = p[P_UMAX]
    s = (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13], x[14], x[15], x[16])
    r = _f(s, _clip(u[0], umax), _clip(u[1], umax), _clip(u[2], umax), _clip(u[3], umax), _unpack(p))
    for i in range(N_STATE):
        dx[i] = r[i]


@njit(cache=True, inline="always")
def _axpy(s, h, k):
    """s + h k for 17-tuples."""
    return (
        s[0] + h * k[0], s[1] + h * k[1], s[2] + h * k[2], s[3] + h * k[3], s[4] + h * k[4],
        s[5] + h * k[5], s[6] + h * k[6], s[7] + h * k[7], s[8] + h * k[8], s[9] + h * k[9],
        s[10] + h * k[10], s[11] + h * k[11], s[12] + h * k[12], s[13] + h * k[13],
        s[14] + h * k[14], s[15] + h * k[15], s[16] + h * k[16],
    )


@njit(cache=True, inline="always")
def rk4_step(x, u, p, dt):
    """Advance ``x`` in place by one classical RK4 step of ``dt`` s, rotor commands ``u`` held.

    The state lives in registers as a tuple during the step, so nothing is allocated. The
    quaternion is renormalised afterwards.
    """
    umax = p[P_UMAX]
    u0, u1, u2, u3 = _clip(u[0], umax), _clip(u[1], umax), _clip(u[2], umax), _clip(u[3], umax)
    c = _unpack(p)
    s = (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13], x[14], x[15], x[16])
    h = 0.5 * dt
    k1 = _f(s, u0, u1, u2, u3, c)
    k2 = _f(_axpy(s, h, k1), u0, u1, u2, u3, c)
    k3 = _f(_axpy(s, h, k2), u0, u1, u2, u3, c)
    k4 = _f(_axpy(s, dt, k3), u0, u1, u2, u3, c)
    w = dt / 6.0
    for i in range(N_STATE):
        xi = s[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        # flush values that decay towards zero (body rates, tilt in steady flight) before they
        # become subnormal: subnormal arithmetic is ~100× slower (no effect above 1e-200)
        x[i] = xi if abs(xi) > TINY else 0.0
    qn = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    for i in range(6, 10):
        x[i] /= qn
