"""``sprayavoid vehicle ...``: inspect vehicle files."""

from __future__ import annotations

import math

import click

from ..vehicle.params import load_vehicle
from ..vehicle.tank import (
    check_level,
    hover_thrust_n,
    mass_properties,
    thrust_to_weight,
    tilt_limit_rad,
)
from .common import level_option, print_json, print_table, user_errors


def vehicle_summary(vehicle_file: str | None, liquid: float) -> dict:
    """The derived properties of a vehicle at a liquid level, as printed by ``vehicle show``."""
    vehicle = load_vehicle(vehicle_file)
    level = check_level(liquid, field="--liquid")
    mp = mass_properties(vehicle, level)
    return {
        "name": vehicle.name,
        "liquid_level": level,
        "mass_kg": mp.mass_kg,
        "com_z_m": mp.com_z_m,
        "inertia_kgm2": list(mp.inertia_kgm2),
        "theta_max_deg": math.degrees(tilt_limit_rad(vehicle, level)),
        "tilt_cap_deg": vehicle.limits.tilt_cap_deg,
        "hover_thrust_n": hover_thrust_n(vehicle, level),
        "thrust_to_weight": thrust_to_weight(vehicle, level),
        "dynamics_hash": vehicle.dynamics_hash(),
    }


@click.group("vehicle")
def vehicle_group() -> None:
    """Inspect vehicle files."""


@vehicle_group.command("show")
@click.argument("vehicle_file", required=False, type=click.Path(dir_okay=False))
@level_option
@click.option("--json", "as_json", is_flag=True, help="print a JSON object")
@user_errors
def show(vehicle_file: str | None, liquid: float, as_json: bool) -> None:
    """Mass, CoM, inertia, tilt limit and thrust of VEHICLE_FILE (default: the paper's vehicle)."""
    s = vehicle_summary(vehicle_file, liquid)
    if as_json:
        print_json(s)
        return
    ix, iy, iz = s["inertia_kgm2"]
    print_table(
        [
            ("liquid level", f"{s['liquid_level']:.3f}"),
            ("mass", f"{s['mass_kg']:.3f} kg"),
            ("CoM z (below centre < 0)", f"{s['com_z_m']:.4f} m"),
            ("inertia Ixx, Iyy, Izz", f"{ix:.4f}, {iy:.4f}, {iz:.4f} kg m²"),
            ("θ_max (Eq 18)", f"{s['theta_max_deg']:.2f}° (hard cap {s['tilt_cap_deg']:.1f}°)"),
            ("hover thrust", f"{s['hover_thrust_n']:.1f} N"),
            ("thrust-to-weight", f"{s['thrust_to_weight']:.3f}"),
        ],
        title=f"vehicle {s['name']}",
    )
