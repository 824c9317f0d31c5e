"""The multi-rate closed loop of a mission, written down in one place.

Per outer tick (default 10 Hz, the sensors' rate):

1. read the navigation estimate (drone centre) of the flying vehicle;
2. sample each sensor whose time has come (radar S0 and lasers S1–S4, at their own rates),
   through the optional seeded noise/fault model;
3. in every phase of flight, update the obstacle memory (beyond the paper: confirmed radar and
   laser returns placed in the world with the navigation estimate, M-of-N radar confirmation,
   the 3-D threat rule; :mod:`sprayavoid.avoidance.memory`) and hand the collision shield its
   obstacle rows; at a leg's alignment, plan the join around what is remembered
   (:mod:`sprayavoid.mission.join`);
4. if the vehicle is on a spray leg (or an avoidance is under way), build the perception (the
   radar as the memory confirms it) and step the pure avoidance machine; its decision selects
   who commands the vehicle: mission guidance (q0) or the machine's heading-frame velocity
   command (q1–q10). Either way the shield limits the command inside the compiled core, at the
   guidance rate (500 Hz), in every phase;
5. log one row (the run log) and fly the compiled 1 kHz core (physics + guidance + shield +
   cascade) until the next tick;
6. check the body of the dense trajectory flown since the last tick against the obstacles;
   stop with a status: ``completed``, ``collision``, ``diverged``, ``blocked`` (the shield
   found no safe motion for ``blocked_after_s``, a clean stop with a reason) or ``timeout``.

Beyond the paper (issue 11, :mod:`sprayavoid.sim.patch_phase`): after each tick the sprayer's
pump is stepped along the new dense-log rows (pump off below its minimum speed, with delays) and
the sprayed region grows; when the mission's last leg is done and ``mission.patch = "end"``, the
patch route over the missed pieces is appended to the flight and flown on (a patch leg the vehicle
is held on is given up, not the mission). The tick log's ``pump`` and ``patch`` columns record it.

The loop is bounded by the scenario's time limit (no ``while True``). Controllers only see the
navigation estimate and the sensor frames, never the world's truth.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..avoidance.config import AvoidanceConfig
from ..avoidance.machine import initial_memory, step
from ..avoidance.memory import MemoryConfig, ObstacleMemory
from ..control.guidance import (
    GS_LEG,
    GS_PHASE,
    GS_SH_EPISODES,
    GS_SH_KIND,
    GS_SH_OUT_X,
    GS_SH_OUT_Y,
    GS_SH_REQ_X,
    GS_SH_REQ_Y,
    GS_SH_ROW,
    GS_SH_TIME,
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
from ..control.shield import rows_within
from ..messages import LaserFrame, Perception, RadarFrame
from ..sensors.laser import Lasers
from ..sensors.radar import Radar
from ..vehicle.body import body_contact, body_model
from ..vehicle.params import Vehicle
from ..vehicle.quat import euler_scalar, quat_to_matrix
from ..world.world import World
from .core import L_LEG, RC_ATTITUDE, RC_DONE, RC_GROUND, RC_NAN, RC_OK
from .flight import Flight
from .join_phase import JoinPhase
from .patch_phase import PatchPhase, PatchSettings, SprayTracker
from .sprayer import Sprayer

TICK_COLUMNS = (
    "t", "x", "y", "z", "vx", "vy", "vz", "roll_deg", "pitch_deg", "yaw_deg", "state",
    "cmd_forward_mps", "cmd_lateral_mps", "d0_m", "phi_deg", "d_b_m", "d_c_m",
    "d1_m", "d2_m", "d3_m", "d4_m", "liquid_level", "spraying", "leg",
    "avoided_forward_m", "avoided_lateral_m", "avoided_far_m", "avoided_id",
    "shield", "shield_obstacle", "shield_req_vx", "shield_req_vy", "shield_out_vx", "shield_out_vy",
    "memory_points", "memory_threats", "pump", "patch",
)
#: shield column values: none, slide (the component toward an obstacle removed), hover
SHIELD_STATES = ("none", "slide", "hover")
#: reach of the shield's obstacle rows around the vehicle, m (beyond any stop at 30 m/s... the
#: stop distance at the mission speed is far shorter; rows farther away cannot matter)
SHIELD_REACH_M = 25.0
#: the machine is told the remembered extents of obstacles this far ahead and aside, m
EXTENT_REACH_M = 15.0
#: the vehicle counts as held still by the shield below this horizontal speed, m/s
HELD_SPEED_MPS = 0.2
#: the spray tracker is fed at least every this many dense-log rows (and at every phase or leg change)
FEED_ROWS = 100

DIVERGED = {RC_NAN: "NaN in the state", RC_GROUND: "hit the ground", RC_ATTITUDE: "runaway attitude (tilt > 80°)"}


@dataclass(frozen=True)
class LoopSettings:
    """Everything the loop needs besides the vehicle, the world and the avoidance config."""

    waypoints: np.ndarray
    speed_mps: float
    liquid_level: float
    time_limit_s: float
    takeoff_hold_s: float = 5.0
    seed: int = 0
    physics_hz: float = 1000.0
    log_every: int = 5
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drain_kg_per_m: float = 0.0  # tank drain while spraying, kg per metre flown (0: off)
    drain_kg_per_s: float = 0.0  # tank drain while spraying at a constant flow, kg/s (0: off)
    spray_legs: tuple[bool, ...] | None = None  # sprayer on per leg (Mission.spray_legs); None: every leg
    sprayer: Sprayer | None = None  # the pump model (issue 11); None: the paper's rule (along the legs)
    swath_width_m: float = 0.0  # L_SP, for the live sprayed region (0: not tracked)
    patch: PatchSettings | None = None  # the patch phase (issue 11); None: off


@dataclass
class RunResult:
    """What a run produced. ``status`` carries its own reason for stopping."""

    status: str
    reason: str
    ticks: dict[str, np.ndarray]
    dense: np.ndarray
    dense_columns: tuple[str, ...]
    transitions: list[dict] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    mission_time_s: float = float("nan")
    timing_s: dict[str, float] = field(default_factory=dict)
    shield: dict = field(default_factory=dict)
    flown_over: list[dict] = field(default_factory=list)
    spray: dict = field(default_factory=dict)  # pump per dense row, patch rows, live map, patch report


def simulate(
    vehicle: Vehicle,
    world: World,
    avoidance: AvoidanceConfig,
    settings: LoopSettings,
    noise=None,
    progress: Callable[[float, float, str], None] | None = None,
) -> RunResult:
    """Fly one mission in closed loop and return its logs (metrics are computed separately)."""
    wall0 = time.perf_counter()
    rng = np.random.default_rng(settings.seed)
    flight = Flight(
        vehicle, settings.liquid_level, settings.waypoints, settings.speed_mps,
        dt=1.0 / settings.physics_hz, log_every=settings.log_every,
        max_time_s=settings.time_limit_s + 1.0, hold_s=settings.takeoff_hold_s, wind_mps=settings.wind_mps,
        shield=avoidance.enabled and avoidance.shield and avoidance.obstacle_memory,
        shield_lag_s=avoidance.shield_lag_s, shield_accel_fraction=avoidance.shield_accel_fraction,
    )
    radar = Radar(vehicle.sensors.radar)
    lasers = Lasers(vehicle.sensors.lasers, vehicle.frame.arm_length_m, vehicle.arm_angle_rad)
    noise = noise if noise is not None and noise.enabled else None
    body = body_model(vehicle)  # arms, rotor discs, tank, gear, boom (issue 15)
    obs, edges = world.packed
    radar_dt = 1.0 / vehicle.sensors.radar.rate_hz
    laser_dt = 1.0 / vehicle.sensors.lasers.rate_hz
    tick_dt = min(radar_dt, laser_dt)
    n_ticks = int(math.ceil(settings.time_limit_s / tick_dt))
    next_radar = next_laser = 0.0
    radar_frame: RadarFrame | None = None
    laser_frame: LaserFrame | None = None
    memory = initial_memory()
    omem = _obstacle_memory(vehicle, avoidance)
    mount_f = float(vehicle.sensors.radar.position_m[0])
    half_fov = math.radians(vehicle.sensors.radar.half_fov_horizontal_deg)
    radar_range = float(vehicle.sensors.radar.range_m)
    d_s = avoidance.safe_distance_m
    d_shield = avoidance.shield_clearance_fraction * d_s  # the clearance the shield keeps
    arm_m = vehicle.frame.arm_length_m
    prev_laser_hits = (False, False, False, False)
    join = JoinPhase()
    held_s = 0.0
    level = settings.liquid_level
    rows: list[tuple] = []
    transitions: list[dict] = []
    shield_rows: list[tuple] = []
    status, reason = "timeout", f"time limit {settings.time_limit_s:g} s reached"
    dense_checked = 0
    t_sense = t_avoid = t_fly = 0.0
    last_pos = None
    # --- issue 11: the pump along the dense log, the live sprayed region and the patch phase
    n_legs = len(settings.waypoints) - 2
    fed_at = (-1, -1)  # (phase, leg) at the tracker's last feed
    tracker = SprayTracker(settings.sprayer or Sprayer("legs"), settings.swath_width_m, settings.spray_legs, n_legs)
    patch = PatchPhase(settings.patch) if settings.patch is not None else None
    for _ in range(n_ticks):
        t = flight.t
        nav = flight.nav()
        R = quat_to_matrix(nav[6:10])
        c0 = time.perf_counter()
        # --- 2. sensors at their own rates
        leg = int(flight.gs[GS_LEG])
        lg = flight.legs[leg]  # the leg's geometry, computed once per flight
        psi = lg[LT_PSI] if leg >= 1 else None
        new_radar = new_laser = False
        if t + 1e-9 >= next_radar:
            radar_frame = radar.scan(world, nav[:3], R, t, rng=rng, noise=noise, heading_yaw_rad=psi)
            next_radar += radar_dt
            new_radar = True
        if t + 1e-9 >= next_laser:
            laser_frame = lasers.read(world, nav[:3], R, t, rng=rng, noise=noise)
            next_laser += laser_dt
            new_laser = True
        # --- 3. obstacle memory, shield rows and joins, in every phase
        machine_radar = radar_frame
        phase = int(flight.gs[GS_PHASE])
        if omem is not None:
            heading = psi if psi is not None else math.atan2(R[1, 0], R[0, 0])
            if new_radar:
                omem.update_radar(radar_frame, nav[:3], heading, t)
            if new_laser and laser_frame is not None:
                raw = _laser_hits(laser_frame)
                confirmed = tuple(a and b for a, b in zip(raw, prev_laser_hits, strict=True))
                prev_laser_hits = raw
                origins = nav[:3] + lasers.positions_body_m @ R.T
                omem.update_lasers(laser_frame, confirmed, origins, lasers.directions_body @ R.T, t)
            omem.expire(t)
            # the 3-D rule at the lower of the current and the planned altitude (a climb may overshoot)
            omem.classify(min(float(nav[2]), float(flight.waypoints[min(leg + 1, len(flight.waypoints) - 1), 2])))
            machine_radar = omem.machine_frame(radar_frame, nav[:3], heading, mount_f, half_fov, radar_range)
            discs, disc_keys = omem.shield_obstacles(nav[:3], SHIELD_REACH_M, d_shield)
            if avoidance.shield:
                # only the rows that can matter before the next tick (the shield skips the others)
                discs, disc_keys = rows_within(discs, disc_keys, nav[0], nav[1], flight.shield_reach_m(tick_dt))
                flight.shield_obstacles = discs
            if avoidance.plan_joins and phase == PH_ALIGN and leg >= 1:
                join.update(flight, leg, nav, omem.shield_obstacles(nav[:3], SHIELD_REACH_M, d_s, blobs=True)[0])
        c1 = time.perf_counter()
        # --- 4. avoidance on spray legs
        cmd_f = cmd_l = float("nan")
        if leg >= 1:
            ux, uy, psi = lg[LT_UX], lg[LT_UY], lg[LT_PSI]
            ax, ay = lg[LT_AX], lg[LT_AY]
            cross = -(nav[0] - ax) * uy + (nav[1] - ay) * ux
            v_along = nav[3] * ux + nav[4] * uy
            v_lat = -nav[3] * uy + nav[4] * ux
        else:
            ux, uy, psi, cross, v_along, v_lat = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
        # a patch connection is flown like a join between lines: the machine idles (issue 11)
        connecting = patch is not None and patch.is_connection(leg)
        if avoidance.enabled and ((phase == PH_TRACK and not connecting) or memory.state != "q0"):
            remembered = omem.extents(nav[:3], psi, arm_m, EXTENT_REACH_M) if omem is not None else ()
            perception = Perception(
                t, machine_radar, laser_frame, v_along, level, settings.speed_mps, cross, v_lat, remembered, held_s
            )
            prev_state = memory.state
            memory, decision = step(memory, perception, avoidance)
            if decision.transition is not None or decision.state != prev_state:
                transitions.append({"t": t, "from": prev_state, "to": decision.state, "name": decision.transition,
                                    "events": list(decision.events)})
            if decision.command is None:
                flight.mode = MODE_GUIDE
            else:
                flight.mode = MODE_VELOCITY
                flight.cmd[0] = decision.command.forward_mps
                flight.cmd[1] = decision.command.lateral_mps
                cmd_f, cmd_l = decision.command.forward_mps, decision.command.lateral_mps
        else:
            flight.mode = MODE_GUIDE
        if flight.mode == MODE_GUIDE:
            vxr, vyr = flight.gs[GS_VX_REF], flight.gs[GS_VY_REF]
            cmd_f = vxr * math.cos(psi) + vyr * math.sin(psi)
            cmd_l = -vxr * math.sin(psi) + vyr * math.cos(psi)
        c2 = time.perf_counter()
        # --- 5. log and fly
        spraying = tracker.command(phase, leg)
        nt = radar_frame.nearest() if radar_frame is not None else None
        e = euler_scalar(nav[6], nav[7], nav[8], nav[9])
        gs = flight.gs
        sh_kind = int(gs[GS_SH_KIND])
        sh_row = int(gs[GS_SH_ROW])
        sh_key = int(disc_keys[sh_row]) if (omem is not None and sh_kind and 0 <= sh_row < len(disc_keys)) else -99
        avoiding = memory.avoided and memory.state != "q0"
        rows.append((
            t, nav[0], nav[1], nav[2], nav[3], nav[4], nav[5],
            math.degrees(e[0]), math.degrees(e[1]), math.degrees(e[2]), memory.state, cmd_f, cmd_l,
            nt.range_m if nt else math.nan, math.degrees(nt.azimuth_rad) if nt else math.nan,
            nt.lateral_m if nt else math.nan, nt.forward_m if nt else math.nan,
            laser_frame.d1_m, laser_frame.d2_m, laser_frame.d3_m, laser_frame.d4_m,
            level, spraying, leg,
            memory.avoided_forward_m if avoiding else math.nan, memory.avoided_lateral_m if avoiding else math.nan,
            memory.avoided_far_m if avoiding else math.nan, memory.avoided_id if avoiding else -1,
            SHIELD_STATES[sh_kind], sh_key, gs[GS_SH_REQ_X], gs[GS_SH_REQ_Y], gs[GS_SH_OUT_X], gs[GS_SH_OUT_Y],
            omem.n if omem is not None else 0, len(omem.threat_keys()) if omem is not None else 0,
            tracker.sprayer.on, patch is not None and patch.is_patch_leg(leg),
        ))
        if sh_kind:
            shield_rows.append(
                (t, SHIELD_STATES[sh_kind], sh_key, gs[GS_SH_REQ_X], gs[GS_SH_REQ_Y], gs[GS_SH_OUT_X], gs[GS_SH_OUT_Y])
            )
        # tank drain (optional): liquid used in proportion to the distance flown while spraying
        pump_on = tracker.sprayer.on if settings.swath_width_m > 0.0 else spraying  # the pump, not the command
        if pump_on and last_pos is not None and level > 0.0 and (settings.drain_kg_per_m > 0.0 or settings.drain_kg_per_s > 0.0):
            dist = float(np.hypot(nav[0] - last_pos[0], nav[1] - last_pos[1]))
            used = settings.drain_kg_per_m * dist + settings.drain_kg_per_s * tick_dt
            level = max(0.0, level - used / vehicle.tank.capacity_kg)
            flight.set_level(level)
        last_pos = nav[:2].copy()
        rc = flight.advance(tick_dt)
        c3 = time.perf_counter()
        t_sense += c1 - c0
        t_avoid += c2 - c1
        t_fly += c3 - c2
        # --- 6. safety and stop conditions
        dense = flight.log_array()
        now_at = (int(flight.gs[GS_PHASE]), int(flight.gs[GS_LEG]))
        if settings.swath_width_m > 0.0 and (
            rc != RC_OK or now_at != fed_at or len(dense) - tracker.fed >= FEED_ROWS
        ):
            # the sprayer and the live sprayed region follow the log in batches (a pump that
            # follows the legs changes only with them; a speed rule's state lags ≤ FEED_ROWS rows)
            tracker.feed(dense)
            fed_at = now_at
        start, dense_checked = dense_checked, len(dense)
        hit = body_contact(dense[start:], body, obs, edges)
        if hit is not None:
            status, reason = "collision", (
                f"the {hit.part} touched obstacle {world.obstacles[hit.obstacle].name or hit.obstacle!r} "
                f"at t = {dense[start + hit.row, 0]:.2f} s"
            )
            break
        if rc in DIVERGED:
            status, reason = "diverged", DIVERGED[rc]
            break
        if rc == RC_DONE and patch is not None and patch.start(flight, tracker):
            continue  # the lines are done: the patch route was appended, fly on
        if rc == RC_DONE:
            status, reason = "completed", "all legs flown"
            if join.skipped:
                reason += f" but {join.skipped} skipped (within an obstacle's safe distance)"
            reason += _goal_note(world, settings.waypoints[-1], flight.nav(), d_s)
            break
        held = int(flight.gs[GS_SH_KIND]) != 0 and math.hypot(nav[3], nav[4]) < HELD_SPEED_MPS
        held_s = held_s + tick_dt if held else 0.0
        if (held_s >= avoidance.blocked_after_s or join.no_path_s >= avoidance.blocked_after_s) and (
            patch is not None and patch.skip_leg(flight, leg)
        ):
            held_s = 0.0  # a patch leg the vehicle cannot fly is given up, not the mission (issue 11)
            join.no_path_s = 0.0
            continue
        if held_s >= avoidance.blocked_after_s or join.no_path_s >= avoidance.blocked_after_s:
            near = _nearest_name(world, nav[:3])
            why = "no obstacle-free join to the next leg" if join.no_path_s >= avoidance.blocked_after_s else (
                "the collision shield found no safe motion")
            status = "blocked"
            reason = f"{why} for {avoidance.blocked_after_s:g} s at t = {flight.t:.1f} s, leg {leg}, near {near}"
            break
        if progress is not None:
            progress(flight.t, settings.time_limit_s, memory.state)
    ticks = {name: np.array([r[i] for r in rows]) for i, name in enumerate(TICK_COLUMNS)}
    wall = time.perf_counter() - wall0
    mission_time = flight.t if status == "completed" else float("nan")
    return RunResult(
        status=status, reason=reason, ticks=ticks, dense=flight.log_array().copy(),
        dense_columns=flight.log_columns(), transitions=transitions, sim_time_s=flight.t,
        wall_time_s=wall, mission_time_s=mission_time,
        timing_s={"sensing": t_sense, "avoidance": t_avoid, "physics": t_fly},
        shield={
            "interventions": int(flight.gs[GS_SH_EPISODES]),
            "active_s": float(flight.gs[GS_SH_TIME]),
            "log": shield_rows,
            "joins_planned": join.planned,
            "leg_starts_moved": join.moved,
            "legs_skipped": join.skipped,
        },
        flown_over=_flown_over(omem, world),
        spray=_spray_record(tracker, patch, flight, mission_time),
    )


def _spray_record(tracker: SprayTracker, patch: PatchPhase | None, flight: Flight, end_t: float) -> dict:
    """The pump per dense row, the patch rows, the sprayed region and the patch report."""
    dense = flight.log_array()
    if tracker.fed < len(dense) and tracker.width_m > 0.0:
        tracker.feed(dense)
    out: dict = {"pump": tracker.pump_flags() if tracker.width_m > 0.0 else None}
    if patch is not None:
        first = patch.first_leg
        out["patch_rows"] = (dense[:, L_LEG] >= first) if first >= 0 else np.zeros(len(dense), dtype=bool)
        out["missed_before"] = patch.missed_before if patch.started else None
        out["patch"] = patch.report(end_t, dense)
    return out


def _obstacle_memory(vehicle: Vehicle, avoidance: AvoidanceConfig) -> ObstacleMemory | None:
    """The obstacle memory of a run (None when the scenario turns it off)."""
    if not (avoidance.enabled and avoidance.obstacle_memory):
        return None
    return ObstacleMemory(MemoryConfig(
        confirm_m=avoidance.confirm_m,
        confirm_n=avoidance.confirm_n,
        expiry_s=avoidance.memory_expiry_s,
        beam_width_rad=math.radians(vehicle.sensors.radar.resolution_deg),
        body_bottom_m=body_bottom_m(vehicle),
        vertical_margin_m=avoidance.vertical_margin_m,
    ))  # fmt: skip


def body_bottom_m(vehicle: Vehicle) -> float:
    """Depth of the vehicle body's lowest point below the drone centre, m: the tank's bottom, or
    a lower landing-gear or boom box of the vehicle file's body model."""
    tank = vehicle.tank
    lowest = float(tank.offset_m + tank.height_m / 2.0)
    body = getattr(vehicle, "body", None)
    for box in (*getattr(body, "gear", ()), *getattr(body, "boom", ())):
        lowest = max(lowest, -(box.center_m[2] - box.size_m[2] / 2.0))
    return lowest


