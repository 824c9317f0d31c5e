"""A flying vehicle: the arrays of the compiled core bundled with a small Python API.

:class:`Flight` owns the plant state, the controller memory, the guidance state and the dense
log, and advances them with :func:`sprayavoid.sim.core.fly`. It is used by the mission loop,
by system identification (drift tests) and by the tests and benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.cascade import C_G, C_TAN_TILT, N_CTRL_STATE, controller_model
from ..control.guidance import (
    GP_SH_ACC_FRAC,
    GP_SH_LAG,
    GS_LEG,
    GS_PHASE,
    MODE_GUIDE,
    PH_TRACK,
    guidance_params,
    leg_table,
    new_guidance_state,
)
from ..control.shield import reach_bound_m
from ..vehicle.dynamics import hover_state, plant_params
from ..vehicle.params import Vehicle
from ..vehicle.rotors import mixer_matrix
from .core import LOG_COLUMNS, N_LOG, N_NAV, RC_DONE, RC_EVENT, RC_OK, estimate, fly_steps, navigation

#: dense-log rows allocated at the start (60 s at the default 200 Hz); the log doubles as needed
LOG_START_ROWS = 12_000


@dataclass
class Flight:
    """Compiled-loop state of one vehicle flying a waypoint list.

    Parameters
    ----------
    vehicle: the vehicle
    level: liquid level P_LQ ∈ [0, 1]
    waypoints: (N ≥ 2, 3) world ENU; wp[0] → wp[1] is the takeoff climb
    speed_mps: mission speed v_D
    dt: physics step, s (default 1 kHz)
    log_every: keep one dense-log row every this many physics steps
    max_time_s: longest flight the dense log may hold, s; the log grows with the flight (it
        starts with :data:`LOG_START_ROWS` rows and doubles), so memory follows the time flown,
        not this limit
    shield, shield_lag_s, shield_accel_fraction: the collision shield (on/off, the response lag
        t_r of its stop model, s, and its braking acceleration as a fraction of g tan θ_max); its
        obstacles are :attr:`shield_obstacles`, set by the caller between advances
    """

    vehicle: Vehicle
    level: float
    waypoints: np.ndarray
    speed_mps: float
    dt: float = 1e-3
    log_every: int = 5
    max_time_s: float = 600.0
    hold_s: float = 5.0
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    external_force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shield: bool = False
    shield_lag_s: float = 0.3
    shield_accel_fraction: float = 1.0
    t: float = 0.0
    step: int = 0
    status_code: int = RC_OK
    x: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.waypoints = np.ascontiguousarray(self.waypoints, dtype=float)
        self.legs = np.ascontiguousarray(leg_table(self.waypoints))
        v = self.vehicle
        self.plant = plant_params(v, self.level, self.wind_mps, self.external_force_n)
        self.model = controller_model(v, self.level)
        self.mixer = np.ascontiguousarray(mixer_matrix(v.frame.arm_length_m, v.arm_angle_rad, v.rotors.drag_torque_ratio_m))
        self.gains = v.control.as_array()
        wp = self.waypoints
        yaw0 = math.atan2(wp[2, 1] - wp[1, 1], wp[2, 0] - wp[1, 0]) if len(wp) > 2 else 0.0
        self.x = hover_state(self.plant, tuple(wp[0]), yaw0)
        self.ctrl_mem = np.zeros(N_CTRL_STATE)
        self.gp = guidance_params(
            self.speed_mps, hold_s=self.hold_s, shield=self.shield, shield_lag_s=self.shield_lag_s,
            shield_accel_fraction=self.shield_accel_fraction,
        )
        self.gs = new_guidance_state()
        self.cmd = np.zeros(2)
        self.mode = MODE_GUIDE
        self._log_cap = int(self.max_time_s / (self.dt * self.log_every)) + 2
        self.log = np.empty((min(LOG_START_ROWS, self._log_cap), N_LOG))  # rows past log_row: unread
        self.log_row = 0
        self._nav = np.zeros(N_NAV)
        self._u = np.zeros(4)
        self.shield_obstacles = np.zeros((0, 3))  # (K, 3): x, y, radius + d_s, m (the collision shield's)

    # ------------------------------------------------------------------------------------
    def set_level(self, level: float) -> None:
        """Change the liquid level (tank drain): plant and controller model follow.

        The drone centre's position and velocity are kept (the sprayed liquid leaves with the
        vehicle's velocity), so the CoM state is moved to the new CoM.
        """
        centre = self.nav()[:3].copy()
        self.level = level
        self.plant[:] = plant_params(self.vehicle, level, self.wind_mps, self.external_force_n)
        self.model[:] = controller_model(self.vehicle, level)
        q = self.x[6:10]
        bz = np.array([2 * (q[1] * q[3] + q[0] * q[2]), 2 * (q[2] * q[3] - q[0] * q[1]), 1 - 2 * (q[1] ** 2 + q[2] ** 2)])
        self.x[0:3] = centre + self.plant[5] * bz

    def shield_reach_m(self, horizon_s: float) -> float:
        """Distance beyond which no obstacle row can matter to the shield in the next
        ``horizon_s`` (:func:`~sprayavoid.control.shield.reach_bound_m` at the larger of the
        mission speed and the current speed, and the shield's braking at this level), m."""
        nav, gp, model = self._nav, self.gp, self.model
        speed = max(self.speed_mps, math.hypot(float(nav[3]), float(nav[4])))
        a = float(gp[GP_SH_ACC_FRAC]) * float(model[C_G]) * float(model[C_TAN_TILT])
        if not a > 0.0:
            return math.inf
        return reach_bound_m(speed, float(gp[GP_SH_LAG]), a, horizon_s)

    def nav(self) -> np.ndarray:
        """Navigation estimate [x, y, z, vx, vy, vz, qw, qx, qy, qz, p, q, r] of the drone centre."""
        navigation(self.x, self.plant[5], self._nav)
        return self._nav.copy()

    def nav_and_attitude(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`nav` and its attitude as the rotation matrix body → world (3, 3), in one compiled call."""
        return estimate(self.x, self.plant[5], self._nav)

    def start_track(self, leg: int = 1) -> None:
        """Skip takeoff and alignment: put guidance in the track phase of ``leg`` (tests, sysid)."""
        self.gs[GS_PHASE] = PH_TRACK
        self.gs[GS_LEG] = leg

    def advance(self, seconds: float, stop_on_event: bool = False) -> int:
        """Fly for ``seconds`` (rounded to whole physics steps); returns the last return code.

        Stops early on mission completion or divergence; leg changes (``RC_EVENT``) are passed
        through when ``stop_on_event`` is set, otherwise flight continues.
        """
        remaining = int(round(seconds / self.dt))
        self._reserve(remaining // self.log_every + 2)
        rc = RC_OK
        while remaining > 0:
            # fly_steps takes the fields of FlightArrays and FlightStep in order (core.fly): built
            # here as plain arguments, not the two named tuples, at every 10 Hz tick
            rc, done, self.log_row = fly_steps(
                self.x, self.plant, self.model, self.mixer, self.gains, self.ctrl_mem, self.waypoints, self.legs,
                self.gp, self.gs, self.cmd, self.log, self._nav, self._u, self.shield_obstacles,
                int(self.mode), float(self.t), remaining, float(self.dt), self.log_row, self.log_every, self.step,
            )
            self.step += done
            self.t = self.step * self.dt
            remaining -= done
            if rc == RC_EVENT:
                if stop_on_event:
                    break
                continue
            if rc != RC_OK:
                self.status_code = rc
                break
        return rc

    def _reserve(self, rows: int) -> None:
        """Room for ``rows`` more dense-log rows (doubling, up to the capacity of max_time_s)."""
        need = min(self.log_row + rows, self._log_cap)
        if need <= len(self.log):
            return
        # rows past log_row are never read (log_array); only the written ones are copied
        grown = np.empty((min(max(need, 2 * len(self.log)), self._log_cap), N_LOG))
        grown[: self.log_row] = self.log[: self.log_row]
        self.log = grown

    @property
    def done(self) -> bool:
        return self.status_code == RC_DONE

    def log_array(self) -> np.ndarray:
        """The dense log rows written so far (columns ``LOG_COLUMNS``)."""
        return self.log[: self.log_row]

    @staticmethod
    def log_columns() -> tuple[str, ...]:
        return LOG_COLUMNS
