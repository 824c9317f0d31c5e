"""``sprayavoid sysid``: identify a vehicle's avoidance profile (docs/method.md §7)."""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import click

from ..avoidance.velocity import PAPER_LEVELS, PAPER_V_A_MPS
from ..errors import ConfigError
from ..io.files import check_writable_file, write_bytes_atomic
from ..sysid.identify import (
    DEFAULT_D_DR_M,
    DEFAULT_LEVELS,
    DEFAULT_SAFE_MULTIPLIER,
    DEFAULT_SPEEDS_MPS,
    DEFAULT_V_MAX_MPS,
    DEFAULT_V_MIN_MPS,
    check_drift_choice,
    check_grid,
    check_speed_range,
    identify,
)
from ..sysid.profile import Profile, drift_csv, drift_table_lines, write_profile
from ..vehicle.params import load_vehicle
from .common import ProgressLine, compile_notice, print_json, user_errors


def parse_floats(text: str, option: str, what: str, allowed: str) -> list[float]:
    """``"0.5,0.75, 1"`` → floats; anything else is a :class:`ConfigError` naming ``option``."""
    parts = [p.strip() for p in text.split(",")]
    if text.strip() == "" or all(p == "" for p in parts):
        raise ConfigError(f"needs at least one {what}, comma-separated; each must be in {allowed}", field=option)
    out = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise ConfigError(f"{p!r} is not a number; give comma-separated {what}s, each in {allowed}", field=option) from None
        if not math.isfinite(v):
            raise ConfigError(f"each {what} must be in {allowed}, got {p!r}", field=option)
        out.append(v)
    return out


def _paper_v_a(level: float) -> float | None:
    for p, v in zip(PAPER_LEVELS, PAPER_V_A_MPS, strict=True):
        if abs(p - level) < 1e-9:
            return v
    return None


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def summary(profile: Profile, files: dict[str, str]) -> dict:
    """The ``--json`` output."""
    return {
        "vehicle": profile.vehicle.name,
        "dynamics_hash": profile.vehicle.dynamics_hash,
        "d_dr_m": profile.d_dr_m,
        "d_dr_max_m": profile.d_dr_max_m,
        "drift_table": [{"level": r.level, "speed_mps": r.speed_mps, "drift_m": r.drift_m} for r in profile.drift],
        "v_a": [
            {"level": r.level, "v_a_mps": r.v_a_mps, "clipped": r.clipped, "clip_reason": r.clip_reason,
             "paper_v_a_mps": _paper_v_a(r.level)}
            for r in profile.v_a_rows
        ],
        "fit": {k: _finite_or_none(getattr(profile.fit, k)) for k in ("a", "b", "c", "d", "rmse")},
        "fallback": profile.fit.fallback,
        "fallback_reason": profile.fit.reason,
        "warnings": warnings_of(profile),
        "files": files,
    }


def warnings_of(profile: Profile) -> list[str]:
    """Things the user should know about the identification."""
    out = []
    for r in profile.v_a_rows:
        if r.clip_reason == "v_min":
            out.append(f"level {r.level:g}: Rule 2 gives {r.v_raw_mps:.3f} m/s < v_min; clipped to {r.v_a_mps:g} m/s, "
                       "so the drift at v_A exceeds d_DR")
        elif r.clip_reason == "v_max":
            out.append(f"level {r.level:g}: Rule 2 gives {r.v_raw_mps:.3f} m/s > v_max; clipped to {r.v_a_mps:g} m/s")
        elif r.clip_reason == "grid":
            out.append(f"level {r.level:g}: drift stays below d_DR up to the largest grid speed {r.v_raw_mps:g} m/s; "
                       "v_A is that speed (extend --speeds to find the true v_A)")
        if not r.monotone:
            out.append(f"level {r.level:g}: drift does not grow monotonically with speed (the running maximum was used)")
    for r in profile.drift:
        if r.status != "ok":
            out.append(f"level {r.level:g}, {r.speed_mps:g} m/s: {r.status} (no steady speed before the stop command)")
    return out


def _print_report(profile: Profile, files: dict[str, str]) -> None:
    click.echo(f"Drift distance d_DR(v, P_LQ), m — vehicle '{profile.vehicle.name}' (paper Table 3 layout)")
    for line in drift_table_lines(profile):
        click.echo("  " + line)
    click.echo("")
    click.echo(f"Avoidance velocity v_A (Rule 2, d_DR = {profile.d_dr_m:g} m, d_DRmax = {profile.d_dr_max_m:.3f} m, "
               f"range [{profile.v_min_mps:g}, {profile.v_max_mps:g}] m/s)")
    model = "PCHIP" if profile.fit.fallback else "Eq 28"
    click.echo(f"  {'level':>6} {'v_A m/s':>9} {model + ' m/s':>10} {'paper m/s':>10}  note")
    for r in profile.v_a_rows:
        paper = _paper_v_a(r.level)
        note = f"clipped ({r.clip_reason})" if r.clipped else ""
        click.echo(f"  {r.level:>6g} {r.v_a_mps:>9.3f} {profile.v_a(r.level):>10.3f} "
                   f"{(f'{paper:.2f}' if paper is not None else '—'):>10}  {note}")
    f = profile.fit
    click.echo("")
    click.echo(f"Eq 28 fit v_A = a e^(bP) + c e^(dP): a = {f.a:.5g}, b = {f.b:.5g}, c = {f.c:.5g}, d = {f.d:.5g}, "
               f"RMSE = {f.rmse:.4f} m/s")
    if f.fallback:
        click.echo(f"  fit is poor ({f.reason}): v_A(P) falls back to monotone (PCHIP) interpolation of the table")
    for w in warnings_of(profile):
        click.echo(f"warning: {w}")
    click.echo("")
    for k, v in files.items():
        click.echo(f"wrote {k}: {v}")


