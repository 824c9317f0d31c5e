"""Avoidance options as they appear in scenario files (``[avoidance]`` table), SPEC §6."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config import StrictModel


class AvoidanceOptions(StrictModel):
    """User-set parameters of the avoidance method."""

    enabled: bool = Field(True, description="run the avoidance machine (False: fly the mission blind)")
    safe_distance_multiplier: float = Field(
        2.0, gt=0.0, le=20.0, description="x in d_s = x l_DA (Eq 16); 2 → 1 m for the paper vehicle"
    )
    drift_m: float = Field(0.59, gt=0.0, le=10.0, description="d_DR, the constant allowed drift, m (must be < d_DRmax)")
    recovery: Literal["timer", "position"] = Field(
        "timer", description="return to the line by the lateral timer (paper) or by cross-track error"
    )
    recovery_tolerance_m: float = Field(0.05, gt=0.0, le=2.0, description="cross-track tolerance of the position recovery, m")
    steady_sidestep: bool = Field(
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
    braking_gate: bool = Field(
        True, description="leave q1 only once the forward speed is down to 1.15 v_A (beyond the paper; False: strict paper)"
    )
    edge_trigger: bool = Field(
        True, description="leave q1 also when the threat reaches the edge of the radar's FoV (beyond the paper)"
    )
    safety_layer: bool = Field(True, description="stop and re-decide on a new close threat or sensor loss (beyond the paper)")
    sensor_loss_timeout_s: float = Field(0.5, gt=0.0, le=10.0, description="stop after this long without sensor data, s")
    corridor_half_width_m: float | None = Field(
        None, gt=0.0, le=50.0, description="threat corridor half width; default d_s, m"
    )
