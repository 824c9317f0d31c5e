"""What the closed loop (:mod:`sprayavoid.sim.loop`) is configured with and what it writes:
:class:`LoopSettings`, the tick log's columns, the loop's thresholds, and the obstacle memory of a
run (its thresholds from the avoidance options and the vehicle's body)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..avoidance.config import AvoidanceConfig
from ..avoidance.memory import MemoryConfig, ObstacleMemory
from ..vehicle.params import Vehicle
from .core import RC_ATTITUDE, RC_GROUND, RC_NAN
from .patch_phase import PatchSettings
from .sprayer import Sprayer

TICK_COLUMNS = (
    "t", "x", "y", "z", "vx", "vy", "vz", "roll_deg", "pitch_deg", "yaw_deg", "state",
    "cmd_forward_mps", "cmd_lateral_mps", "d0_m", "phi_deg", "d_b_m", "d_c_m",
    "d1_m", "d2_m", "d3_m", "d4_m", "liquid_level", "spraying", "leg",
    "avoided_forward_m", "avoided_lateral_m", "avoided_far_m", "avoided_id",
    "shield", "shield_obstacle", "shield_req_vx", "shield_req_vy", "shield_out_vx", "shield_out_vy",
    "memory_points", "memory_threats", "pump", "patch",
)
#: the tick log's columns when the run keeps none (``LoopSettings.tick_log`` False): what the summary reads
STATE_COLUMNS = ("t", "state")
#: shield column values: none, slide (the component toward an obstacle removed), hover
SHIELD_STATES = ("none", "slide", "hover")
#: reach of the shield's obstacle rows around the vehicle, m (beyond any stop at 30 m/s... the
#: stop distance at the mission speed is far shorter; rows farther away cannot matter)
SHIELD_REACH_M = 25.0
#: the machine is told the remembered extents of obstacles this far ahead and aside, m
EXTENT_REACH_M = 15.0
#: the vehicle counts as held still by the shield below this horizontal speed, m/s
HELD_SPEED_MPS = 0.2
#: held still this long, s, the shield keeps d_s instead of its margin (``shield_clearance_fraction``
#: · d_s) for ``MARGIN_RELAX_FOR_S``, s: the margin is for what is not seen yet, and a vehicle the
#: margin alone holds between obstacles may still pass them at d_s
MARGIN_RELAX_AFTER_S = 3.0
MARGIN_RELAX_FOR_S = 20.0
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
    tick_log: bool = True  # keep every tick's row (the run log); False: only ``STATE_COLUMNS`` (a batch run keeping no log)

    @property
    def drains(self) -> bool:
        """Whether the tank drains while spraying."""
        return self.drain_kg_per_m > 0.0 or self.drain_kg_per_s > 0.0

    def level_after(self, level: float, dist_m: float, dt_s: float, capacity_kg: float) -> float:
        """Liquid level (0–1) after spraying ``dist_m`` metres in ``dt_s`` seconds from ``level``,
        with a tank of ``capacity_kg``."""
        used = self.drain_kg_per_m * dist_m + self.drain_kg_per_s * dt_s
        return max(0.0, level - used / capacity_kg)


def obstacle_memory(vehicle: Vehicle, avoidance: AvoidanceConfig) -> ObstacleMemory | None:
    """The obstacle memory of a run (None when the scenario turns it off)."""
    if not (avoidance.enabled and avoidance.obstacle_memory):
        return None
    memory = ObstacleMemory(MemoryConfig(
        confirm_m=avoidance.confirm_m,
        confirm_n=avoidance.confirm_n,
        expiry_s=avoidance.memory_expiry_s,
        beam_width_rad=math.radians(vehicle.sensors.radar.resolution_deg),
        body_bottom_m=body_bottom_m(vehicle),
        vertical_margin_m=avoidance.vertical_margin_m,
        keep_above_m=avoidance.safe_distance_m,
        body_radius_m=vehicle.frame.arm_length_m + vehicle.body.rotor_radius_m,
        carve_lasers=avoidance.laser_carving,
    ))  # fmt: skip
    # the loop's machine frame (the radar's field of view from its mount) and extents (an arm
    # length behind, EXTENT_REACH_M ahead) read one pass of the memory per tick
    radar = vehicle.sensors.radar
    memory.view_hints = ((float(radar.position_m[0]), math.radians(radar.half_fov_horizontal_deg), float(radar.range_m)),
                         (float(vehicle.frame.arm_length_m), EXTENT_REACH_M))
    return memory


def body_bottom_m(vehicle: Vehicle) -> float:
    """Depth of the vehicle body's lowest point below the drone centre, m: the tank's bottom, or
    a lower landing-gear or boom box of the vehicle file's body model."""
    tank = vehicle.tank
    lowest = float(tank.offset_m + tank.height_m / 2.0)
    body = getattr(vehicle, "body", None)
    for box in (*getattr(body, "gear", ()), *getattr(body, "boom", ())):
        lowest = max(lowest, -(box.center_m[2] - box.size_m[2] / 2.0))
    return lowest
