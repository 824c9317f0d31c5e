"""The resolved avoidance configuration: every threshold the machine uses, in SI units.

:class:`AvoidanceConfig` is built once, before a run, from the vehicle file, the scenario's
``[avoidance]`` options and the vehicle's avoidance velocity v_A(P_LQ). It validates the
combination (d_DR < d_DRmax, docs/method.md §6.1) and then holds plain floats so that the machine's
``step`` never touches pydantic or scipy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..errors import ConfigError
from ..vehicle.tank import tilt_limit
from .distances import (
    check_drift,
    first_safe_distance,
    max_drift,
    safe_distance,
    slowdown_distance,
)
from .options import AvoidanceOptions
from .velocity import PAPER_REFERENCE, AvoidanceVelocity

_CHECK_LEVELS = tuple(i / 100.0 for i in range(101))


@dataclass(frozen=True)
class AvoidanceConfig:
    """Thresholds and switches of the avoidance machine (docs/method.md §6).

    Attributes
    ----------
    enabled: run the machine (False: always q0, the mission flies blind)
    arm_length_m: l_DA, m
    arm_angle_rad: α, rad
    safe_distance_m: d_s = x l_DA (Eq 16), m
    half_fov_rad: φ_max, half the radar's horizontal field of view, rad
    first_safe_distance_m: d_S1 = d_s / tan φ_max (Eq 22), m
    drift_m: d_DR, the constant allowed drift, m
    max_drift_m: d_DRmax = d_s − l_DA cos α (Rule 1), m
    arm_tip_lateral_m: l_DA sin α, the q3/q4 corner-case threshold on d_b, m
    corridor_half_width_m: threat corridor half width (default d_s, docs/method.md §6.2), m
    recovery: ``"timer"`` (paper) or ``"position"`` (return until the cross-track error is
        within ``recovery_tolerance_m``)
    recovery_tolerance_m: m
    safety_layer: stop and re-decide on a new close threat; stop on sensor loss
    steady_sidestep: leave q3/q4 only at ≥ 90 % of v_A laterally (drift = identified d_DR)
    reaction_time_s: reaction allowance of the trigger distance, s (0: the paper's d_SD + d_S1)
    braking_gate: leave q1 only at ≤ 1.15 v_A forward
    edge_trigger: leave q1 also when the threat reaches the FoV edge
    sensor_loss_timeout_s: s
    safety_settle_s: how long the safety layer hovers in q2 before deciding again, s
        (not a scenario option yet; change with ``dataclasses.replace``)
    association_gate_m: gate for re-identifying the avoided obstacle in a radar scan when the
        radar gives no track ids, m
    shield, shield_lag_s, shield_accel_fraction, shield_clearance_fraction: the collision shield
        (beyond the paper), its stop model (response lag, s; braking as a fraction of
        g tan θ_max) and the clearance it keeps, as a fraction of d_s (1.1: a margin for what
        the sensors have not seen yet; from the obstacle the machine avoids at most d_s)
    obstacle_memory, confirm_m, confirm_n, memory_expiry_s, laser_carving, vertical_margin_m: the
        obstacle memory (beyond the paper): M-of-N radar confirmation, expiry, s, free-space carving
        of laser-only points, and the 3-D threat rule's vertical margin, m
    plan_joins: plan leg joins around remembered obstacles (beyond the paper)
    leg_end_view: until an avoidance begins, the machine is not shown radar targets beyond where the
        leg's flight stops plus the shield's clearance and d_s (beyond the paper, :mod:`sprayavoid.sim.leg_end`)
    blocked_after_s: the run ends ``blocked`` after the shield has held the vehicle this long, s
    corridor_hysteresis_m: [safety] in q1 a threat stays one within this much beyond the corridor's
        edge while slowing down (its smallest lateral offset moves with the ray grid), m
    fov_edge_margin_rad: [edge trigger] a threat this close to the field of view's edge is about
        to leave it, rad
    extent_tolerance_m: [memory] a sidestep's predicted offset from the remembered extent may fall
        short of d_s by this much, m
    shield_hold_s: [safety] the shield holding the vehicle this long in a state makes the machine
        re-plan, s
    pass_ahead_m: [safety] a pass may end only while the avoided obstacle's farthest known point
        (its nearest return, its outline or its remembered extent) is at most this far ahead of
        the radar, m (0: not ahead any more; 0.5 let a side laser touched by a neighbour
        end the pass with the avoided pole still abeam, and the return cut past it at 0.83 d_s)
    gravity_mps2, dry_mass_kg, liquid_capacity_kg, max_total_thrust_n, tilt_cap_rad: inputs of
        θ_max(P_LQ) (Eq 18) and d_SD (Eq 17) for the current level and mission speed
    velocity: v_A(P_LQ), evaluated once per avoidance at q1 entry
    """

    enabled: bool
    arm_length_m: float
    arm_angle_rad: float
    safe_distance_m: float
    half_fov_rad: float
    first_safe_distance_m: float
    drift_m: float
    max_drift_m: float
    arm_tip_lateral_m: float
    corridor_half_width_m: float
    recovery: Literal["timer", "position"]
    recovery_tolerance_m: float
    safety_layer: bool
    steady_sidestep: bool
    reaction_time_s: float
    braking_gate: bool
    edge_trigger: bool
    sensor_loss_timeout_s: float
    gravity_mps2: float
    dry_mass_kg: float
    liquid_capacity_kg: float
    max_total_thrust_n: float
    tilt_cap_rad: float
    velocity: AvoidanceVelocity
    v_a_min_mps: float
    safety_settle_s: float = 1.0
    association_gate_m: float = 1.0
    shield: bool = False
    shield_lag_s: float = 0.5
    shield_accel_fraction: float = 1.0
    shield_clearance_fraction: float = 1.1
    obstacle_memory: bool = False
    confirm_m: int = 2
    confirm_n: int = 3
    memory_expiry_s: float = 600.0
    laser_carving: bool = True
    vertical_margin_m: float = 0.25
    plan_joins: bool = False
    leg_end_view: bool = False
    blocked_after_s: float = 10.0
    corridor_hysteresis_m: float = 0.1
    fov_edge_margin_rad: float = math.radians(2.0)
    extent_tolerance_m: float = 0.05
    shield_hold_s: float = 1.0
    pass_ahead_m: float = 0.0

    def __post_init__(self) -> None:
        if self.confirm_m > self.confirm_n:
            raise ConfigError(
                f"must be ≤ avoidance.confirm_n = {self.confirm_n}, got {self.confirm_m}", field="avoidance.confirm_m"
            )
        if not self.safety_settle_s > 0.0:
            raise ConfigError(f"must be > 0 s, got {self.safety_settle_s!r}", field="avoidance.safety_settle_s")
        if not self.association_gate_m > 0.0:
            raise ConfigError(f"must be > 0 m, got {self.association_gate_m!r}", field="avoidance.association_gate_m")

    @classmethod
    def from_vehicle(
        cls,
        vehicle,
        options: AvoidanceOptions | None = None,
        velocity: AvoidanceVelocity | None = None,
    ) -> AvoidanceConfig:
        """Resolve the configuration for ``vehicle`` (a :class:`~sprayavoid.vehicle.params.Vehicle`).

        Parameters
        ----------
        vehicle: the vehicle (arm, masses, thrust, tilt cap, radar field of view)
        options: the scenario's ``[avoidance]`` table (default: all defaults)
        velocity: v_A(P_LQ) (default: the paper reference, docs/method.md §7 — until the vehicle has an
            identified profile)

        Raises
        ------
        ConfigError: if d_DR ≥ d_DRmax (field ``avoidance.drift_m``) or the velocity gives a
            non-finite or non-positive v_A somewhere in [0, 1] (field ``avoidance_velocity``).
        """
        opts = AvoidanceOptions() if options is None else options
        vel = PAPER_REFERENCE if velocity is None else velocity
        l_da = vehicle.frame.arm_length_m
        alpha = vehicle.arm_angle_rad
        d_s = safe_distance(l_da, opts.safe_distance_multiplier)
        phi_max = math.radians(vehicle.sensors.radar.half_fov_horizontal_deg)
        d_dr_max = max_drift(d_s, l_da, alpha)
        d_dr = check_drift(opts.drift_m, d_dr_max, field="avoidance.drift_m")
        v_min = _check_velocity(vel)
        return cls(
            enabled=opts.enabled,
            arm_length_m=l_da,
            arm_angle_rad=alpha,
            safe_distance_m=d_s,
            half_fov_rad=phi_max,
            first_safe_distance_m=first_safe_distance(d_s, phi_max),
            drift_m=d_dr,
            max_drift_m=d_dr_max,
            arm_tip_lateral_m=l_da * math.sin(alpha),
            corridor_half_width_m=d_s if opts.corridor_half_width_m is None else opts.corridor_half_width_m,
            recovery=opts.recovery,
            recovery_tolerance_m=opts.recovery_tolerance_m,
            safety_layer=opts.safety_layer,
            steady_sidestep=opts.steady_sidestep,
            reaction_time_s=opts.reaction_time_s,
            braking_gate=opts.braking_gate,
            edge_trigger=opts.edge_trigger,
            sensor_loss_timeout_s=opts.sensor_loss_timeout_s,
            gravity_mps2=vehicle.gravity_mps2,
            dry_mass_kg=vehicle.frame.mass_kg,
            liquid_capacity_kg=vehicle.tank.capacity_kg,
            max_total_thrust_n=vehicle.max_total_thrust_n,
            tilt_cap_rad=math.radians(vehicle.limits.tilt_cap_deg),
            velocity=vel,
            v_a_min_mps=v_min,
            shield=opts.shield,
            shield_lag_s=opts.shield_lag_s,
            shield_accel_fraction=opts.shield_accel_fraction,
            shield_clearance_fraction=opts.shield_clearance_fraction,
            obstacle_memory=opts.obstacle_memory,
            confirm_m=opts.confirm_m,
            confirm_n=opts.confirm_n,
            memory_expiry_s=opts.memory_expiry_s,
            laser_carving=opts.laser_carving,
            vertical_margin_m=0.25 * d_s if opts.vertical_margin_m is None else opts.vertical_margin_m,
            plan_joins=opts.plan_joins,
            leg_end_view=opts.leg_end_view,
            blocked_after_s=opts.blocked_after_s,
        )

    # --- per-tick quantities (plain float math, cheap enough for step) ------------------
    def tilt_limit_rad(self, level: float) -> float:
        """Effective tilt limit min(θ_max(P_LQ) (Eq 18), hard cap), rad.

        ``level`` is clamped to [0, 1]; NaN is taken as a full tank (the smallest θ_max, the
        longest slowdown distance: conservative).
        """
        p = 1.0 if level != level else min(max(level, 0.0), 1.0)
        theta = tilt_limit(
            self.dry_mass_kg, self.dry_mass_kg + self.liquid_capacity_kg * p, self.max_total_thrust_n, self.gravity_mps2
        )
        return min(theta, self.tilt_cap_rad)

    def slowdown_distance_m(self, level: float, speed_mps: float) -> float:
        """d_SD = v_D² / (2 g tan θ_max(P_LQ)) (Eq 17) with the effective tilt limit, m."""
        return slowdown_distance(speed_mps, self.tilt_limit_rad(level), self.gravity_mps2)

    def trigger_distance_m(self, level: float, speed_mps: float, actual_speed_mps: float = 0.0) -> float:
        """q0 → q1 threshold d_SD + d_S1 (paper) + v · t_reaction (beyond the paper), m.

        d_SD assumes braking at the tilt limit from the instant of detection. A real vehicle
        sees the obstacle up to one radar period late and needs a moment to tilt back; the
        reaction allowance covers that distance at the faster of v_D and the actual speed.
        With ``reaction_time_s = 0`` this is the paper's d_SD + d_S1.
        """
        v = max(speed_mps, actual_speed_mps)
        return self.slowdown_distance_m(level, speed_mps) + self.first_safe_distance_m + v * self.reaction_time_s

    def v_a_mps(self, level: float) -> float:
        """v_A at ``level`` (clamped to [0, 1]; NaN → the smallest v_A over [0, 1]), m/s."""
        if level != level:
            return self.v_a_min_mps
        v = self.velocity(min(max(level, 0.0), 1.0))
        return v if (v == v and v > 0.0) else self.v_a_min_mps

    def trigger_time_s(self, v_a_mps: float) -> float:
        """t_TR = (d_DRmax − d_DR) / v_A (Eq 29), s."""
        return (self.max_drift_m - self.drift_m) / v_a_mps


def _check_velocity(velocity: AvoidanceVelocity) -> float:
    """Sample v_A over [0, 1]; every value must be finite and > 0. Returns the smallest."""
    try:
        values = [float(velocity(p)) for p in _CHECK_LEVELS]
    except ConfigError:
        raise
    except Exception as exc:  # a user-supplied callable failing is a configuration problem
        raise ConfigError(f"cannot evaluate v_A(P_LQ): {exc}", field="avoidance_velocity") from None
    bad = [(p, v) for p, v in zip(_CHECK_LEVELS, values, strict=True) if not (math.isfinite(v) and v > 0.0)]
    if bad:
        p, v = bad[0]
        raise ConfigError(
            f"v_A must be finite and > 0 m/s for every level in [0, 1], got {v!r} at P_LQ = {p:g}", field="avoidance_velocity"
        )
    return min(values)


def default_config() -> AvoidanceConfig:
    """The paper's configuration: paper vehicle, default options, paper v_A reference."""
    from ..vehicle.params import default_vehicle

    return AvoidanceConfig.from_vehicle(default_vehicle(), AvoidanceOptions(), PAPER_REFERENCE)


def check_speed(speed_mps: float, field: str = "speed") -> float:
    """Validate a mission speed: finite and ≥ 0, m/s."""
    if not (isinstance(speed_mps, int | float) and math.isfinite(speed_mps) and 0.0 <= speed_mps <= 100.0):
        raise ConfigError(f"must be in [0, 100] m/s, got {speed_mps!r}", field=field)
    return float(speed_mps)


def avoidance_params(
    config: AvoidanceConfig, level: float, speed: float, level_field: str = "liquid_level", speed_field: str = "speed"
) -> dict:
    """Every distance and time of docs/method.md §6.1 at liquid level ``level`` and mission speed ``speed``.

    Returns a dict with ``d_s_m``, ``d_sd_m``, ``d_s1_m``, ``d_dr_m``, ``d_dr_max_m``,
    ``t_tr_s``, ``v_a_mps``, ``trigger_distance_m`` (= d_SD + d_S1), plus ``liquid_level``,
    ``speed_mps``, ``theta_max_deg`` (the effective tilt limit) and ``v_a_source``.

    >>> p = avoidance_params(default_config(), 0.1, 3.5)
    >>> round(p["d_s1_m"], 2), round(p["d_sd_m"], 2), round(p["theta_max_deg"], 1)
    (2.14, 0.69, 42.3)
    """
    from ..vehicle.tank import check_level

    p = check_level(level, field=level_field)
    v = check_speed(speed, field=speed_field)
    v_a = config.v_a_mps(p)
    d_sd = config.slowdown_distance_m(p, v)
    return {
        "d_s_m": config.safe_distance_m,
        "d_sd_m": d_sd,
        "d_s1_m": config.first_safe_distance_m,
        "d_dr_m": config.drift_m,
        "d_dr_max_m": config.max_drift_m,
        "t_tr_s": config.trigger_time_s(v_a),
        "v_a_mps": v_a,
        "trigger_distance_m": d_sd + config.first_safe_distance_m,
        "reaction_distance_m": v * config.reaction_time_s,
        "liquid_level": p,
        "speed_mps": v,
        "theta_max_deg": math.degrees(config.tilt_limit_rad(p)),
        "v_a_source": getattr(config.velocity, "source", type(config.velocity).__name__),
    }
