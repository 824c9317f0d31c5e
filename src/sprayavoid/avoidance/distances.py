"""Distance and time rules of the avoidance method (paper Eqs 16–22, 29; docs/method.md §6.1).

Pure functions of floats in SI units (m, s, rad, kg, N). They never read files or
vehicles, so the state machine, the CLI and the reports all use the same formulas. The
convenience :func:`slowdown_distance_for` takes a :class:`~sprayavoid.vehicle.params.Vehicle`.

>>> round(first_safe_distance(safe_distance(0.5, 2.0), math.radians(25.0)), 2)
2.14
>>> round(max_drift(1.0, 0.5, math.radians(45.0)), 3)
0.646
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..errors import ConfigError

if TYPE_CHECKING:
    from ..vehicle.params import Vehicle


def safe_distance(arm_length_m: float, multiplier: float = 2.0) -> float:
    """Safe distance d_s = x l_DA (Eq 16), m.

    Parameters
    ----------
    arm_length_m: l_DA, drone centre to rotor, m
    multiplier: x, user-set (paper: 2 → d_s = 1 m for l_DA = 0.5 m), dimensionless
    """
    return multiplier * arm_length_m


def slowdown_distance(speed_mps: float, tilt_limit_rad: float, gravity_mps2: float = 9.8) -> float:
    """Slowdown distance d_SD = v_D² / (2 g tan θ_max) (Eq 17), m.

    Constant deceleration a = g tan θ_max from the mission speed v_D. Pass the *effective*
    tilt limit min(θ_max(P_LQ), hard cap) — the tilt the controller actually allows (see
    :func:`slowdown_distance_for`).

    Parameters
    ----------
    speed_mps: v_D, the current mission speed, m/s (its magnitude is used)
    tilt_limit_rad: θ_max, in (0, π/2), rad
    gravity_mps2: g, m/s²
    """
    if not 0.0 < tilt_limit_rad < 0.5 * math.pi:
        raise ValueError(f"tilt limit must be in (0, 90°), got {math.degrees(tilt_limit_rad):g}°")
    return speed_mps * speed_mps / (2.0 * gravity_mps2 * math.tan(tilt_limit_rad))


def slowdown_distance_for(vehicle: Vehicle, level: float, speed_mps: float) -> float:
    """d_SD for ``vehicle`` at liquid level P_LQ and mission speed v_D (Eqs 17–19), m.

    θ_max comes from :func:`sprayavoid.vehicle.tank.effective_tilt_limit_rad`, i.e.
    min(θ_max(P_LQ) by Eq 18, the vehicle's hard tilt cap): the controller never tilts
    beyond the cap, so a deceleration computed from a larger θ_max would be optimistic. For
    the paper vehicle θ_max(P_LQ) ≤ 42.3° < 45° cap at every level ≥ 0.1, so the paper's
    numbers are unchanged (10 %, 3.5 m/s: θ_max = 42.3°, d_SD = 0.69 m).

    >>> from sprayavoid.vehicle.params import default_vehicle
    >>> round(slowdown_distance_for(default_vehicle(), 0.1, 3.5), 2)
    0.69
    """
    from ..vehicle.tank import effective_tilt_limit_rad

    return slowdown_distance(speed_mps, effective_tilt_limit_rad(vehicle, level), vehicle.gravity_mps2)


def first_safe_distance(safe_distance_m: float, half_fov_rad: float) -> float:
    """First safe distance d_S1 = d_s / tan φ_max (Eq 22), m.

    Parameters
    ----------
    safe_distance_m: d_s, m
    half_fov_rad: φ_max, half the radar's horizontal field of view, in (0, π/2), rad
        (paper: 25° → d_S1 = 2.14 m for d_s = 1 m)
    """
    if not 0.0 < half_fov_rad < 0.5 * math.pi:
        raise ValueError(f"half field of view must be in (0, 90°), got {math.degrees(half_fov_rad):g}°")
    return safe_distance_m / math.tan(half_fov_rad)


def max_drift(safe_distance_m: float, arm_length_m: float, arm_angle_rad: float) -> float:
    """Maximum allowed drift d_DRmax = d_s − l_DA cos α (Rule 1 with δ = α), m.

    The distance between the arm tip and the safe-distance line when the vehicle centre is
    beside the obstacle edge (paper vehicle: 1 − 0.5 cos 45° = 0.646 m).
    """
    return safe_distance_m - arm_length_m * math.cos(arm_angle_rad)


def check_drift(drift_m: float, max_drift_m: float, field: str = "avoidance.drift_m") -> float:
    """Validate the chosen constant drift: 0 < d_DR < d_DRmax (Rule 1), m.

    Raises
    ------
    ConfigError: naming ``field`` and the allowed range.
    """
    if max_drift_m <= 0.0:
        raise ConfigError(
            f"no drift is allowed: d_DRmax = d_s − l_DA cos α = {max_drift_m:.3f} m <= 0; "
            "increase avoidance.safe_distance_multiplier",
            field=field,
        )
    if not (math.isfinite(drift_m) and 0.0 < drift_m < max_drift_m):
        raise ConfigError(
            f"must be in (0, {max_drift_m:.4g}) m (d_DRmax = d_s − l_DA cos α), got {drift_m!r}",
            field=field,
        )
    return float(drift_m)


def trigger_time(safe_distance_m: float, arm_length_m: float, arm_angle_rad: float, drift_m: float, v_a_mps: float) -> float:
    """Trigger time t_TR = ((d_s − l_DA cos α) − d_DR) / v_A (Eq 29), s.

    The extra time the vehicle keeps its velocity in q5 and q8 so that, with the drift d_DR
    that follows the stop, it moves exactly d_DRmax beyond the point where the lasers lost
    the obstacle.

    Parameters
    ----------
    safe_distance_m: d_s, m
    arm_length_m: l_DA, m
    arm_angle_rad: α, rad
    drift_m: d_DR, m (must be < d_DRmax, see :func:`check_drift`)
    v_a_mps: v_A > 0, m/s
    """
    if not v_a_mps > 0.0:
        raise ValueError(f"avoidance velocity must be > 0, got {v_a_mps!r}")
    return (max_drift(safe_distance_m, arm_length_m, arm_angle_rad) - drift_m) / v_a_mps


def lateral_offset(range_m: float, azimuth_rad: float) -> float:
    """d_b = d0 sin φ (Eq 20), m; positive when the obstacle is on the left."""
    return range_m * math.sin(azimuth_rad)


def forward_offset(range_m: float, azimuth_rad: float) -> float:
    """d_c = d0 cos φ (Eq 21), m."""
    return range_m * math.cos(azimuth_rad)
