"""``sprayavoid avoidance ...``: the distance rules for a vehicle, and the machine's transition table."""

from __future__ import annotations

import click

from ..avoidance.config import AvoidanceConfig, avoidance_params
from ..avoidance.options import AvoidanceOptions
from ..avoidance.table import render_markdown, render_mermaid
from ..avoidance.velocity import PAPER_REFERENCE, AvoidanceVelocity
from ..config import validate
from ..errors import ConfigError
from ..vehicle.params import Vehicle, load_vehicle
from ..vehicle.tank import check_level
from .common import level_option, print_json, print_table, user_errors

_OPTION_OF_FIELD = {"safe_distance_multiplier": "--x", "drift_m": "--d-dr"}


def resolve_velocity(vehicle: Vehicle, profile_file: str | None = None, reference: bool = False) -> AvoidanceVelocity:
    """v_A(P_LQ) for ``vehicle``: from ``profile_file``, else from the shipped profile (which only
    fits the paper's vehicle: any other vehicle gets a clear "run sysid" error), or the paper's
    reference values with ``reference`` (docs/method.md §7)."""
    from ..sysid.profile import default_profile, load_profile

    if reference and profile_file is not None:
        raise ConfigError("give --reference or --profile, not both (the paper's values replace any profile)",
                          field="--profile")
    if reference:
        return PAPER_REFERENCE
    if profile_file is not None:
        return load_profile(profile_file, vehicle).velocity()
    return default_profile(vehicle).velocity()


def params_summary(
    vehicle_file: str | None,
    liquid: float,
    speed: float,
    multiplier: float | None = None,
    drift_m: float | None = None,
    velocity: AvoidanceVelocity | None = None,
    profile_file: str | None = None,
    reference: bool = False,
) -> tuple[dict, list[str]]:
    """What ``avoidance params`` prints: every distance and time of docs/method.md §6.1 (see :func:`avoidance_params`),
    and warnings for the user."""
    vehicle = load_vehicle(vehicle_file)
    level = check_level(liquid, field="--liquid")
    raw = {}
    if multiplier is not None:
        raw["safe_distance_multiplier"] = multiplier
    if drift_m is not None:
        raw["drift_m"] = drift_m
    vel = resolve_velocity(vehicle, profile_file, reference) if velocity is None else velocity
    try:
        options = validate(AvoidanceOptions, raw)
        config = AvoidanceConfig.from_vehicle(vehicle, options, vel)
    except ConfigError as exc:  # name the command-line option the user typed
        opt = _OPTION_OF_FIELD.get((exc.field or "").removeprefix("avoidance."))
        if opt is None:
            raise
        raise ConfigError(exc.message, field=f"{opt} (avoidance.{exc.field.removeprefix('avoidance.')})") from None
    out = {"vehicle": vehicle.name}
    out.update(avoidance_params(config, level, speed, level_field="--liquid", speed_field="--speed"))
    warnings = []
    table_drift = getattr(vel, "drift_m", None)
    if table_drift is not None and abs(table_drift - config.drift_m) > 1e-9:
        warnings.append(
            f"v_A comes from a table identified for d_DR = {table_drift:g} m, not {config.drift_m:g} m; "
            "run system identification for this drift"
        )
    return out, warnings


@click.group("avoidance")
def avoidance_group() -> None:
    """Avoidance distance rules (Eqs 16–22, 29) and the 11-state machine (docs/method.md §6)."""


@avoidance_group.command("params")
@click.argument("vehicle_file", required=False, type=click.Path(dir_okay=False))
@level_option
@click.option("--speed", "speed", type=float, default=3.5, show_default=True, help="mission speed v_D, m/s")
@click.option("--x", "multiplier", type=float, default=None, help="safe-distance multiplier x (d_s = x l_DA); default 2")
@click.option("--d-dr", "drift_m", type=float, default=None, help="constant drift d_DR, m; default 0.59 (must be < d_DRmax)")
@click.option("--profile", "profile_file", type=click.Path(dir_okay=False), default=None,
              help="avoidance profile of the vehicle (default: the shipped profile of the paper vehicle)")
@click.option("--reference", is_flag=True, help="use the paper's reference v_A values instead of a profile")
@click.option("--json", "as_json", is_flag=True, help="print a JSON object")
@user_errors
def params(
    vehicle_file: str | None, liquid: float, speed: float, multiplier: float | None, drift_m: float | None,
    profile_file: str | None, reference: bool, as_json: bool,
) -> None:
    """d_s, d_SD, d_S1, d_DR, d_DRmax, t_TR, v_A and the trigger distance for VEHICLE_FILE
    (default: the paper's vehicle) at liquid level --liquid and mission speed --speed.
    v_A comes from the vehicle's avoidance profile (see ``sprayavoid sysid``)."""
    s, warnings = params_summary(vehicle_file, liquid, speed, multiplier, drift_m, profile_file=profile_file, reference=reference)
    for w in warnings:
        click.echo(f"warning: {w}", err=True)
    if as_json:
        print_json(s)
        return
    print_table(
        [
            ("liquid level P_LQ", f"{s['liquid_level']:.3f}"),
            ("mission speed v_D", f"{s['speed_mps']:.3f} m/s"),
            ("safe distance d_s (Eq 16)", f"{s['d_s_m']:.3f} m"),
            ("tilt limit θ_max (Eq 18, capped)", f"{s['theta_max_deg']:.2f}°"),
            ("slowdown distance d_SD (Eq 17)", f"{s['d_sd_m']:.3f} m"),
            ("first safe distance d_S1 (Eq 22)", f"{s['d_s1_m']:.3f} m"),
            ("trigger distance d_SD + d_S1", f"{s['trigger_distance_m']:.3f} m"),
            ("reaction allowance v · t_r", f"{s['reaction_distance_m']:.3f} m"),
            ("drift d_DR", f"{s['d_dr_m']:.3f} m"),
            ("max drift d_DRmax (Rule 1)", f"{s['d_dr_max_m']:.3f} m"),
            ("avoidance velocity v_A", f"{s['v_a_mps']:.3f} m/s ({s['v_a_source']})"),
            ("trigger time t_TR (Eq 29)", f"{s['t_tr_s']:.4f} s"),
        ],
        title=f"avoidance parameters, vehicle {s['vehicle']}",
    )


@avoidance_group.command("table")
@click.option("--format", "fmt", type=click.Choice(["markdown", "mermaid"]), default="markdown", show_default=True)
@user_errors
def table(fmt: str) -> None:
    """Print the state machine's transition table, generated from the code's own table."""
    click.echo(render_markdown() if fmt == "markdown" else render_mermaid(), nl=False)