def _laser_hits(frame: LaserFrame) -> tuple[bool, bool, bool, bool]:
    mx = frame.max_range_m
    if not frame.valid:
        return (False, False, False, False)
    return tuple(math.isfinite(d) and 0.0 <= d < mx for d in (frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m))  # type: ignore[return-value]


def _nearest_name(world: World, position) -> str:
    """Name of the obstacle nearest to a position (for a ``blocked`` reason), or "nothing"."""
    if not world.obstacles:
        return "nothing"
    d = world.distances(np.asarray(position, dtype=float))
    k = int(np.argmin(d))
    ob = world.obstacles[k]
    return f"obstacle {k} ({getattr(ob, 'name', '') or type(ob).__name__}, {d[k]:.2f} m)"


def _flown_over(omem: ObstacleMemory | None, world: World) -> list[dict]:
    """Obstacles the 3-D threat rule judged lower than the body (flown over on purpose)."""
    if omem is None:
        return []
    out = []
    for tr in omem.flown_over():
        if 0 <= tr.key < len(world.obstacles):
            out.append({"obstacle": tr.key, "top_bound_m": float(tr.top_hi_m)})
    return out


def _goal_note(world: World, goal, nav: np.ndarray, d_s: float) -> str:
    """A note for the reason of a completed mission whose last waypoint lies within d_s of an
    obstacle: the vehicle avoided it and ended off the goal, which must not pass unsaid."""
    if not world.obstacles:
        return ""
    gap = world.distances(np.asarray(goal, dtype=float))
    k = int(np.argmin(gap))
    if not gap[k] < d_s:
        return ""
    name = world.obstacles[k].name or f"obstacle {k}"
    off = math.hypot(float(nav[0]) - float(goal[0]), float(nav[1]) - float(goal[1]))
    where = "inside" if gap[k] <= 0.0 else f"{gap[k]:.2f} m from"
    return f"; the last waypoint lies {where} {name!r} (within d_s = {d_s:g} m): the vehicle ended {off:.2f} m from it"