def output_paths(out: Path) -> dict[str, Path]:
    """Where the profile, the drift CSV and the figure go: PROFILE.toml, PROFILE.drift.csv, PROFILE.png."""
    stem = out.with_suffix("") if out.suffix.lower() == ".toml" else out
    return {"profile": out, "drift_csv": Path(f"{stem}.drift.csv"), "figure": Path(f"{stem}.png")}


@click.command("sysid")
@click.argument("vehicle_file", required=False, type=click.Path(dir_okay=False))
@click.option("--out", "out", required=True, type=click.Path(dir_okay=False), help="profile file to write (TOML)")
@click.option("--speeds", default=",".join(f"{s:g}" for s in DEFAULT_SPEEDS_MPS), show_default=True,
              help="lateral test speeds, m/s, comma-separated, each in (0, 20]")
@click.option("--levels", default=",".join(f"{p:g}" for p in DEFAULT_LEVELS), show_default=True,
              help="liquid levels, comma-separated, each in [0, 1]")
@click.option("--d-dr", "d_dr", type=float, default=DEFAULT_D_DR_M, show_default=True,
              help="d_DR, the allowed drift, m; must be < d_DRmax = d_s − l_DA cos α")
@click.option("--safe-multiplier", "multiplier", type=float, default=DEFAULT_SAFE_MULTIPLIER, show_default=True,
              help="x in d_s = x l_DA (Eq 16)")
@click.option("--v-min", "v_min", type=float, default=DEFAULT_V_MIN_MPS, show_default=True, help="lowest allowed v_A, m/s")
@click.option("--v-max", "v_max", type=float, default=DEFAULT_V_MAX_MPS, show_default=True, help="highest allowed v_A, m/s")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="processes (default: all cores)")
@click.option("--no-figure", is_flag=True, help="do not draw PROFILE.png")
@click.option("--progress/--no-progress", default=True, show_default=True, help="progress bar on stderr")
@click.option("--json", "as_json", is_flag=True, help="print a JSON object")
@user_errors
def sysid_command(
    vehicle_file: str | None, out: str, speeds: str, levels: str, d_dr: float, multiplier: float,
    v_min: float, v_max: float, workers: int | None, no_figure: bool, progress: bool, as_json: bool,
) -> None:
    """Identify the avoidance profile of VEHICLE_FILE (default: the paper's vehicle).

    Runs the drift test (steady lateral flight, then stop) on a speeds × levels grid in the
    real closed loop, picks v_A per level (largest speed whose drift ≤ d_DR), fits Eq 28 and
    writes PROFILE.toml, PROFILE.drift.csv and PROFILE.png.
    """
    # everything is checked before any flight starts (docs/method.md §11)
    vehicle = load_vehicle(vehicle_file)
    sp = parse_floats(speeds, "--speeds", "speed", "(0, 20] m/s")
    lv = parse_floats(levels, "--levels", "liquid level", "[0, 1]")
    sp, lv = check_grid(sp, lv, "--speeds", "--levels")
    check_drift_choice(vehicle, d_dr, multiplier, field="--d-dr")
    check_speed_range(v_min, v_max, ("--v-min", "--v-max"))
    paths = output_paths(Path(out))
    for p in paths.values():  # before any flight: an unwritable --out would fail only at the end
        check_writable_file(p)
    args = ["sprayavoid", "sysid", *([vehicle_file] if vehicle_file else []), "--out", out]
    args += ["--speeds", ",".join(f"{s:g}" for s in sp), "--levels", ",".join(f"{p:g}" for p in lv)]
    args += ["--d-dr", f"{d_dr:g}", "--safe-multiplier", f"{multiplier:g}", "--v-min", f"{v_min:g}", "--v-max", f"{v_max:g}"]
    cmd = " ".join(shlex.quote(a) for a in args)
    if not as_json:
        compile_notice()
    profile = identify(
        vehicle, sp, lv, d_dr, multiplier, v_min, v_max, workers=workers,
        progress=ProgressLine("drift tests") if progress else None, command=cmd,
    )
    write_profile(profile, paths["profile"])
    write_bytes_atomic(paths["drift_csv"], drift_csv(profile))
    files = {"profile": str(paths["profile"]), "drift_csv": str(paths["drift_csv"])}
    if not no_figure:
        from ..sysid.figures import save_profile_figure

        save_profile_figure(profile, paths["figure"])
        files["figure"] = str(paths["figure"])
    if as_json:
        print_json(summary(profile, files))
    else:
        _print_report(profile, files)
