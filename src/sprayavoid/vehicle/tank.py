"""Tank and mass properties for any liquid level (paper Eqs 3–15, 18; docs/method.md §2, §3).

Positions are in the body frame (FLU) relative to the drone centre; the system centre of mass
lies on the body z axis, below the centre (negative). Inertia is about the system CoM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from .params import Vehicle


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass and inertia of the vehicle with a given liquid level.

    Attributes
    ----------
    level: liquid level P_LQ ∈ [0, 1] (Eq 3)
    mass_kg: total mass M = M_D + M_LQmax P_LQ (Eqs 4–5), kg
    liquid_mass_kg: M_L (Eq 4), kg
    liquid_com_z_m: CM_L, liquid CoM z below the drone centre (Eq 9), m
    com_z_m: CM_S, system CoM z relative to the drone centre (Eq 10, CM_D = 0), m
    inertia_kgm2: (I_x, I_y, I_z) about the system CoM (Eqs 13–15, Eq 14 corrected), kg m²
    """

    level: float
    mass_kg: float
    liquid_mass_kg: float
    liquid_com_z_m: float
    com_z_m: float
    inertia_kgm2: tuple[float, float, float]


def check_level(level: float, field: str = "liquid level") -> float:
    """Validate P_LQ ∈ [0, 1] (Eq 3)."""
    if not (isinstance(level, int | float) and math.isfinite(level) and 0.0 <= level <= 1.0):
        raise ConfigError(f"must be in [0, 1], got {level!r}", field=field)
    return float(level)


def mass_properties(vehicle: Vehicle, level: float) -> MassProperties:
    """Mass, CoM and inertia of ``vehicle`` at liquid level ``level`` (Eqs 3–15).

    The liquid is a rigid block of height h_T P_LQ resting on the tank bottom (Eqs 6–9).
    Erratum (docs/method.md §2): Eq 14 uses I_yD and I_yL (the paper prints the x terms).

    >>> from sprayavoid.vehicle.params import default_vehicle
    >>> mp = mass_properties(default_vehicle(), 0.5)
    >>> round(mp.mass_kg, 3), round(mp.com_z_m, 4)
    (36.0, -0.2)
    """
    P = check_level(level)
    f, t = vehicle.frame, vehicle.tank
    m_d = f.mass_kg
    m_l = t.capacity_kg * P  # Eq 4
    m = m_d + m_l  # Eq 5
    h_l = t.height_m * P
    i_xl = m_l * (h_l**2 + t.width_m**2) / 12.0  # Eq 6
    i_yl = m_l * (h_l**2 + t.length_m**2) / 12.0  # Eq 7
    i_zl = m_l * (t.length_m**2 + t.width_m**2) / 12.0  # Eq 8
    cm_l = -(t.offset_m + 0.5 * t.height_m - 0.5 * t.height_m * P)  # Eq 9 (simplified)
    cm_d = 0.0
    cm_s = (m_d * cm_d + m_l * cm_l) / m  # Eq 10
    d_sd = cm_s - cm_d  # Eq 11
    d_sl = cm_s - cm_l  # Eq 12
    i_xd, i_yd, i_zd = f.inertia_kgm2
    i_x = i_xd + m_d * d_sd**2 + i_xl + m_l * d_sl**2  # Eq 13
    i_y = i_yd + m_d * d_sd**2 + i_yl + m_l * d_sl**2  # Eq 14 (corrected)
    i_z = i_zd + i_zl  # Eq 15
    return MassProperties(P, m, m_l, cm_l, cm_s, (i_x, i_y, i_z))


def tilt_limit(dry_mass_kg: float, total_mass_kg: float, max_total_thrust_n: float, gravity_mps2: float = 9.8) -> float:
    """θ_max(P_LQ) = (M_D / M) · acos( sqrt(M g / u_Tmax) ) (Eq 18, with the square root), rad.

    Eq 19 as printed drops the square root (erratum, docs/method.md §2). No hard cap here (see
    :func:`effective_tilt_limit_rad`); :func:`tilt_limit_rad` is this for a vehicle file.

    Parameters
    ----------
    dry_mass_kg: M_D, kg
    total_mass_kg: M = M_D + M_LQmax P_LQ, kg
    max_total_thrust_n: u_Tmax = 4 u_max, N
    gravity_mps2: g, m/s²

    Raises
    ------
    ValueError: if M g ≥ u_Tmax (the vehicle cannot hover), or the ratio is not a number.
    """
    ratio = total_mass_kg * gravity_mps2 / max_total_thrust_n
    if not 0.0 <= ratio < 1.0:
        raise ValueError(f"cannot hover: M g / u_Tmax = {ratio:.3f} must be < 1")
    return (dry_mass_kg / total_mass_kg) * math.acos(math.sqrt(ratio))


def tilt_limit_rad(vehicle: Vehicle, level: float) -> float:
    """θ_max(P_LQ) = (M_D / M) · acos( sqrt(M g / u_Tmax) ) (Eq 18 with the square root), rad.

    Eq 19 as printed drops the square root (erratum, docs/method.md §2). The hard cap is *not* applied
    here; see :func:`effective_tilt_limit_rad`.

    >>> from sprayavoid.vehicle.params import default_vehicle
    >>> round(math.degrees(tilt_limit_rad(default_vehicle(), 0.1)), 1)
    42.3
    """
    P = check_level(level)
    m = vehicle.frame.mass_kg + vehicle.tank.capacity_kg * P
    try:
        return tilt_limit(vehicle.frame.mass_kg, m, vehicle.max_total_thrust_n, vehicle.gravity_mps2)
    except ValueError:
        raise ConfigError(
            f"cannot hover at liquid level {P:g}: weight {m * vehicle.gravity_mps2:.1f} N >= "
            f"max total thrust {vehicle.max_total_thrust_n:.1f} N",
            field="rotors.max_thrust_n",
        ) from None


def effective_tilt_limit_rad(vehicle: Vehicle, level: float) -> float:
    """The tilt the controller allows: min(θ_max(P_LQ), hard cap), rad."""
    return min(tilt_limit_rad(vehicle, level), math.radians(vehicle.limits.tilt_cap_deg))


def hover_thrust_n(vehicle: Vehicle, level: float) -> float:
    """Total thrust to hover, M g, N."""
    return mass_properties(vehicle, level).mass_kg * vehicle.gravity_mps2


def thrust_to_weight(vehicle: Vehicle, level: float) -> float:
    """u_Tmax / (M g), dimensionless."""
    return vehicle.max_total_thrust_n / hover_thrust_n(vehicle, level)
