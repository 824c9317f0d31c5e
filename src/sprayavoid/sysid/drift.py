"""The drift test of docs/method.md §7 in the real compiled closed loop (the one missions fly).

Drift distance d_DR(v, P_LQ): the vehicle flies steadily sideways at fixed heading at speed v
and liquid level P_LQ (avoidance-style velocity command, ``MODE_VELOCITY``), then receives a
stop command (0, 0); the drift is the lateral distance travelled from the command until the
horizontal speed first drops below a threshold (default 0.05 m/s). The stop instant is
interpolated linearly between log rows (1 ms apart), so results do not jump with the step.

:func:`drift_test` is the identification experiment; :func:`sidestep_test` flies the
avoidance manoeuvre itself (from hover, a lateral command for a while, then stop) and measures
the same quantity, for closed-loop checks of an identified profile.

>>> from sprayavoid.vehicle.params import default_vehicle
>>> r = drift_test(default_vehicle(), 0.0, 1.0)
>>> r.status is DriftStatus.OK, 0.1 < r.drift_m < 1.0, r.stop_time_s < 2.0
(True, True, True)
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from ..config import StrictModel
from ..control.guidance import MODE_VELOCITY
from ..sim.core import LOG_COLUMNS, RC_OK
from ..sim.flight import Flight
from ..vehicle.params import Vehicle

_COL_T = LOG_COLUMNS.index("t")
_COL_X, _COL_Y = LOG_COLUMNS.index("x"), LOG_COLUMNS.index("y")
_COL_VX, _COL_VY = LOG_COLUMNS.index("vx"), LOG_COLUMNS.index("vy")

_LEG_LENGTH_M = 5000.0  # the drift test flies at heading 0 on a long east leg
_CHUNK_S = 0.25  # settle / stop checks are made every this many simulated seconds


class DriftSettings(StrictModel):
    """Settings of the drift test (stored in a profile's ``[drift_test]`` table)."""

    stop_threshold_mps: float = Field(0.05, gt=0.0, le=1.0, description="speed below which the vehicle has stopped, m/s")
    altitude_m: float = Field(3.0, gt=0.5, le=100.0, description="flight altitude of the test, m")
    settle_min_s: float = Field(3.0, ge=0.0, le=120.0, description="minimum time of steady flight before the stop command, s")
    settle_max_s: float = Field(30.0, gt=0.0, le=300.0, description="give up reaching a steady speed after this, s")
    settle_tolerance: float = Field(0.02, gt=0.0, le=0.5, description="steady when |v_lat − v| ≤ this fraction of v ...")
    settle_tolerance_mps: float = Field(0.01, gt=0.0, le=0.5, description="... or this absolute speed, whichever is larger, m/s")
    stop_max_s: float = Field(30.0, gt=0.0, le=300.0, description="give up waiting for the stop after this, s")
    dt_s: float = Field(1e-3, gt=0.0, le=0.01, description="physics step, s (1 kHz as missions)")


class DriftStatus(enum.Enum):
    """Why a drift test ended (STYLE: results carry their own reason for stopping)."""

    OK = "ok"
    NOT_SETTLED = "not_settled"  # never reached a steady speed within settle_max_s (drift still measured)
    NO_STOP = "no_stop"  # never slowed below the threshold within stop_max_s
    DIVERGED = "diverged"  # the simulation stopped (NaN, ground, runaway attitude)


@dataclass(frozen=True)
class DriftResult:
    """One drift test.

    Attributes
    ----------
    level: liquid level P_LQ
    speed_mps: commanded lateral speed v, m/s
    drift_m: lateral distance from the stop command to the stop, m (NaN unless it stopped)
    stop_time_s: time from the stop command to the stop, s (NaN unless it stopped)
    steady_speed_mps: lateral speed when the stop command was given, m/s
    settle_time_s: time of lateral flight before the stop command, s
    overshoot_m: largest lateral excursion beyond the stop point after stopping (within the
        observation window), m
    status: :class:`DriftStatus`
    """

    level: float
    speed_mps: float
    drift_m: float
    stop_time_s: float
    steady_speed_mps: float
    settle_time_s: float
    overshoot_m: float
    status: DriftStatus

    @property
    def ok(self) -> bool:
        return self.status is DriftStatus.OK


def _flight(vehicle: Vehicle, level: float, settings: DriftSettings, seconds: float) -> Flight:
    z = settings.altitude_m
    wp = np.array([[0.0, 0.0, z], [0.0, 0.0, z], [_LEG_LENGTH_M, 0.0, z]])
    f = Flight(vehicle, level, wp, 1.0, dt=settings.dt_s, log_every=1, max_time_s=seconds + 1.0)
    f.start_track(1)  # heading 0 (east) from the first step: lateral = world y
    f.mode = MODE_VELOCITY
    return f


def _stop_crossing(log: np.ndarray, threshold: float) -> int | None:
    """Index of the first log row whose horizontal speed is below ``threshold`` (None if none)."""
    below = np.flatnonzero(np.hypot(log[:, _COL_VX], log[:, _COL_VY]) < threshold)
    return int(below[0]) if below.size else None


def _measure_stop(
    f: Flight, side: float, settings: DriftSettings, level: float, speed: float, settle_s: float, status: DriftStatus
) -> DriftResult:
    """Give the stop command now and measure the drift until the speed is below the threshold."""
    nav = f.nav()
    y0, v0, t0 = nav[1], nav[4], f.t
    r0 = f.log_row
    # the state at the command instant is the first point of the observed window
    pre = np.array([[t0, nav[0], nav[1], nav[2], nav[3], nav[4]]])
    f.cmd[:] = (0.0, 0.0)
    thr = settings.stop_threshold_mps
    elapsed = 0.0
    idx = None
    rc = RC_OK
    while elapsed < settings.stop_max_s:
        rc = f.advance(_CHUNK_S)
        elapsed += _CHUNK_S
        if rc != RC_OK:
            break
        idx = _stop_crossing(f.log[r0 : f.log_row], thr)
        if idx is not None:
            break
    if rc != RC_OK:
        return DriftResult(level, speed, math.nan, math.nan, side * v0, settle_s, math.nan, DriftStatus.DIVERGED)
    if idx is None:
        return DriftResult(level, speed, math.nan, math.nan, side * v0, settle_s, math.nan, DriftStatus.NO_STOP)
    # observe a little longer for the overshoot beyond the stop point
    f.advance(1.0)
    log = f.log[r0 : f.log_row]
    t = np.concatenate([pre[:, 0], log[:, _COL_T]])
    y = side * (np.concatenate([pre[:, 2], log[:, _COL_Y]]) - y0)
    sp = np.concatenate([np.hypot(pre[:, 4], pre[:, 5]), np.hypot(log[:, _COL_VX], log[:, _COL_VY])])
    j = int(np.flatnonzero(sp < thr)[0])  # index in the window that starts at the command instant
    if j == 0:
        drift, t_stop = 0.0, 0.0
    else:
        frac = (sp[j - 1] - thr) / (sp[j - 1] - sp[j])
        drift = y[j - 1] + frac * (y[j] - y[j - 1])
        t_stop = t[j - 1] + frac * (t[j] - t[j - 1]) - t0
    overshoot = max(0.0, float(np.max(y[j:])) - drift)
    return DriftResult(level, speed, float(drift), float(t_stop), float(side * v0), settle_s, overshoot, status)


def drift_test(
    vehicle: Vehicle, level: float, speed_mps: float, settings: DriftSettings | None = None, side: float = 1.0
) -> DriftResult:
    """Drift after a stop command from steady lateral flight (docs/method.md §7), in the real closed loop.

    Parameters
    ----------
    vehicle: the vehicle (its gains are what is measured)
    level: liquid level P_LQ ∈ [0, 1]
    speed_mps: steady lateral speed v > 0 before the stop, m/s
    settings: test settings (defaults: threshold 0.05 m/s, 3 m altitude, 1 kHz)
    side: +1 flies left (body +y), −1 right; the drift is reported positive either way

    The vehicle first flies sideways for at least ``settle_min_s`` and until its lateral speed is
    within ``max(settle_tolerance · v, settle_tolerance_mps)`` of v (else status
    ``NOT_SETTLED`` after ``settle_max_s``), then the stop command is given.
    """
    s = settings or DriftSettings()
    f = _flight(vehicle, level, s, s.settle_max_s + s.stop_max_s + 2.0)
    f.cmd[:] = (0.0, side * speed_mps)
    tol = max(s.settle_tolerance * speed_mps, s.settle_tolerance_mps)
    rc = f.advance(s.settle_min_s) if s.settle_min_s > 0.0 else RC_OK
    status = DriftStatus.OK
    while rc == RC_OK:
        if abs(side * f.nav()[4] - speed_mps) <= tol:
            break
        if f.t >= s.settle_max_s - 1e-9:
            status = DriftStatus.NOT_SETTLED
            break
        rc = f.advance(_CHUNK_S)
    if rc != RC_OK:
        return DriftResult(level, speed_mps, math.nan, math.nan, math.nan, f.t, math.nan, DriftStatus.DIVERGED)
    return _measure_stop(f, side, s, level, speed_mps, f.t, status)


def sidestep_test(
    vehicle: Vehicle,
    level: float,
    speed_mps: float,
    duration_s: float,
    settings: DriftSettings | None = None,
    side: float = -1.0,
) -> DriftResult:
    """Drift of an avoidance sidestep: from hover, command (0, side · v) for ``duration_s``, then stop.

    This is what the avoidance machine does in q3/q4 → q5 (default: a right sidestep, side = −1),
    so it checks an identified v_A on the manoeuvre itself rather than on the identification
    experiment. ``status`` is ``NOT_SETTLED`` when the lateral speed at the stop command was not
    within the settle tolerance of v.
    """
    s = settings or DriftSettings()
    f = _flight(vehicle, level, s, duration_s + s.stop_max_s + 2.0)
    f.cmd[:] = (0.0, side * speed_mps)
    rc = f.advance(duration_s)
    if rc != RC_OK:
        return DriftResult(level, speed_mps, math.nan, math.nan, math.nan, f.t, math.nan, DriftStatus.DIVERGED)
    tol = max(s.settle_tolerance * speed_mps, s.settle_tolerance_mps)
    status = DriftStatus.OK if abs(side * f.nav()[4] - speed_mps) <= tol else DriftStatus.NOT_SETTLED
    return _measure_stop(f, side, s, level, speed_mps, f.t, status)
