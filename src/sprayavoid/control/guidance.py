"""Mission guidance (docs/method.md §8), compiled: takeoff and hold, yaw to each leg, along-track speed
profile limited by the current tilt limit, cross-track and altitude correction, leg completion
by along-track progress.

Guidance runs inside the 1 kHz loop so leg ends and the speed profile are exact. While the
avoidance machine is active (mode ``MODE_VELOCITY``) guidance only holds heading and altitude
and turns the heading-frame velocity command into a world one.

Waypoints ``wp`` (N, 3): wp[0] → wp[1] is the vertical takeoff; legs k = 1 .. N−2 go from
wp[k] to wp[k+1], and the state's ``leg`` index is k (0 during takeoff).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# phases and the modes chosen by the outer loop (re-exported: guidance.PH_* is their usual name)
from .phases import (  # noqa: F401 (re-exported: guidance.PH_* is their usual name)
    EV_DONE,
    EV_NEW_LEG,
    EV_NONE,
    MODE_GUIDE,
    MODE_VELOCITY,
    PH_ALIGN,
    PH_DONE,
    PH_TAKEOFF,
    PH_TRACK,
    PHASE_NAMES,
)
from .shield import SH_NONE, retreat_velocity, shield_velocity

# guidance parameters
GP_SPEED = 0  # v_D, m/s
GP_ACC_FRAC = 1  # fraction of g tan(tilt) used by the speed profile
GP_V_END = 2  # approach speed at the leg end, m/s
GP_K_CROSS = 3  # cross-track gain, 1/s
GP_V_CROSS = 4  # cross-track correction speed limit, m/s
GP_HOLD = 5  # takeoff hold: main flight starts at t ≥ this, s
GP_YAW_TOL = 6  # heading tolerance to start a leg, rad
GP_Z_TOL = 7  # altitude tolerance to end the takeoff, m
GP_K_POS = 8  # position-hold gain, 1/s
GP_V_POS = 9  # position-hold speed limit, m/s
GP_POS_TOL = 10  # position tolerance to start a leg, m
GP_SHAPE_FRAC = 11  # velocity-reference acceleration limit, fraction of g tan(tilt)
GP_LAG = 12  # response lag the leg-end braking allows for, s
GP_MODEL_TAU = 13  # acceleration lag of the response model (attitude + motors), s
GP_SH_ON = 14  # collision shield on (1) / off (0)
GP_SH_LAG = 15  # response lag t_r of the shield's stop model, s
GP_SH_ACC_FRAC = 16  # the shield's braking acceleration, fraction of g tan(tilt)
GP_FACE_M = 17  # alignment: farther than this from its target the vehicle faces where it flies, m
N_GP = 18

#: alignment far from its target: full speed within this heading error of the travel direction,
#: rad, none beyond FACE_NONE_RAD (inside the radar's ±25° field of view)
FACE_FULL_RAD = math.radians(5.0)
FACE_NONE_RAD = math.radians(20.0)

# guidance state
GS_PHASE, GS_LEG, GS_VRAMP, GS_PREV_MODE, GS_DONE_T = 0, 1, 2, 3, 4
GS_VX_REF, GS_VY_REF = 5, 6  # shaped horizontal velocity reference (world), m/s
GS_VX_MOD, GS_VY_MOD, GS_AX_MOD, GS_AY_MOD = 7, 8, 9, 10  # response model: velocity, acceleration
# alignment target set by the outer loop (a via point of a planned join, or a leg start moved
# out of an obstacle's safe distance): on, x, y, final (the leg starts there)
GS_TGT_ON, GS_TGT_X, GS_TGT_Y, GS_TGT_FINAL = 11, 12, 13, 14
# collision shield: kind of the last limit (0 none, 1 slide, 2 hover), obstacle row, requested and
# limited velocity (world), number of interventions (episodes) and time spent limiting, s
GS_SH_KIND, GS_SH_ROW, GS_SH_REQ_X, GS_SH_REQ_Y, GS_SH_OUT_X, GS_SH_OUT_Y, GS_SH_EPISODES, GS_SH_TIME = range(15, 23)
# yaw hold set by the outer loop: while on, the heading reference stays at the held yaw (an
# obstacle inside the body's reach: a turn in place would sweep an arm or a rotor into it)
GS_YAW_HOLD_ON, GS_YAW_HOLD = 23, 24
N_GS = 25


def guidance_params(
    speed_mps: float,
    hold_s: float = 5.0,
    accel_fraction: float = 0.5,
    approach_speed_mps: float = 0.3,
    cross_gain: float = 1.5,
    cross_speed_mps: float = 1.0,
    yaw_tol_deg: float = 2.0,
    z_tol_m: float = 0.1,
    pos_gain: float = 1.0,
    pos_speed_mps: float = 2.0,
    pos_tol_m: float = 0.1,
    shaping_fraction: float = 1.0,
    braking_lag_s: float = 0.3,
    model_tau_s: float = 0.25,
    shield: bool = False,
    shield_lag_s: float = 0.3,
    shield_accel_fraction: float = 1.0,
    face_travel_m: float = 1.0,
) -> np.ndarray:
    """Pack guidance parameters (SI units, see the ``GP_*`` layout)."""
    g = np.zeros(N_GP)
    g[GP_SPEED] = speed_mps
    g[GP_ACC_FRAC] = accel_fraction
    g[GP_V_END] = approach_speed_mps
    g[GP_K_CROSS] = cross_gain
    g[GP_V_CROSS] = cross_speed_mps
    g[GP_HOLD] = hold_s
    g[GP_YAW_TOL] = math.radians(yaw_tol_deg)
    g[GP_Z_TOL] = z_tol_m
    g[GP_K_POS] = pos_gain
    g[GP_V_POS] = pos_speed_mps
    g[GP_POS_TOL] = pos_tol_m
    g[GP_SHAPE_FRAC] = shaping_fraction
    g[GP_LAG] = braking_lag_s
    g[GP_MODEL_TAU] = model_tau_s
    g[GP_SH_ON] = 1.0 if shield else 0.0
    g[GP_SH_LAG] = shield_lag_s
    g[GP_SH_ACC_FRAC] = shield_accel_fraction
    g[GP_FACE_M] = face_travel_m
    return g


def new_guidance_state() -> np.ndarray:
    s = np.zeros(N_GS)
    s[GS_DONE_T] = -1.0
    return s


@njit(cache=True)
def leg_frame(wp, k):
    """Leg k geometry: start (ax, ay, az), unit direction (ux, uy), length L, heading ψ."""
    ax, ay, az = wp[k, 0], wp[k, 1], wp[k, 2]
    dx, dy = wp[k + 1, 0] - ax, wp[k + 1, 1] - ay
    L = math.sqrt(dx * dx + dy * dy)
    if L < 1e-9:
        return ax, ay, az, 1.0, 0.0, 0.0, 0.0
    return ax, ay, az, dx / L, dy / L, L, math.atan2(dy, dx)


# leg-table columns (one row per waypoint k: the leg k → k+1; the last row is unused)
LT_AX, LT_AY, LT_AZ, LT_UX, LT_UY, LT_L, LT_PSI, LT_COS, LT_SIN = range(9)
N_LT = 9


def leg_table(wp: np.ndarray) -> np.ndarray:
    """Per-leg geometry, computed once per flight so the 1 kHz guidance does no trigonometry:
    start (x, y, z), unit direction, horizontal length, heading ψ and its cosine and sine."""
    wp = np.asarray(wp, dtype=float)
    out = np.zeros((len(wp), N_LT))
    for k in range(len(wp) - 1):
        ax, ay, az, ux, uy, L, psi = leg_frame(wp, k)
        out[k] = (ax, ay, az, ux, uy, L, psi, math.cos(psi), math.sin(psi))
    return out


@njit(cache=True)
def leg_coordinates(wp, k, x, y):
    """Along-track progress s and cross-track error e (positive left) on leg k, m."""
    ax, ay, az, ux, uy, L, psi = leg_frame(wp, k)
    rx, ry = x - ax, y - ay
    return rx * ux + ry * uy, -rx * uy + ry * ux


@njit(cache=True, inline="always")
def _hold(px, py, tx, ty, gp):
    """Position hold toward (tx, ty): velocity demand, m/s."""
    vx = gp[GP_K_POS] * (tx - px)
    vy = gp[GP_K_POS] * (ty - py)
    n = math.sqrt(vx * vx + vy * vy)
    vmax = gp[GP_V_POS]
    if n > vmax:
        vx *= vmax / n
        vy *= vmax / n
    return vx, vy


@njit(cache=True, inline="always")
def _yaw(nav):
    """Heading of the body x axis from the estimate's quaternion, rad."""
    qw, qx, qy, qz = nav[6], nav[7], nav[8], nav[9]
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


