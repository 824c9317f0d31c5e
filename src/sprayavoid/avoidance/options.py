"""Avoidance options as they appear in scenario files (``[avoidance]`` table), docs/method.md §6."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictBool

from ..config import StrictModel


class AvoidanceOptions(StrictModel):
    """User-set parameters of the avoidance method."""

    enabled: StrictBool = Field(True, description="run the avoidance machine (False: fly the mission blind)")
    safe_distance_multiplier: float = Field(
        2.0, gt=0.0, le=20.0, description="x in d_s = x l_DA (Eq 16); 2 → 1 m for the paper vehicle"
    )
    drift_m: float = Field(0.59, gt=0.0, le=10.0, description="d_DR, the constant allowed drift, m (must be < d_DRmax)")
    recovery: Literal["timer", "position"] = Field(
        "timer", description="return to the line by the lateral timer (paper) or by cross-track error"
    )
    recovery_tolerance_m: float = Field(0.05, gt=0.0, le=2.0, description="cross-track tolerance of the position recovery, m")
    steady_sidestep: StrictBool = Field(
        True,
        description="leave q3/q4 only once the lateral speed has reached 90 % of v_A, so the stop drifts the identified d_DR "
        "(beyond the paper; False: strict paper)",
    )
    reaction_time_s: float = Field(
        0.7, ge=0.0, le=5.0,
        description="reaction allowance added to the trigger distance as v · t (radar period + tilt-up lag + velocity-loop "
        "settling), s "
        "(beyond the paper; 0: strict paper d_SD + d_S1)",
    )
    braking_gate: StrictBool = Field(
        True, description="leave q1 only once the forward speed is down to 1.15 v_A (beyond the paper; False: strict paper)"
    )
    edge_trigger: StrictBool = Field(
        True, description="leave q1 also when the threat reaches the edge of the radar's FoV (beyond the paper)"
    )
    safety_layer: StrictBool = Field(
        True, description="stop and re-decide on a new close threat or sensor loss (beyond the paper)"
    )
    sensor_loss_timeout_s: float = Field(0.5, gt=0.0, le=10.0, description="stop after this long without sensor data, s")
    corridor_half_width_m: float | None = Field(
        None, gt=0.0, le=50.0, description="threat corridor half width; default d_s, m"
    )
    shield: StrictBool = Field(
        True,
        description="collision shield: in every phase of flight, limit the commanded velocity so the predicted stop keeps d_s "
        "from every remembered obstacle (beyond the paper; False: strict paper)",
    )
    shield_lag_s: float = Field(0.5, ge=0.0, le=5.0, description="response lag t_r of the shield's stop model, s")
    shield_clearance_fraction: float = Field(
        1.1, gt=0.0, le=2.0,
        description="the shield keeps this fraction of d_s from every remembered obstacle point; from the obstacle "
        "the machine is avoiding at most d_s (its manoeuvre is planned at d_s)",
    )
    shield_accel_fraction: float = Field(
        1.0, gt=0.0, le=1.0, description="the shield's braking acceleration as a fraction of g tan θ_max(P_LQ)"
    )
    obstacle_memory: StrictBool = Field(
        True,
        description="remember confirmed radar and laser returns in the world frame, confirm radar targets M of N, "
        "apply the 3-D threat rule (beyond the paper; False: strict paper, the machine sees the raw radar)",
    )
    confirm_m: int = Field(
        2, ge=1, le=20, description="a radar target is confirmed when seen in confirm_m of the last confirm_n scans"
    )
    confirm_n: int = Field(3, ge=1, le=20, description="window of the radar target confirmation, scans")
    memory_expiry_s: float = Field(
        600.0, gt=0.0, le=3600.0, description="a remembered obstacle point not seen for this long is forgotten, s"
    )
    laser_carving: StrictBool = Field(
        True,
        description="forget a point only a laser has seen when two laser readings in a row see through it "
        "(free-space carving, beyond the paper: removes phantoms of false laser returns before their expiry)",
    )
    vertical_margin_m: float | None = Field(
        None, ge=0.0, le=10.0,
        description="an obstacle is a threat when its top may reach above the body's lowest point (or the centre "
        "less d_s, whichever is lower) minus this; default 0.25 d_s, m",
    )
    plan_joins: StrictBool = Field(
        True,
        description="plan the join to the next leg around remembered obstacles, and move a leg start out of an obstacle's d_s "
        "(beyond the paper)",
    )
    leg_end_view: StrictBool = Field(
        True,
        description="until an avoidance begins, do not show the machine radar targets beyond where the leg's flight stops "
        "(its end, or the stop from the current speed) plus 1.1 d_s + d_s: the guidance stops there and the next leg's join "
        "is planned around them (beyond the paper; False: the machine avoids what lies past a leg's end)",
    )
    blocked_after_s: float = Field(
        10.0, gt=0.0, le=600.0, description="end the run as `blocked` when the shield has held the vehicle still this long, s"
    )
