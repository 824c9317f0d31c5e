"""Cascaded flight controller, one compiled function per stage (docs/method.md §3; STYLE: SimCon).

    velocity (PI, world horizontal) + altitude (P → climb rate → PI)  → desired acceleration
    acceleration → desired attitude and collective thrust, tilt ≤ min(θ_max(P_LQ), cap)  (Eq 18)
    attitude (P on the quaternion error)                               → body-rate demand
    body rates (PI, in angular-acceleration units, × the known inertia) → torque
    mixer                                                              → rotor thrust commands

The controller sees only the navigation estimate and what the vehicle knows about itself
(``model``: total mass and inertia from its tank level, tilt limit, g) — never the plant.

Anti-windup: conditional integration (clamping) — the integrators stop when their stage's
output saturates and the error would drive it further into saturation, and are clamped to a
fixed bound (Åström & Hägglund, *Advanced PID Control*, ISA 2006, §3.5).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..vehicle.gains import (
    G_ALT_KP,
    G_ATT_KP,
    G_CLIMB_MAX,
    G_RATE_ILIM,
    G_RATE_KI,
    G_RATE_KP,
    G_RATE_MAX,
    G_VEL_ILIM,
    G_VEL_KI,
    G_VEL_KP,
    G_VZ_ILIM,
    G_VZ_KI,
    G_VZ_KP,
)
from ..vehicle.params import Vehicle
from ..vehicle.rotors import mix
from ..vehicle.tank import effective_tilt_limit_rad, mass_properties

# controller model layout (what the vehicle knows about itself)
C_MASS, C_JX, C_JY, C_JZ, C_G, C_TILT, C_UMAX, C_TAN_TILT, C_YAW_ACC = 0, 1, 2, 3, 4, 5, 6, 7, 8
N_MODEL = 9
#: share of the hover headroom's yaw acceleration the heading loop plans with
YAW_ACC_MARGIN = 0.5
# controller memory layout (integrators)
I_VX, I_VY, I_VZ, I_RX, I_RY, I_RZ = 0, 1, 2, 3, 4, 5
N_CTRL_STATE = 6


def controller_model(vehicle: Vehicle, level: float) -> np.ndarray:
    """What the controller knows at tank level ``level``: mass, inertia, g, tilt limit, u_max."""
    mp = mass_properties(vehicle, level)
    m = np.zeros(N_MODEL)
    m[C_MASS] = mp.mass_kg
    m[C_JX : C_JZ + 1] = mp.inertia_kgm2
    m[C_G] = vehicle.gravity_mps2
    m[C_TILT] = effective_tilt_limit_rad(vehicle, level)
    m[C_UMAX] = vehicle.rotors.max_thrust_n
    m[C_TAN_TILT] = math.tan(m[C_TILT])
    # yaw authority at hover: two rotors up and two down by the smaller of the headroom to
    # u_max and to zero gives τz = 4 (k_m/k_f) Δ
    per_rotor = mp.mass_kg * vehicle.gravity_mps2 / 4.0
    headroom = min(vehicle.rotors.max_thrust_n - per_rotor, per_rotor)
    tau_z = 4.0 * vehicle.rotors.drag_torque_ratio_m * headroom
    m[C_YAW_ACC] = YAW_ACC_MARGIN * tau_z / mp.inertia_kgm2[2] if tau_z > 0.0 else 1e-3
    return m


@njit(cache=True, inline="always")
def _clamp(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True, inline="always")
def velocity_stage(vx_ref, vy_ref, ax_ff, ay_ff, z_ref, vx, vy, z, vz, g, tan_tilt, mem, gains, dt):
    """Velocity + altitude loops → desired world acceleration (ax, ay, az), m/s².

    ``ax_ff, ay_ff`` is the acceleration feed-forward of the shaped velocity reference.

    The horizontal acceleration is limited so that the thrust vector tilts at most ``tilt``:
    |a_h| ≤ (g + a_z) tan(tilt); ``tan_tilt`` is tan of the effective tilt limit.
    """
    # altitude: P on position → climb-rate demand → PI on vertical velocity
    climb = gains[G_CLIMB_MAX]
    vz_ref = _clamp(gains[G_ALT_KP] * (z_ref - z), -climb, climb)
    ez = vz_ref - vz
    az_unsat = gains[G_VZ_KP] * ez + mem[I_VZ]
    az = _clamp(az_unsat, -0.8 * g, 0.8 * g)
    if az == az_unsat or az_unsat * ez < 0.0:
        ilim = gains[G_VZ_ILIM]
        mem[I_VZ] = _clamp(mem[I_VZ] + gains[G_VZ_KI] * ez * dt, -ilim, ilim)
    # horizontal velocity PI with the tilt limit
    ex = vx_ref - vx
    ey = vy_ref - vy
    kp = gains[G_VEL_KP]
    ax = kp * ex + mem[I_VX] + ax_ff
    ay = kp * ey + mem[I_VY] + ay_ff
    a_lim = (g + az) * tan_tilt
    an = math.sqrt(ax * ax + ay * ay)
    saturated = an > a_lim
    if saturated:
        s = a_lim / an
        ax *= s
        ay *= s
    # conditional integration: only while the output is not limited, or to unwind
    ki = gains[G_VEL_KI]
    ilim = gains[G_VEL_ILIM]
    if (not saturated) or ex * mem[I_VX] < 0.0:
        mem[I_VX] = _clamp(mem[I_VX] + ki * ex * dt, -ilim, ilim)
    if (not saturated) or ey * mem[I_VY] < 0.0:
        mem[I_VY] = _clamp(mem[I_VY] + ki * ey * dt, -ilim, ilim)
    return ax, ay, az


@njit(cache=True, inline="always")
def attitude_target(ax, ay, az, cos_yaw, sin_yaw, g, mass, qw, qx, qy, qz):
    """Acceleration + heading (its cosine and sine) → desired attitude quaternion and collective thrust (N).

    b3_des is the direction of the demanded specific force (a + g e3); b1_des is the heading
    projected onto the plane normal to b3_des. Thrust is the demanded force projected onto the
    current body z axis.
    """
    fx, fy, fz = ax, ay, az + g
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    b3x, b3y, b3z = fx / fn, fy / fn, fz / fn
    cx, cy = cos_yaw, sin_yaw
    # b2 = b3 × c / |b3 × c| with c = (cx, cy, 0)
    b2x = -b3z * cy
    b2y = b3z * cx
    b2z = b3x * cy - b3y * cx
    n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
    # b1 = b2 × b3
    b1x = b2y * b3z - b2z * b3y
    b1y = b2z * b3x - b2x * b3z
    b1z = b2x * b3y - b2y * b3x
    # rotation matrix [b1 b2 b3] → quaternion (Shepperd)
    tr = b1x + b2y + b3z
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        dw, dx, dy, dz = 0.25 * s, (b2z - b3y) / s, (b3x - b1z) / s, (b1y - b2x) / s
    elif b1x > b2y and b1x > b3z:
        s = math.sqrt(1.0 + b1x - b2y - b3z) * 2.0
        dw, dx, dy, dz = (b2z - b3y) / s, 0.25 * s, (b2x + b1y) / s, (b3x + b1z) / s
    elif b2y > b3z:
        s = math.sqrt(1.0 + b2y - b1x - b3z) * 2.0
        dw, dx, dy, dz = (b3x - b1z) / s, (b2x + b1y) / s, 0.25 * s, (b3y + b2z) / s
    else:
        s = math.sqrt(1.0 + b3z - b1x - b2y) * 2.0
        dw, dx, dy, dz = (b1y - b2x) / s, (b3x + b1z) / s, (b3y + b2z) / s, 0.25 * s
    # current body z
    bzx = 2.0 * (qx * qz + qw * qy)
    bzy = 2.0 * (qy * qz - qw * qx)
    bzz = 1.0 - 2.0 * (qx * qx + qy * qy)
    thrust = mass * (fx * bzx + fy * bzy + fz * bzz)
    if thrust < 0.0:
        thrust = 0.0
    return dw, dx, dy, dz, thrust


@njit(cache=True, inline="always")
def attitude_stage(qw, qx, qy, qz, dw, dx, dy, dz, yaw_acc, gains):
    """Attitude error → body-rate demand (rad/s), limited, tilt first and heading second.

    Reduced-attitude control (as in PX4's attitude controller, after Brescianini et al.): the
    tilt error is the shortest rotation that takes the current body z onto the desired one,
    q_red, so the demanded thrust direction is tracked whatever the heading error; the heading
    error is the remaining rotation about body z between q_red ⊗ q and the desired attitude.
    Roll and pitch demands are 2 K_att (q* ⊗ q_red ⊗ q)_vec; the yaw demand is K_att,z times the
    heading error, also limited to sqrt(2 α_z |e_ψ|), α_z the yaw acceleration the rotors'
    headroom allows (``yaw_acc``), so a heavy vehicle with little spare thrust turns without
    overshooting (a square-root controller on heading). A large heading error (a turn of more
    than 90°) therefore never disturbs the tilt the velocity loop asks for.
    """
    # current and desired body z in the world
    czx = 2.0 * (qx * qz + qw * qy)
    czy = 2.0 * (qy * qz - qw * qx)
    czz = 1.0 - 2.0 * (qx * qx + qy * qy)
    tzx = 2.0 * (dx * dz + dw * dy)
    tzy = 2.0 * (dy * dz - dw * dx)
    tzz = 1.0 - 2.0 * (dx * dx + dy * dy)
    # q_red: shortest rotation (world frame) from the current body z to the desired one
    rw = 1.0 + czx * tzx + czy * tzy + czz * tzz
    rx_ = czy * tzz - czz * tzy
    ry_ = czz * tzx - czx * tzz
    rz_ = czx * tzy - czy * tzx
    if rw < 1e-9:  # opposite axes: any horizontal axis
        rw, rx_, ry_, rz_ = 0.0, 1.0, 0.0, 0.0
    rn = math.sqrt(rw * rw + rx_ * rx_ + ry_ * ry_ + rz_ * rz_)
    rw, rx_, ry_, rz_ = rw / rn, rx_ / rn, ry_ / rn, rz_ / rn
    # q_dred = q_red ⊗ q
    aw = rw * qw - rx_ * qx - ry_ * qy - rz_ * qz
    ax = rw * qx + rx_ * qw + ry_ * qz - rz_ * qy
    ay = rw * qy - rx_ * qz + ry_ * qw + rz_ * qx
    az = rw * qz + rx_ * qy - ry_ * qx + rz_ * qw
    # tilt error q* ⊗ q_dred (its z part vanishes up to rounding)
    ew = qw * aw + qx * ax + qy * ay + qz * az
    ex = qw * ax - qx * aw - qy * az + qz * ay
    ey = qw * ay + qx * az - qy * aw - qz * ax
    if ew < 0.0:
        ex, ey = -ex, -ey
    # heading error: q_dred* ⊗ q_des, a rotation about body z
    hw = aw * dw + ax * dx + ay * dy + az * dz
    hz = aw * dz - ax * dy + ay * dx - az * dw
    e_psi = 2.0 * math.atan2(hz, hw)
    if e_psi > math.pi:
        e_psi -= 2.0 * math.pi
    elif e_psi < -math.pi:
        e_psi += 2.0 * math.pi
    rx = _clamp(2.0 * gains[G_ATT_KP] * ex, -gains[G_RATE_MAX], gains[G_RATE_MAX])
    ry = _clamp(2.0 * gains[G_ATT_KP + 1] * ey, -gains[G_RATE_MAX + 1], gains[G_RATE_MAX + 1])
    rz = _clamp(gains[G_ATT_KP + 2] * e_psi, -gains[G_RATE_MAX + 2], gains[G_RATE_MAX + 2])
    rz_stop = math.sqrt(2.0 * yaw_acc * abs(e_psi))
    rz = _clamp(rz, -rz_stop, rz_stop)
    return rx, ry, rz


@njit(cache=True, inline="always")
def rate_stage(rx, ry, rz, wx, wy, wz, jx, jy, jz, mem, gains, dt):
    """Body-rate PI in angular-acceleration units, then τ = J α + ω × J ω (N m)."""
    ilim = gains[G_RATE_ILIM]
    e0 = rx - wx
    e1 = ry - wy
    e2 = rz - wz
    mem[I_RX] = _clamp(mem[I_RX] + gains[G_RATE_KI] * e0 * dt, -ilim, ilim)
    mem[I_RY] = _clamp(mem[I_RY] + gains[G_RATE_KI + 1] * e1 * dt, -ilim, ilim)
    mem[I_RZ] = _clamp(mem[I_RZ] + gains[G_RATE_KI + 2] * e2 * dt, -ilim, ilim)
    al0 = gains[G_RATE_KP] * e0 + mem[I_RX]
    al1 = gains[G_RATE_KP + 1] * e1 + mem[I_RY]
    al2 = gains[G_RATE_KP + 2] * e2 + mem[I_RZ]
    tx = jx * al0 + (wy * jz * wz - wz * jy * wy)
    ty = jy * al1 + (wz * jx * wx - wx * jz * wz)
    tz = jz * al2 + (wx * jy * wy - wy * jx * wx)
    return tx, ty, tz


@njit(cache=True, inline="always")
def control_step(nav, vx_ref, vy_ref, ax_ff, ay_ff, z_ref, cos_yaw, sin_yaw, model, mixer, mem, gains, dt, u_out):
    """One pass of the whole cascade → rotor thrust commands in ``u_out`` (N).

    ``nav`` is the navigation estimate: [x, y, z (drone centre), vx, vy, vz, qw, qx, qy, qz,
    p, q, r].
    """
    g = model[C_G]
    ax, ay, az = velocity_stage(
        vx_ref, vy_ref, ax_ff, ay_ff, z_ref, nav[3], nav[4], nav[2], nav[5], g, model[C_TAN_TILT], mem, gains, dt
    )
    dw, dx, dy, dz, thrust = attitude_target(ax, ay, az, cos_yaw, sin_yaw, g, model[C_MASS], nav[6], nav[7], nav[8], nav[9])
    rx, ry, rz = attitude_stage(nav[6], nav[7], nav[8], nav[9], dw, dx, dy, dz, model[C_YAW_ACC], gains)
    i_rz = mem[I_RZ]
    tx, ty, tz = rate_stage(rx, ry, rz, nav[10], nav[11], nav[12], model[C_JX], model[C_JY], model[C_JZ], mem, gains, dt)
    if mix(mixer, thrust, tx, ty, tz, model[C_UMAX], u_out) < 1.0 and (mem[I_RZ] - i_rz) * tz > 0.0:
        # yaw anti-windup: the mixer could not deliver the yaw torque (a heavy vehicle near its
        # thrust limit), so the yaw-rate integrator must not grow toward it; otherwise it winds up
        # during a slow turn and the heading overshoots by tens of degrees
        mem[I_RZ] = i_rz
