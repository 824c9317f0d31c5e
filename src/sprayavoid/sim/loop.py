"""The multi-rate closed loop of a mission, written down in one place.

Per outer tick (default 10 Hz, the sensors' rate): 1. read the navigation estimate (drone centre); 2. sample each sensor
whose time has come (radar S0 and lasers S1–S4, at their own rates), through the optional seeded noise/fault model;
3. in every phase of flight, update the obstacle memory (beyond the paper: confirmed radar and laser returns placed in the
   world with the navigation estimate, M-of-N radar confirmation, the 3-D threat rule, laser free-space carving;
   :mod:`sprayavoid.avoidance.memory`) and hand the collision shield its obstacle rows (keeping ``shield_clearance_fraction``
   · d_s, d_s from the obstacle the machine is avoiding: its own plan keeps d_s) and the faces its side lasers trace; at a
   leg's alignment, plan the join around what is remembered (:mod:`sprayavoid.mission.join`);
4. on a leg's track (or while an avoidance is under way), build the perception (the radar as the memory confirms it, before
   an avoidance without what lies past where the leg's flight stops, :mod:`sprayavoid.sim.leg_end`) and step the pure
   avoidance machine; its decision selects who commands the vehicle: mission guidance (q0) or the machine's heading-frame
   velocity command (q1–q10). Either way the shield limits the command inside the compiled core (500 Hz), in every phase;
5. log one row (the run log) and fly the compiled 1 kHz core (physics + guidance + shield + cascade) until the next tick;
6. check the body of the dense trajectory flown since the last tick against the obstacles; stop with a status: ``completed``,
   ``collision``, ``diverged``, ``blocked`` (a clean stop with a reason: no safe motion or no join for ``blocked_after_s``,
   or no progress along the leg, :mod:`sprayavoid.sim.watchdog`) or ``timeout``. Controllers never see the truth.

Beyond the paper (issue 11, :mod:`sprayavoid.sim.patch_phase`): the pump is stepped along the new dense-log rows (off below its
minimum speed, with delays) and the sprayed region grows; after the last leg, with ``mission.patch = "end"``, the patch route
over the missed pieces is appended and flown on (a leg the vehicle is held on, or makes no progress on, is given up — a
connection held short of its pass only ends there).

:class:`Simulator` is the loop step by step (``reset()``, ``step()``, the tick's ``observation`` and the policy's ``action``),
with a pluggable avoidance policy (:mod:`sprayavoid.sim.policy`; the paper's machine by default); :func:`simulate` flies it to
the end. Per tick, :meth:`Simulator.step` runs ``_sense`` (1–3), ``_act`` (4), ``_log`` and the flight (5), ``_check`` (6).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..avoidance.config import AvoidanceConfig
from ..control.guidance import (
    GS_LEG,
    GS_PHASE,
    GS_SH_KIND,
    GS_SH_OUT_X,
    GS_SH_OUT_Y,
    GS_SH_REQ_X,
    GS_SH_REQ_Y,
    GS_SH_ROW,
    GS_VX_REF,
    GS_VY_REF,
    LT_AX,
    LT_AY,
    LT_PSI,
    LT_UX,
    LT_UY,
    MODE_GUIDE,
    MODE_VELOCITY,
    PH_ALIGN,
    PH_TRACK,
)
from ..messages import LaserFrame, Perception, RadarFrame
from ..sensors.laser import Lasers
from ..sensors.radar import Radar
from ..vehicle.body import body_contact, body_model
from ..vehicle.params import Vehicle
from ..vehicle.quat import euler_scalar
from ..world.world import World
from .core import RC_DONE, RC_OK
from .flight import Flight
from .join_phase import JoinPhase
from .leg_end import leg_end_view
from .loop_config import (
    DIVERGED,
    EXTENT_REACH_M,
    FEED_ROWS,
    HELD_SPEED_MPS,
    MARGIN_RELAX_AFTER_S,
    MARGIN_RELAX_FOR_S,
    SHIELD_REACH_M,
    SHIELD_STATES,
    STATE_COLUMNS,
    TICK_COLUMNS,
    LoopSettings,
    body_bottom_m,
    obstacle_memory,
)
from .patch_phase import PatchPhase, SprayTracker
from .policy import AvoidancePolicy, Observation, PaperMachine, PolicyStep
from .result import RunResult, gather, goal_note, nearest_name
from .shield_input import FaceWalls, laser_confirmation, laser_walls, set_yaw_hold, shield_input, yaw_hold_reach_m
from .sprayer import Sprayer
from .watchdog import ProgressWatchdog

__all__ = ["TICK_COLUMNS", "LoopSettings", "Observation", "RunResult", "Simulator", "body_bottom_m", "simulate"]

class Simulator:
    """The closed loop of one mission, a tick (the sensors' period) at a time.

    ``policy`` decides the avoidance (default: the paper's machine with ``avoidance``); ``noise`` the optional sensor
    noise and faults. ``step()`` flies one tick and returns False once the flight has stopped (``status``, ``reason``);
    ``observation`` and ``action`` are the last tick's; ``result()`` gathers the logs.
    """

    def __init__(
        self, vehicle: Vehicle, world: World, avoidance: AvoidanceConfig, settings: LoopSettings, noise=None,
        policy: AvoidancePolicy | None = None,
    ):
        self.vehicle, self.world, self.avoidance, self.settings = vehicle, world, avoidance, settings
        self.noise = noise if noise is not None and noise.enabled else None
        self._policy_arg = policy
        self.scenario = None  # the scenario it flies, when built from one (sprayavoid.app.run.simulator)
        self.reset()

    def reset(self) -> None:
        """Back to the start of the mission: a new flight, fresh sensors, memory and policy."""
        vehicle, avoidance, settings = self.vehicle, self.avoidance, self.settings
        self.wall0 = time.perf_counter()
        self.rng = np.random.default_rng(settings.seed)
        self.flight = Flight(
            vehicle, settings.liquid_level, settings.waypoints, settings.speed_mps,
            dt=1.0 / settings.physics_hz, log_every=settings.log_every,
            max_time_s=settings.time_limit_s + 1.0, hold_s=settings.takeoff_hold_s, wind_mps=settings.wind_mps,
            shield=avoidance.enabled and avoidance.shield and avoidance.obstacle_memory,
            shield_lag_s=avoidance.shield_lag_s, shield_accel_fraction=avoidance.shield_accel_fraction,
        )
        self.radar = Radar(vehicle.sensors.radar)
        self.lasers = Lasers(vehicle.sensors.lasers, vehicle.frame.arm_length_m, vehicle.arm_angle_rad)
        self.body = body_model(vehicle)  # arms, rotor discs, tank, gear, boom (issue 15)
        self._radar_dt = 1.0 / vehicle.sensors.radar.rate_hz
        self._laser_dt = 1.0 / vehicle.sensors.lasers.rate_hz
        self.tick_dt = min(self._radar_dt, self._laser_dt)
        self.n_ticks = int(math.ceil(settings.time_limit_s / self.tick_dt))
        self.ticks_done = 0
        self._next_radar = self._next_laser = 0.0
        self.radar_frame: RadarFrame | None = None
        self.laser_frame: LaserFrame | None = None
        self.policy = self._policy_arg if self._policy_arg is not None else PaperMachine(avoidance)
        self.omem = obstacle_memory(vehicle, avoidance)
        self._mount_f = float(vehicle.sensors.radar.position_m[0])
        self._half_fov = math.radians(vehicle.sensors.radar.half_fov_horizontal_deg)
        self._radar_range = float(vehicle.sensors.radar.range_m)
        self.d_s = avoidance.safe_distance_m
        self._d_shield = avoidance.shield_clearance_fraction * self.d_s  # kept from what is remembered
        self._relaxed_until = -math.inf  # d_s only (no margin) until then, s (MARGIN_RELAX_AFTER_S)
        self._prev_laser, self._prev_pose = None, None  # the previous laser frame and pose (confirmation, carving)
        self._walls = None  # the last laser frame, its confirmed hits, beam origins and directions (world)
        self.faces = FaceWalls()  # the faces the side lasers trace (walls for the shield)
        self.join, self.held_s = JoinPhase(), 0.0
        self.watchdog = ProgressWatchdog()
        self.level = settings.liquid_level
        self.rows, self.transitions, self.shield_rows = [], [], []  # tick rows, machine transitions, shield interventions
        self.status, self.reason = "timeout", f"time limit {settings.time_limit_s:g} s reached"
        self.stopped, self._dense_checked = False, 0
        self.timing = [0.0, 0.0, 0.0]  # sensing, avoidance, physics, s
        self._last_pos: tuple[float, float] | None = None
        self._disc_keys = np.zeros(0, dtype=np.int64)
        # --- issue 11: the pump along the dense log, the live sprayed region and the patch phase
        self._fed_at = (-1, -1)  # (phase, leg) at the tracker's last feed
        self.tracker = SprayTracker(settings.sprayer or Sprayer("legs"), settings.swath_width_m, settings.spray_legs,
                                    len(settings.waypoints) - 2)
        self.patch = PatchPhase(settings.patch) if settings.patch is not None else None
        self.observation: Observation | None = None
        self.action: PolicyStep | None = None

    @property
    def t(self) -> float:
        """Simulated time, s."""
        return self.flight.t

    # --- one tick ------------------------------------------------------------------------
    def step(self) -> bool:
        """Fly one tick; False once the flight has stopped (then ``status`` and ``reason`` say why)."""
        if self.stopped or self.ticks_done >= self.n_ticks:
            self.stopped = True
            return False
        self.ticks_done += 1
        c0 = time.perf_counter()
        nav, leg, phase, heading = self._sense()
        c1 = time.perf_counter()
        cmd_f, cmd_l = self._act(nav, leg, phase, heading)
        c2 = time.perf_counter()
        self._log(nav, leg, phase, cmd_f, cmd_l)
        rc = self.flight.advance(self.tick_dt)
        c3 = time.perf_counter()
        t = self.timing
        t[0], t[1], t[2] = t[0] + c1 - c0, t[1] + c2 - c1, t[2] + c3 - c2
        self.stopped = self._check(rc, nav, leg) or self.ticks_done >= self.n_ticks
        return not self.stopped

    def _sense(self) -> tuple[np.ndarray, int, int, float]:
        """Steps 1–3: the navigation estimate, the sensors at their rates, the obstacle memory,
        the shield's rows and the join plan. Returns (nav, leg, phase, heading ψ, rad)."""
        flight, omem, t = self.flight, self.omem, self.flight.t
        nav, R = flight.nav_and_attitude()
        leg = int(flight.gs[GS_LEG])
        psi = float(flight.legs[leg, LT_PSI]) if leg >= 1 else None
        new_radar = new_laser = False
        if t + 1e-9 >= self._next_radar:
            self.radar_frame = self.radar.scan(self.world, nav[:3], R, t, rng=self.rng, noise=self.noise,
                                               heading_yaw_rad=psi)
            self._next_radar += self._radar_dt
            new_radar = True
        if t + 1e-9 >= self._next_laser:
            self.laser_frame = self.lasers.read(self.world, nav[:3], R, t, rng=self.rng, noise=self.noise)
            self._next_laser += self._laser_dt
            new_laser = True
        phase = int(flight.gs[GS_PHASE])
        heading = psi if psi is not None else math.atan2(R[1, 0], R[0, 0])
        if omem is None:
            return nav, leg, phase, heading
        if new_radar:
            omem.update_radar(self.radar_frame, nav[:3], heading, t, self.radar.kernel_rows(self.radar_frame))
        if new_laser and self.laser_frame is not None:
            moved = math.hypot(nav[3], nav[4]) * self._laser_dt
            confirmed, agreed = laser_confirmation(self.laser_frame, self._prev_laser, moved)
            self._walls = laser_walls(self.laser_frame, confirmed, nav, R, self.lasers)
            self.faces.update(t, self._walls, agreed)  # its side lasers' hits that agree trace faces
            if self._walls is not None and any(agreed):  # remembered only when two readings agree
                omem.update_lasers(self._walls[0], agreed, *self._walls[2:], t)
            if self._prev_pose is not None:  # what two readings in a row see through is free
                omem.carve_lasers(self.laser_frame, self._prev_laser, (nav, R), self._prev_pose,
                                  self.lasers.positions_body_m, self.lasers.directions_body)
            self._prev_laser, self._prev_pose = self.laser_frame, (nav, R)
        omem.expire(t, nav)
        # the 3-D rule at the lower of the current and the planned altitude (a climb may overshoot)
        omem.classify(min(float(nav[2]), float(flight.waypoints[min(leg + 1, len(flight.waypoints) - 1), 2])))
        if self.held_s >= MARGIN_RELAX_AFTER_S:
            self._relaxed_until = t + MARGIN_RELAX_FOR_S
        keep = self._d_shield if t >= self._relaxed_until else min(self.d_s, self._d_shield)
        # with the shield, only the rows that can matter before the next tick (it skips the others)
        shielded = self.avoidance.shield
        reach = min(flight.shield_reach_m(self.tick_dt), SHIELD_REACH_M) if shielded else math.inf
        discs, self._disc_keys, near = shield_input(omem, nav, keep, self.d_s, self.policy, self._walls, reach,
                                                    yaw_hold_reach_m(omem), self.faces)
        if shielded:
            flight.shield_obstacles = discs
            set_yaw_hold(flight.gs, nav, near)
        if self.avoidance.plan_joins and phase == PH_ALIGN and leg >= 1:
            rows = omem.shield_obstacles(nav[:3], SHIELD_REACH_M, self.d_s, blobs=True)[0]
            self.join.update(flight, leg, nav, rows)
        return nav, leg, phase, heading

    def _machine_radar(self, nav: np.ndarray, leg: int, heading: float) -> RadarFrame | None:
        """The radar frame the policy sees, on the ticks it runs: the scan as the memory confirms it, before an avoidance
        without what lies past where the leg's (or the patch pass's) flight stops (:mod:`sprayavoid.sim.leg_end`)."""
        omem, frame = self.omem, self.radar_frame
        if omem is not None:
            frame = omem.machine_frame(frame, nav[:3], heading, self._mount_f, self._half_fov, self._radar_range)
        if self.policy.engaged:
            return frame
        if self.patch is not None and self.patch.is_patch_leg(leg):
            return self.patch.pass_view(frame, self.flight, leg, nav, self._mount_f, self.d_s)
        if self.avoidance.leg_end_view:
            return leg_end_view(frame, self.flight, leg, nav, self._mount_f, self._d_shield + self.d_s)
        return frame

    def _act(self, nav: np.ndarray, leg: int, phase: int, heading: float) -> tuple[float, float]:
        """Step 4: the policy on spray legs (and while engaged) selects who commands the vehicle.
        Returns the heading-frame command (forward, lateral) for the log, m/s."""
        flight, avoidance, t = self.flight, self.avoidance, self.flight.t
        cmd_f = cmd_l = float("nan")
        if leg >= 1:
            lg = flight.legs[leg]
            ux, uy, psi = lg[LT_UX], lg[LT_UY], lg[LT_PSI]
            cross = -(nav[0] - lg[LT_AX]) * uy + (nav[1] - lg[LT_AY]) * ux
            v_along = nav[3] * ux + nav[4] * uy
            v_lat = -nav[3] * uy + nav[4] * ux
        else:
            ux, uy, psi, cross, v_along, v_lat = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
        # a patch connection is flown like a join between lines: the policy idles (issue 11)
        connecting = self.patch is not None and self.patch.is_connection(leg)
        perception = None
        self.action = None
        if avoidance.enabled and ((phase == PH_TRACK and not connecting) or self.policy.engaged):
            omem = self.omem
            remembered = (omem.extents(nav[:3], psi, self.vehicle.frame.arm_length_m, EXTENT_REACH_M)
                          if omem is not None else ())
            perception = Perception(t, self._machine_radar(nav, leg, heading), self.laser_frame, v_along, self.level,
                                    self.settings.speed_mps, cross, v_lat, remembered, self.held_s)
            self.action = action = self.policy.act(perception)
            if action.transition is not None:
                self.transitions.append(action.transition)
            if action.command is None:
                flight.mode = MODE_GUIDE
            else:
                flight.mode = MODE_VELOCITY
                flight.cmd[0] = action.command.forward_mps
                flight.cmd[1] = action.command.lateral_mps
                cmd_f, cmd_l = action.command.forward_mps, action.command.lateral_mps
        else:
            flight.mode = MODE_GUIDE
        self.observation = Observation(t, nav, phase, leg, perception)
        if flight.mode == MODE_GUIDE:
            vxr, vyr = flight.gs[GS_VX_REF], flight.gs[GS_VY_REF]
            cmd_f = vxr * math.cos(psi) + vyr * math.sin(psi)
            cmd_l = -vxr * math.sin(psi) + vyr * math.cos(psi)
        return cmd_f, cmd_l

    def _log(self, nav: np.ndarray, leg: int, phase: int, cmd_f: float, cmd_l: float) -> None:
        """Step 5, first half: the tick log's row, the shield's intervention row, the tank drain (if the scenario has one)."""
        flight, omem, tracker, settings, t = self.flight, self.omem, self.tracker, self.settings, self.flight.t
        spraying = tracker.command(phase, leg)
        gs = flight.gs
        sh_kind, sh_row = int(gs[GS_SH_KIND]), int(gs[GS_SH_ROW])
        keys = self._disc_keys
        sh_key = int(keys[sh_row]) if (omem is not None and sh_kind and 0 <= sh_row < len(keys)) else -99
        if settings.tick_log:
            nt = self.radar_frame.nearest() if self.radar_frame is not None else None
            e = euler_scalar(*(nv := nav.tolist())[6:10])  # Python floats: cheaper than numpy scalars
            av, lf = self.policy.avoided(), self.laser_frame
            self.rows.append((
                t, nv[0], nv[1], nv[2], nv[3], nv[4], nv[5],
                math.degrees(e[0]), math.degrees(e[1]), math.degrees(e[2]), self.policy.state, cmd_f, cmd_l,
                nt.range_m if nt else math.nan, math.degrees(nt.azimuth_rad) if nt else math.nan,
                nt.lateral_m if nt else math.nan, nt.forward_m if nt else math.nan,
                lf.d1_m, lf.d2_m, lf.d3_m, lf.d4_m,
                self.level, spraying, leg,
                *(av if av is not None else (math.nan, math.nan, math.nan, -1)),
                SHIELD_STATES[sh_kind], sh_key, gs[GS_SH_REQ_X], gs[GS_SH_REQ_Y], gs[GS_SH_OUT_X], gs[GS_SH_OUT_Y],
                omem.n if omem is not None else 0, len(omem.threat_keys()) if omem is not None else 0,
                tracker.sprayer.on, self.patch is not None and self.patch.is_patch_leg(leg),
            ))  # fmt: skip
        else:  # a batch run that keeps no run log: the time and the machine's state (what the summary reads)
            self.rows.append((t, self.policy.state))
        if sh_kind:
            self.shield_rows.append(
                (t, SHIELD_STATES[sh_kind], sh_key, gs[GS_SH_REQ_X], gs[GS_SH_REQ_Y], gs[GS_SH_OUT_X], gs[GS_SH_OUT_Y])
            )
        pump_on = tracker.sprayer.on if settings.swath_width_m > 0.0 else spraying  # the pump, not the command
        last = self._last_pos
        if pump_on and last is not None and self.level > 0.0 and settings.drains:
            dist = float(np.hypot(nav[0] - last[0], nav[1] - last[1]))
            self.level = settings.level_after(self.level, dist, self.tick_dt, self.vehicle.tank.capacity_kg)
            flight.set_level(self.level)
        self._last_pos = (float(nav[0]), float(nav[1]))

    def _check(self, rc: int, nav: np.ndarray, leg: int) -> bool:
        """Step 6: the sprayer along the new rows, the body against the obstacles, and the stop
        conditions. True when the flight stops here (``status`` and ``reason`` set)."""
        flight, world, avoidance, settings = self.flight, self.world, self.avoidance, self.settings
        dense = flight.log_array()
        now_at = (int(flight.gs[GS_PHASE]), int(flight.gs[GS_LEG]))
        tracker = self.tracker
        if settings.swath_width_m > 0.0 and (rc != RC_OK or now_at != self._fed_at or len(dense) - tracker.fed >= FEED_ROWS):
            # the sprayer and the live sprayed region follow the log in batches (a pump that
            # follows the legs changes only with them; a speed rule's state lags ≤ FEED_ROWS rows)
            tracker.feed(dense)
            self._fed_at = now_at
        start, self._dense_checked = self._dense_checked, len(dense)
        hit = body_contact(dense[start:], self.body, *world.packed)
        if hit is not None:
            self.status, self.reason = "collision", (
                f"the {hit.part} touched obstacle {world.obstacles[hit.obstacle].name or hit.obstacle!r} "
                f"at t = {dense[start + hit.row, 0]:.2f} s"
            )
            return True
        if rc in DIVERGED:
            self.status, self.reason = "diverged", DIVERGED[rc]
            return True
        if rc == RC_DONE and self.patch is not None and self.patch.start(flight, tracker):
            return False  # the lines are done: the patch route was appended, fly on
        if rc == RC_DONE:
            self.status, self.reason = "completed", "all legs flown"
            self.reason += self.join.note() + goal_note(world, settings.waypoints[-1], flight.nav(), self.d_s)
            return True
        held = int(flight.gs[GS_SH_KIND]) != 0 and math.hypot(nav[3], nav[4]) < HELD_SPEED_MPS
        self.held_s = self.held_s + self.tick_dt if held else 0.0
        stuck = self.held_s >= avoidance.blocked_after_s or self.join.no_path_s >= avoidance.blocked_after_s
        stalled = not stuck and self.watchdog.stalled(flight.t, leg, flight.legs[leg], nav)
        patch = self.patch
        ends = patch is not None and not self.policy.engaged and patch.end_held_connection(flight, leg, self.held_s, self.join)
        if ends or ((stuck or stalled) and ((patch is not None and patch.skip_leg(flight, leg)) or (stuck and (
                not self.policy.engaged and self.join.give_up_leg_end(flight, leg, flight.shield_obstacles))))):
            self.held_s = self.join.no_path_s = 0.0  # a leg (end) the vehicle cannot reach is given up
            return False
        if stuck or stalled:
            why = "no obstacle-free join to the next leg" if self.join.no_path_s >= avoidance.blocked_after_s else (
                "the collision shield found no safe motion")
            why, wait = (why, avoidance.blocked_after_s) if stuck else ("no progress along the leg", self.watchdog.stall_after_s)
            self.status = "blocked"
            self.reason = f"{why} for {wait:g} s at t = {flight.t:.1f} s, leg {leg}, near {nearest_name(world, nav[:3])}"
            return True
        return False

    def fly(self, progress: Callable[[float, float, str], None] | None = None) -> None:
        """Step until the flight stops; ``progress(t, t_max, state)`` after every tick that goes on."""
        while self.step():
            if progress is not None:
                progress(self.t, self.settings.time_limit_s, self.policy.state)

    # --- the end -------------------------------------------------------------------------
    def result(self) -> RunResult:
        """The logs of the flight so far (metrics are computed separately)."""
        return gather(self, TICK_COLUMNS if self.settings.tick_log else STATE_COLUMNS)


def simulate(vehicle: Vehicle, world: World, avoidance: AvoidanceConfig, settings: LoopSettings, noise=None,
             progress: Callable[[float, float, str], None] | None = None, policy: AvoidancePolicy | None = None) -> RunResult:
    """Fly one mission in closed loop and return its logs (metrics are computed separately)."""
    sim = Simulator(vehicle, world, avoidance, settings, noise=noise, policy=policy)
    sim.fly(progress)
    return sim.result()