@njit(cache=True, inline="always")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, inline="always")
def guidance_step(t, nav, wp, legs, gp, gs, mode, cmd, g, tan_tilt, dt, sh_obs):
    """One guidance update → (vx_ref, vy_ref, ax_ff, ay_ff, z_ref, yaw_ref, event).

    The raw horizontal velocity reference of the phase (or the avoidance machine's command) first
    passes the collision shield (:func:`~sprayavoid.control.shield.shield_velocity`, when on)
    against the obstacle rows ``sh_obs`` (K, 3: x, y, radius + d_s). It is then shaped so that it
    changes no faster than the vehicle can accelerate at its tilt limit, a_max = g tan(θ_eff)
    (the braking the slowdown distance of Eq 17 assumes); the shaping slope is passed on as
    acceleration feed-forward. ``event``: 0 nothing, 1 a new leg started its alignment, 2 the
    mission is complete.
    """
    vx, vy, z_ref, yaw_ref, event = _raw_reference(t, nav, wp, legs, gp, gs, mode, cmd, g, tan_tilt, dt)
    if gs[GS_YAW_HOLD_ON] > 0.0:
        yaw_ref = gs[GS_YAW_HOLD]
        if int(gs[GS_PHASE]) == PH_ALIGN:
            # a turn in place waits: back slowly out of the discs of what is that close first
            vx, vy = retreat_velocity(nav[0], nav[1], sh_obs)
    limited = False
    kind = SH_NONE
    if gp[GP_SH_ON] > 0.0:
        gs[GS_SH_REQ_X], gs[GS_SH_REQ_Y] = vx, vy
        vx, vy, kind, row = shield_velocity(
            nav[0], nav[1], vx, vy, nav[3], nav[4], sh_obs, gp[GP_SH_LAG], gp[GP_SH_ACC_FRAC] * g * tan_tilt
        )
        if kind != SH_NONE:
            limited = True
            if gs[GS_SH_KIND] == SH_NONE:
                gs[GS_SH_EPISODES] += 1.0
            gs[GS_SH_TIME] += dt
        gs[GS_SH_KIND] = kind
        gs[GS_SH_ROW] = row
        gs[GS_SH_OUT_X], gs[GS_SH_OUT_Y] = vx, vy
    lim = gp[GP_SHAPE_FRAC] * g * tan_tilt * dt
    ox, oy = gs[GS_VX_REF], gs[GS_VY_REF]
    dx, dy = vx - ox, vy - oy
    hover = cmd[0] == 0.0 and cmd[1] == 0.0
    # the shield limited the request (a slide, or no safe motion: a hover): the reference changes
    # along the straight line to it, forward and lateral together, at any speed — the path the
    # shield's stop model assumes (the last branch). Braking along the last limiting row first
    # holds the velocity across that row meanwhile, and the vehicle goes on toward whatever lies
    # that way (measured, session 14: a full-tank vehicle back from a slide around a box kept
    # 0.7 m/s toward a pole for 2 s, its boom 1 cm from it; session 15, below 1 m/s, where that
    # priority had been left: a sidestep slid along one box while 0.8 m/s toward another was held
    # — the normal step even added to it — for 1.5 s, a rotor 2 cm from the box)
    if mode == MODE_VELOCITY and not hover and not limited:
        # heading frame, braking first: a component that slows down has priority over one that
        # speeds up — stopping a sidestep over speeding up along the leg (so a lateral stop
        # drifts as far as the identified, pure lateral, drift test), and stopping the forward
        # motion over starting a sidestep (the vehicle must not coast on toward the obstacle
        # while the sidestep takes the whole tilt); otherwise lateral first
        kk = int(gs[GS_LEG])
        c, sn = legs[kk, LT_COS], legs[kk, LT_SIN]
        df = dx * c + dy * sn
        dl = -dx * sn + dy * c
        of = ox * c + oy * sn
        fwd_brakes = abs(of + df) < abs(of) - 1e-9 and abs(of) > 1e-6
        ol = -ox * sn + oy * c
        lat_brakes = abs(ol + dl) < abs(ol) - 1e-9 and abs(ol) > 1e-6
        if fwd_brakes and not lat_brakes:
            df = -lim if df < -lim else (lim if df > lim else df)
            rest = math.sqrt(max(lim * lim - df * df, 0.0))
            dl = -rest if dl < -rest else (rest if dl > rest else dl)
        else:
            dl = -lim if dl < -lim else (lim if dl > lim else dl)
            rest = math.sqrt(max(lim * lim - dl * dl, 0.0))
            df = -rest if df < -rest else (rest if df > rest else df)
        dx, dy = df * c - dl * sn, df * sn + dl * c
    else:
        dn = math.sqrt(dx * dx + dy * dy)
        if dn > lim:
            dx *= lim / dn
            dy *= lim / dn
    gs[GS_VX_REF] = ox + dx
    gs[GS_VY_REF] = oy + dy
    # Two-degree-of-freedom tracking: the shaped slope is the acceleration feed-forward, and the
    # velocity feedback compares against a response model — the velocity the vehicle reaches
    # when its acceleration follows the feed-forward with the attitude loop's lag — instead of
    # the shaped reference itself. Otherwise the feedback adds to the feed-forward while the tilt
    # builds up and the speed overshoots at the end of every speed-up.
    ffx, ffy = dx / dt, dy / dt
    k = dt / gp[GP_MODEL_TAU]
    amx = gs[GS_AX_MOD] + (ffx - gs[GS_AX_MOD]) * k
    amy = gs[GS_AY_MOD] + (ffy - gs[GS_AY_MOD]) * k
    # flush the decaying tail to zero: subnormal numbers make every later operation ~100× slower
    gs[GS_AX_MOD] = amx if abs(amx) > 1e-200 else 0.0
    gs[GS_AY_MOD] = amy if abs(amy) > 1e-200 else 0.0
    gs[GS_VX_MOD] += gs[GS_AX_MOD] * dt
    gs[GS_VY_MOD] += gs[GS_AY_MOD] * dt
    return gs[GS_VX_MOD], gs[GS_VY_MOD], ffx, ffy, z_ref, yaw_ref, event


