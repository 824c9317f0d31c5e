"""The compiled 1 kHz flight core: navigation estimate → guidance → cascade → rigid body.

Loop order inside one physics step of ``dt`` (STYLE: the loop order is written down):

1. navigation estimate from the state (ideal RTK-GNSS/INS: the drone centre's position and
   velocity, attitude and body rates) — the controller sees only this;
2. every ``GUIDANCE_EVERY`` steps (500 Hz): guidance (or the avoidance machine's held velocity
   command) → velocity, altitude and heading references, held in between;
3. the control cascade → rotor thrust commands;
4. RK4 step of the plant with those commands held;
5. ground contact and divergence checks; log a row every ``log_every`` steps.

The outer loop (sensors, avoidance at 10 Hz) lives in :mod:`sprayavoid.sim.loop`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..control.cascade import C_G, C_TAN_TILT, control_step
from ..control.guidance import GS_LEG, GS_PHASE, guidance_step
from ..control.phases import EV_DONE, EV_NEW_LEG, EV_NONE, PH_DONE
from ..vehicle.dynamics import P_COMZ, rk4_step
from ..vehicle.quat import _quat_matrix

# return codes of fly()
RC_OK, RC_EVENT, RC_DONE, RC_NAN, RC_GROUND, RC_ATTITUDE = 0, 1, 2, 3, 4, 5
# log columns
LOG_COLUMNS = (
    "t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
    "phase", "leg", "mode", "thrust",
)
N_LOG = len(LOG_COLUMNS)
#: column indices of the dense log (``LOG_COLUMNS``): time, position, velocity, attitude
#: quaternion, body rates, guidance phase and leg, command mode, total thrust
L_T, L_X, L_Y, L_Z, L_VX, L_VY, L_VZ, L_QW = 0, 1, 2, 3, 4, 5, 6, 7
L_WX, L_PHASE, L_LEG, L_MODE, L_THRUST = 11, 14, 15, 16, 17
#: slices of the dense log: position (x, y, z), velocity, quaternion (w, x, y, z)
L_POS, L_VEL, L_QUAT = slice(1, 4), slice(4, 7), slice(7, 11)
N_NAV = 13

#: mission guidance (references, speed profile, leg completion) runs every this many physics
#: steps (500 Hz); the cascade, the mixer and the physics run every step (1 kHz)
GUIDANCE_EVERY = 2
CRASH_SPEED_MPS = 1.0  # touching the ground faster than this is a crash
MAX_TILT_RAD = math.radians(80.0)  # beyond this the attitude has run away


@njit(cache=True, inline="always")
def navigation(x, comz, nav):
    """Navigation estimate of the drone centre from the plant state (ideal sensors).

    Centre = CoM + R(q) r, with r = (0, 0, −com_z) the centre's offset from the CoM in the
    body frame; its velocity adds R(q) (ω × r).
    """
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    r = -comz
    # R(q) (0, 0, r) = r * body z
    bzx = 2.0 * (qx * qz + qw * qy)
    bzy = 2.0 * (qy * qz - qw * qx)
    bzz = 1.0 - 2.0 * (qx * qx + qy * qy)
    nav[0] = x[0] + r * bzx
    nav[1] = x[1] + r * bzy
    nav[2] = x[2] + r * bzz
    # ω × (0, 0, r) = (wy r, −wx r, 0) in body; rotate to world with the first two columns
    cx, cy = x[11] * r, -x[10] * r
    b1x = 1.0 - 2.0 * (qy * qy + qz * qz)
    b1y = 2.0 * (qx * qy + qw * qz)
    b1z = 2.0 * (qx * qz - qw * qy)
    b2x = 2.0 * (qx * qy - qw * qz)
    b2y = 1.0 - 2.0 * (qx * qx + qz * qz)
    b2z = 2.0 * (qy * qz + qw * qx)
    nav[3] = x[3] + b1x * cx + b2x * cy
    nav[4] = x[4] + b1y * cx + b2y * cy
    nav[5] = x[5] + b1z * cx + b2z * cy
    for i in range(7):
        nav[6 + i] = x[6 + i]


@njit(cache=True)
def estimate(x, comz, nav):
    """The navigation estimate (written into ``nav`` and returned as a copy) and its attitude as
    the rotation matrix body → world (:func:`sprayavoid.vehicle.quat.quat_to_matrix`), per tick."""
    navigation(x, comz, nav)
    return nav.copy(), _quat_matrix(nav[6:10])


class FlightArrays(NamedTuple):
    """Every array the compiled flight reads or writes, in place (one structured argument of
    :func:`fly` instead of fifteen positional ones; layouts in the modules named)."""

    x: np.ndarray  #: plant state (17,): position, velocity, quaternion, rates, rotor thrusts (vehicle.dynamics)
    plant: np.ndarray  #: plant parameters ``P_*`` (vehicle.dynamics.plant_params)
    model: np.ndarray  #: what the controller knows ``C_*`` (control.cascade.controller_model)
    mixer: np.ndarray  #: (4, 4) thrusts = M @ [T, τx, τy, τz] (vehicle.rotors.mixer_matrix)
    gains: np.ndarray  #: packed gains ``G_*`` (vehicle.gains)
    ctrl_mem: np.ndarray  #: controller integrators ``I_*`` (control.cascade)
    waypoints: np.ndarray  #: (N, 3) mission waypoints, m
    legs: np.ndarray  #: leg table ``LT_*`` (control.guidance.leg_table)
    gp: np.ndarray  #: guidance parameters ``GP_*``
    gs: np.ndarray  #: guidance state ``GS_*`` (written)
    cmd: np.ndarray  #: (2,) the avoidance machine's held velocity command (forward, lateral), m/s
    log: np.ndarray  #: dense log (rows, ``N_LOG``) (written)
    nav: np.ndarray  #: navigation estimate scratch (13,)
    u: np.ndarray  #: rotor thrust command scratch (4,)
    shield_obstacles: np.ndarray  #: (K, 3) the shield's rows x, y, radius + d_s, held for the call


class FlightStep(NamedTuple):
    """The scalars of one :func:`fly` call."""

    mode: int  #: ``MODE_GUIDE`` or ``MODE_VELOCITY`` (control.phases)
    t0: float  #: time of the first step, s
    n_steps: int  #: physics steps to run at most
    dt: float  #: physics step, s
    log_row: int  #: next dense-log row to write
    log_every: int  #: one log row every this many steps
    step0: int  #: global index of the first step (log decimation and the guidance rate)


def fly(arrays: FlightArrays, step: FlightStep) -> tuple[int, int, int]:
    """Run up to ``step.n_steps`` physics steps from time ``step.t0`` on ``arrays``
    (:class:`FlightArrays`, updated in place).

    Returns ``(rc, steps_done, log_row)``; ``rc`` is ``RC_OK`` when all steps ran, ``RC_EVENT``
    when guidance started a new leg (the caller may need to react), ``RC_DONE`` when the mission
    completed, or a divergence code (``RC_NAN``, ``RC_GROUND``, ``RC_ATTITUDE``). The collision
    shield's rows ``arrays.shield_obstacles`` are held for the call.

    The compiled loop, :func:`fly_steps`, takes the fields of both as positional arguments: a call
    with two named tuples costs numba ≈ 7 µs to type them (the fifteen arrays one by one, in
    Python), as much as ten physics steps; positional, ≈ 1.5 µs.
    """
    return fly_steps(*arrays, *step)


@njit(cache=True, error_model="numpy")
def fly_steps(x, plant, model, mixer, gains, ctrl_mem, wp, legs, gp, gs, cmd, log, nav, u, sh_obs, mode, t0, n_steps, dt,
              log_row, log_every, step0):
    """:func:`fly` compiled, with the fields of :class:`FlightArrays` and :class:`FlightStep` in order."""
    comz = plant[P_COMZ]
    g = model[C_G]
    tan_tilt = model[C_TAN_TILT]
    n_log = log.shape[0]
    last_yaw = math.nan
    cos_yaw, sin_yaw = 1.0, 0.0
    dt_g = GUIDANCE_EVERY * dt
    vx_ref = vy_ref = ax_ff = ay_ff = z_ref = yaw_ref = 0.0
    for i in range(n_steps):
        t = t0 + i * dt
        navigation(x, comz, nav)
        event = EV_NONE
        if i == 0 or (step0 + i) % GUIDANCE_EVERY == 0:  # guidance at 1 kHz / GUIDANCE_EVERY
            vx_ref, vy_ref, ax_ff, ay_ff, z_ref, yaw_ref, event = guidance_step(
                t, nav, wp, legs, gp, gs, mode, cmd, g, tan_tilt, dt_g, sh_obs
            )
        if yaw_ref != last_yaw:  # the heading changes rarely: no trigonometry per step
            last_yaw = yaw_ref
            cos_yaw, sin_yaw = math.cos(yaw_ref), math.sin(yaw_ref)
        control_step(nav, vx_ref, vy_ref, ax_ff, ay_ff, z_ref, cos_yaw, sin_yaw, model, mixer, ctrl_mem, gains, dt, u)
        rk4_step(x, u, plant, dt)
        # ground contact: the centre cannot go below z = 0
        zc = x[2] - comz * (1.0 - 2.0 * (x[7] * x[7] + x[8] * x[8]))
        if zc < 0.0:
            if x[5] < -CRASH_SPEED_MPS:
                return RC_GROUND, i + 1, log_row
            x[2] -= zc
            if x[5] < 0.0:
                x[5] = 0.0
            x[3] = 0.0
            x[4] = 0.0
            for j in range(10, 13):
                x[j] = 0.0
        if (step0 + i + 1) % log_every == 0 and log_row < n_log:
            navigation(x, comz, nav)
            row = log[log_row]
            row[0] = t + dt
            for j in range(N_NAV):
                row[1 + j] = nav[j]
            row[L_PHASE] = gs[GS_PHASE]
            row[L_LEG] = gs[GS_LEG]
            row[L_MODE] = mode
            row[L_THRUST] = u[0] + u[1] + u[2] + u[3]
            log_row += 1
        qx, qy = x[7], x[8]
        if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2]) and math.isfinite(x[6])):
            return RC_NAN, i + 1, log_row
        cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
        if cos_tilt < math.cos(MAX_TILT_RAD):
            return RC_ATTITUDE, i + 1, log_row
        if event == EV_DONE or gs[GS_PHASE] == PH_DONE:
            return RC_DONE, i + 1, log_row
        if event == EV_NEW_LEG:
            return RC_EVENT, i + 1, log_row
    return RC_OK, n_steps, log_row
