"""The multi-rate closed loop of a mission, written down in one place.

Per outer tick (default 10 Hz, the sensors' rate):

1. read the navigation estimate (drone centre) of the flying vehicle;
2. sample each sensor whose time has come (radar S0 and lasers S1–S4, at their own rates),
   through the optional seeded noise/fault model;
3. if the vehicle is on a spray leg (or an avoidance is under way), build the perception and
   step the pure avoidance machine; its decision selects who commands the vehicle: mission
   guidance (q0) or the machine's heading-frame velocity command (q1–q10);
4. log one row (the run log) and fly the compiled 1 kHz core (physics + guidance + cascade)
   until the next tick;
5. check the arms of the dense trajectory flown since the last tick against the obstacles;
   stop with a status: ``completed``, ``collision``, ``diverged`` or ``timeout``.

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
from ..control.guidance import LT_AX, LT_AY, LT_PSI, LT_UX, LT_UY, MODE_GUIDE, MODE_VELOCITY, PH_ALIGN, PH_TRACK
from ..messages import LaserFrame, Perception, RadarFrame
from ..sensors.laser import Lasers
from ..sensors.radar import Radar
from ..vehicle.params import Vehicle
from ..vehicle.quat import euler_scalar, quat_to_matrix
from ..vehicle.rotors import rotor_positions
from ..world.world import World
from .contact import arm_points, first_contact
from .core import RC_ATTITUDE, RC_DONE, RC_GROUND, RC_NAN
from .flight import Flight

TICK_COLUMNS = (
    "t", "x", "y", "z", "vx", "vy", "vz", "roll_deg", "pitch_deg", "yaw_deg", "state",
    "cmd_forward_mps", "cmd_lateral_mps", "d0_m", "phi_deg", "d_b_m", "d_c_m",
    "d1_m", "d2_m", "d3_m", "d4_m", "liquid_level", "spraying", "leg",
)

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
    )
    radar = Radar(vehicle.sensors.radar)
    lasers = Lasers(vehicle.sensors.lasers, vehicle.frame.arm_length_m, vehicle.arm_angle_rad)
    noise = noise if noise is not None and noise.enabled else None
    arms = arm_points(rotor_positions(vehicle.frame.arm_length_m, vehicle.arm_angle_rad))
    obs, edges = world.packed
    radar_dt = 1.0 / vehicle.sensors.radar.rate_hz
    laser_dt = 1.0 / vehicle.sensors.lasers.rate_hz
    tick_dt = min(radar_dt, laser_dt)
    n_ticks = int(math.ceil(settings.time_limit_s / tick_dt))
    next_radar = next_laser = 0.0
    radar_frame: RadarFrame | None = None
    laser_frame: LaserFrame | None = None
    memory = initial_memory()
    level = settings.liquid_level
    rows: list[tuple] = []
    transitions: list[dict] = []
    status, reason = "timeout", f"time limit {settings.time_limit_s:g} s reached"
    dense_checked = 0
    t_sense = t_avoid = t_fly = 0.0
    last_pos = None
    for _ in range(n_ticks):
        t = flight.t
        nav = flight.nav()
        R = quat_to_matrix(nav[6:10])
        c0 = time.perf_counter()
        # --- 2. sensors at their own rates
        leg = int(flight.gs[1])
        lg = flight.legs[leg]  # the leg's geometry, computed once per flight
        psi = lg[LT_PSI] if leg >= 1 else None
        if t + 1e-9 >= next_radar:
            radar_frame = radar.scan(world, nav[:3], R, t, rng=rng, noise=noise, heading_yaw_rad=psi)
            next_radar += radar_dt
        if t + 1e-9 >= next_laser:
            laser_frame = lasers.read(world, nav[:3], R, t, rng=rng, noise=noise)
            next_laser += laser_dt
        c1 = time.perf_counter()
        # --- 3. avoidance on spray legs
        phase = int(flight.gs[0])
        cmd_f = cmd_l = float("nan")
        if leg >= 1:
            ux, uy, psi = lg[LT_UX], lg[LT_UY], lg[LT_PSI]
            ax, ay = lg[LT_AX], lg[LT_AY]
            cross = -(nav[0] - ax) * uy + (nav[1] - ay) * ux
            v_along = nav[3] * ux + nav[4] * uy
            v_lat = -nav[3] * uy + nav[4] * ux
        else:
            ux, uy, psi, cross, v_along, v_lat = 1.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if avoidance.enabled and (phase == PH_TRACK or memory.state != "q0"):
            perception = Perception(t, radar_frame, laser_frame, v_along, level, settings.speed_mps, cross, v_lat)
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
            vxr, vyr = flight.gs[5], flight.gs[6]
            cmd_f = vxr * math.cos(psi) + vyr * math.sin(psi)
            cmd_l = -vxr * math.sin(psi) + vyr * math.cos(psi)
        c2 = time.perf_counter()
        # --- 4. log and fly
        spraying = phase in (PH_ALIGN, PH_TRACK)
        nt = radar_frame.nearest() if radar_frame is not None else None
        e = euler_scalar(nav[6], nav[7], nav[8], nav[9])
        rows.append((
            t, nav[0], nav[1], nav[2], nav[3], nav[4], nav[5],
            math.degrees(e[0]), math.degrees(e[1]), math.degrees(e[2]), memory.state, cmd_f, cmd_l,
            nt.range_m if nt else math.nan, math.degrees(nt.azimuth_rad) if nt else math.nan,
            nt.lateral_m if nt else math.nan, nt.forward_m if nt else math.nan,
            laser_frame.d1_m, laser_frame.d2_m, laser_frame.d3_m, laser_frame.d4_m,
            level, spraying, leg,
        ))
        # tank drain (optional): liquid used in proportion to the distance flown while spraying
        if spraying and last_pos is not None and level > 0.0 and (settings.drain_kg_per_m > 0.0 or settings.drain_kg_per_s > 0.0):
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
        # --- 5. safety and stop conditions
        dense = flight.log_array()
        start, dense_checked = dense_checked, len(dense)
        hit = first_contact(dense[start:], arms, obs, edges)
        if hit >= 0:
            status, reason = "collision", f"an arm touched an obstacle at t = {dense[start + hit, 0]:.2f} s"
            break
        if rc in DIVERGED:
            status, reason = "diverged", DIVERGED[rc]
            break
        if rc == RC_DONE:
            status, reason = "completed", "all legs flown"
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
    )