@njit(cache=True, inline="always")
def _raw_reference(t, nav, wp, legs, gp, gs, mode, cmd, g, tan_tilt, dt):
    """Unshaped references (vx, vy, z, yaw, event) of the current phase."""
    px, py, pz = nav[0], nav[1], nav[2]
    phase = int(gs[GS_PHASE])
    k = int(gs[GS_LEG])
    n_wp = wp.shape[0]
    event = EV_NONE
    if phase == PH_TAKEOFF:
        z1 = wp[1, 2]
        vx, vy = _hold(px, py, wp[1, 0], wp[1, 1], gp)
        if t >= gp[GP_HOLD] and abs(pz - z1) < gp[GP_Z_TOL]:
            if n_wp > 2:
                gs[GS_PHASE] = PH_ALIGN
                gs[GS_LEG] = 1
                event = EV_NEW_LEG
            else:
                gs[GS_PHASE] = PH_DONE
                event = EV_DONE
        return vx, vy, z1, _yaw(nav), event
    if phase == PH_DONE:
        vx, vy = _hold(px, py, wp[n_wp - 1, 0], wp[n_wp - 1, 1], gp)
        return vx, vy, wp[n_wp - 1, 2], _yaw(nav), 0
    lg = legs[k]
    ax, ay, az, ux, uy, L, psi = lg[LT_AX], lg[LT_AY], lg[LT_AZ], lg[LT_UX], lg[LT_UY], lg[LT_L], lg[LT_PSI]
    if phase == PH_ALIGN:
        tx, ty, final = ax, ay, True
        if gs[GS_TGT_ON] > 0.0:  # a via point of a planned join, or a moved leg start
            tx, ty, final = gs[GS_TGT_X], gs[GS_TGT_Y], gs[GS_TGT_FINAL] > 0.0
        vx, vy = _hold(px, py, tx, ty, gp)
        dpx, dpy = tx - px, ty - py
        yaw = psi
        if dpx * dpx + dpy * dpy > gp[GP_FACE_M] ** 2:
            # a long way to the leg start (an avoidance carried the vehicle past the leg's end, or
            # a planned join): face where it flies, so the radar looks ahead of the motion, and
            # fly only as fast as the heading already points that way (turn first)
            yaw = math.atan2(dpy, dpx)
            # full speed only once the travel direction is well inside the radar's field of view
            # (within FACE_FULL_RAD of the heading), none beyond FACE_NONE_RAD
            err = abs(_wrap(yaw - _yaw(nav)))
            f = (FACE_NONE_RAD - err) / (FACE_NONE_RAD - FACE_FULL_RAD)
            f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
            vx *= f
            vy *= f
        if (
            final and abs(_wrap(psi - _yaw(nav))) < gp[GP_YAW_TOL] and abs(nav[12]) < 0.1
            and dpx * dpx + dpy * dpy < gp[GP_POS_TOL] ** 2
        ):
            gs[GS_PHASE] = PH_TRACK
            gs[GS_VRAMP] = 0.0
            gs[GS_TGT_ON] = 0.0
        return vx, vy, az, yaw, 0
    # PH_TRACK
    rx, ry = px - ax, py - ay
    s = rx * ux + ry * uy
    e = -rx * uy + ry * ux
    frac = s / L if L > 0.0 else 1.0
    frac = 0.0 if frac < 0.0 else (1.0 if frac > 1.0 else frac)
    z_ref = az + frac * (wp[k + 1, 2] - az)
    v_along = nav[3] * ux + nav[4] * uy
    if mode == MODE_VELOCITY:
        gs[GS_PREV_MODE] = MODE_VELOCITY
        c, sn = lg[LT_COS], lg[LT_SIN]
        return cmd[0] * c - cmd[1] * sn, cmd[0] * sn + cmd[1] * c, z_ref, psi, 0
    if gs[GS_PREV_MODE] == MODE_VELOCITY:
        # back from an avoidance: resume the speed profile from the current speed
        gs[GS_VRAMP] = v_along if v_along > 0.0 else 0.0
        gs[GS_PREV_MODE] = MODE_GUIDE
    if s >= L:
        if k + 2 < n_wp:
            gs[GS_PHASE] = PH_ALIGN
            gs[GS_LEG] = k + 1
            event = EV_NEW_LEG
        else:
            gs[GS_PHASE] = PH_DONE
            gs[GS_DONE_T] = t
            event = EV_DONE
        vx, vy = _hold(px, py, wp[k + 1, 0], wp[k + 1, 1], gp)
        return vx, vy, wp[k + 1, 2], psi, event
    acc = gp[GP_ACC_FRAC] * g * tan_tilt
    # brake for the leg end early enough for the vehicle's response lag (it keeps its speed
    # for about GP_LAG before the braking tilt is reached)
    remaining = L - s - (v_along if v_along > 0.0 else 0.0) * gp[GP_LAG]
    if remaining < 0.0:
        remaining = 0.0
    v_end = gp[GP_V_END]
    v_prof = math.sqrt(v_end * v_end + 2.0 * acc * remaining)
    vd = gp[GP_SPEED]
    if v_prof > vd:
        v_prof = vd
    v_ramp = gs[GS_VRAMP] + acc * dt
    if v_ramp > v_prof:
        v_ramp = v_prof
    gs[GS_VRAMP] = v_ramp
    vc = -gp[GP_K_CROSS] * e
    vcm = gp[GP_V_CROSS]
    vc = -vcm if vc < -vcm else (vcm if vc > vcm else vc)
    return v_ramp * ux - vc * uy, v_ramp * uy + vc * ux, z_ref, psi, 0
