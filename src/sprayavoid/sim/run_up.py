"""Run-ups: how far the vehicle flies from a standstill before its sprayer runs (issue 11).

A real sprayer's pump runs only above a minimum ground speed, after an on delay
(:mod:`sprayavoid.sim.sprayer`). A pass that starts from a standstill is dry for the distance the
vehicle needs to reach that speed at the guidance's along-track acceleration
(:func:`along_track_acceleration`, ``GP_ACC_FRAC`` g tan θ_max at the liquid level, Eq 18) plus the
on delay at that speed: :func:`dry_start_m`. The patch route adds it to its passes, the
boustrophedon's lines are run up by it outside the field (``mission.boustrophedon.run_up``,
:func:`~sprayavoid.mission.run_up.run_up_route`).
"""

from __future__ import annotations

from ..control.cascade import C_G, C_TAN_TILT, controller_model
from ..control.guidance import GP_ACC_FRAC, guidance_params
from ..vehicle.params import Vehicle

#: a dry start is at least this long, m, and has this much room added, m
DRY_START_MIN_M = 0.6
DRY_START_MARGIN_M = 0.3


def along_track_acceleration(gp, model) -> float:
    """The guidance's along-track acceleration and braking for its parameters ``gp`` and the
    controller model ``model`` (at a liquid level): ``GP_ACC_FRAC`` g tan θ_max, m/s²."""
    return float(gp[GP_ACC_FRAC] * model[C_G] * model[C_TAN_TILT])


def level_acceleration(vehicle: Vehicle, level: float) -> float:
    """:func:`along_track_acceleration` of ``vehicle`` at liquid level ``level`` with the
    default guidance, m/s² (the speed limit does not enter it)."""
    return along_track_acceleration(guidance_params(1.0), controller_model(vehicle, level))


def dry_start_m(acc_mps2: float, min_speed_mps: float, on_delay_s: float) -> float:
    """Dry start of a pass from a standstill: the distance to reach the pump's minimum speed at
    ``acc_mps2``, plus the on delay at that speed and ``DRY_START_MARGIN_M``; ``DRY_START_MIN_M``
    at least (also without an acceleration or a minimum speed), m.

    >>> round(dry_start_m(0.5, 1.0, 0.1), 2)
    1.4
    """
    if not acc_mps2 > 0.0 or min_speed_mps <= 0.0:
        return DRY_START_MIN_M
    return max(DRY_START_MIN_M, min_speed_mps**2 / (2.0 * acc_mps2) + min_speed_mps * on_delay_s + DRY_START_MARGIN_M)
