"""``sprayavoid fields ...``: generate randomized field scenarios (docs/campaign.md), import real ones (docs/fields.md)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import click

from ..errors import ConfigError
from ..mission.fields import KINDS, FieldOptions, options_from, write_fields
from .common import print_json, print_table, user_errors


def parse_range(text: str, option: str, integer: bool = False) -> tuple[float, float]:
    """``"5-8"`` or ``"5"`` → (min, max); anything else is a :class:`ConfigError` naming ``option``."""
    what = "integers" if integer else "numbers"
    parts = [p.strip() for p in text.strip().split("-")]
    if len(parts) == 1:
        parts = parts * 2
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = (int(p) if integer else float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{text!r}: give MIN-MAX or one value, non-negative {what} (e.g. 5-8)", field=option) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise ConfigError(f"{text!r}: give MIN-MAX with MIN <= MAX", field=option)
    return lo, hi


def parse_size(text: str) -> tuple[float, float]:
    """``"40"`` (40 × 40 m) or ``"40x30"`` (x × y) → (size_x_m, size_y_m)."""
    parts = [p.strip() for p in text.lower().split("x")]
    if len(parts) == 1:
        parts = parts * 2
    try:
        if len(parts) != 2:
            raise ValueError
        sx, sy = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"{text!r}: give SIZE (a square, m) or WIDTHxHEIGHT (e.g. 40x30)", field="--size-m") from None
    return sx, sy


def parse_kinds(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise ConfigError(f"{text!r}: give a comma-separated list of {', '.join(KINDS)}", field="--kinds")
    return kinds


_OPTION_OF_FIELD = {
    "size_x_m": "--size-m", "size_y_m": "--size-m", "path_gap_m": "--path-gap-m", "speed_mps": "--speed-mps",
    "altitude_m": "--altitude-m", "liquid_level": "--liquid", "kinds": "--kinds", "obstacles": "--obstacles",
    "min_spacing_m": "--min-spacing-m", "heights_m": "--height-m", "margin_m": "--margin-m",
    "route_fraction": "--route-fraction", "takeoff_clear_m": "--takeoff-clear-m", "time_limit_s": "--time-limit-s",
    "start_corner": "--start-corner",
}


def build_options(values: dict[str, Any]) -> FieldOptions:
    """Validate the options; a bad value is a :class:`ConfigError` naming the command-line option."""
    try:
        return options_from(values)
    except ConfigError as exc:
        field = exc.field.split(".")[0].split("[")[0] if exc.field else None
        raise ConfigError(exc.message.split("\n")[0], field=_OPTION_OF_FIELD.get(field or "", exc.field)) from None


@click.group("fields")
def fields_group() -> None:
    """Generate randomized field scenarios, or import a real field from a GIS file."""


@fields_group.command("generate")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True, help="output folder")
@click.option("--count", type=click.IntRange(min=1, max=1_000_000), default=10, show_default=True, help="fields to write")
@click.option("--seed", type=click.IntRange(min=0, max=2**63 - 1), default=0, show_default=True, help="seed of the fields")
@click.option("--size-m", "size", default="40", show_default=True, help="field SIZE (square) or WIDTHxHEIGHT, m")
@click.option("--path-gap-m", "path_gap", type=float, default=3.0, show_default=True, help="line spacing L_SP, m")
@click.option("--speed-mps", "speed", type=float, default=3.5, show_default=True, help="mission speed v_D, m/s")
@click.option("--altitude-m", "altitude", type=float, default=3.0, show_default=True, help="flight altitude, m")
@click.option("--liquid", type=float, default=0.1, show_default=True, help="liquid level P_LQ in [0, 1]")
@click.option("--kinds", default=",".join(KINDS), show_default=True, help="obstacle kinds, comma-separated")
@click.option("--obstacles", "count_range", default="5-8", show_default=True, help="obstacles per field, MIN-MAX")
@click.option("--min-spacing-m", "spacing", type=float, default=6.0, show_default=True,
              help="gap between obstacle footprints (between clusters with --clusters), m")
@click.option("--clusters", is_flag=True, help="dense clusters: groups of 2-4 obstacles 2-4 m apart")
@click.option("--height-m", "heights", default="1-8", show_default=True, help="obstacle heights MIN-MAX, m")
@click.option("--margin-m", "margin", type=float, default=3.0, show_default=True,
              help="band around the field obstacles may stand in, m")
@click.option("--route-fraction", type=float, default=0.3, show_default=True,
              help="share of obstacles placed near line ends and connecting legs")
@click.option("--takeoff-clear-m", "takeoff_clear", type=float, default=4.0, show_default=True,
              help="clear radius around the takeoff point, m")
@click.option("--start-corner", type=click.Choice(["sw", "se", "nw", "ne"]), default="sw", show_default=True)
@click.option("--time-limit-s", "time_limit", type=float, default=None, help="simulated-time limit per mission, s")
@click.option("--json", "as_json", is_flag=True, help="print a JSON object (files, seed, options)")
@click.option("--quiet", is_flag=True)
@user_errors
def generate(out: Path, count: int, seed: int, size: str, path_gap: float, speed: float, altitude: float, liquid: float,
             kinds: str, count_range: str, spacing: float, clusters: bool, heights: str, margin: float,
             route_fraction: float, takeoff_clear: float, start_corner: str, time_limit: float | None,
             as_json: bool, quiet: bool) -> None:
    """Write COUNT random field scenarios (field_00000.toml, ...) to --out; the same seed and options
    give the same files byte for byte."""
    sx, sy = parse_size(size)
    options = build_options({
        "size_x_m": sx, "size_y_m": sy, "path_gap_m": path_gap, "speed_mps": speed, "altitude_m": altitude,
        "liquid_level": liquid, "kinds": parse_kinds(kinds), "obstacles": parse_range(count_range, "--obstacles", integer=True),
        "min_spacing_m": spacing, "clusters": clusters, "heights_m": parse_range(heights, "--height-m"), "margin_m": margin,
        "route_fraction": route_fraction, "takeoff_clear_m": takeoff_clear, "start_corner": start_corner,
        "time_limit_s": time_limit,
    })
    tty = sys.stderr.isatty() and not quiet and not as_json

    def progress(done: int, total: int) -> None:
        if tty:
            click.echo(f"\r  {done}/{total} fields", nl=False, err=True)

    try:
        paths = write_fields(out, count, seed, options, progress=progress)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--obstacles") from None
    finally:
        if tty:
            click.echo("", err=True)
    if as_json:
        print_json({"out": str(out), "count": len(paths), "seed": seed, "files": [str(p) for p in paths],
                    "options": options.model_dump(mode="json")})
    elif not quiet:
        print_table(
            [("fields", str(len(paths))), ("seed", str(seed)), ("first / last", f"{paths[0].name} / {paths[-1].name}"),
             ("written", str(out))],
            title=f"random {'cluster' if clusters else 'sparse'} fields {sx:g} x {sy:g} m",
        )


def parse_direction(text: str) -> float | str:
    """``auto`` or a number of degrees."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{text!r}: give auto or a direction in degrees (-360 … 360)", field="--direction") from None
    if not (math.isfinite(v) and -360.0 <= v <= 360.0):
        raise ConfigError(f"{text!r}: allowed range -360 … 360 deg, or auto", field="--direction")
    return v


@fields_group.command("import")
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="scenario file to write")
@click.option("--crs", default=None,
              help="CRS of the file's coordinates, e.g. EPSG:32632 (default: the file's own, else EPSG:4326)")
@click.option("--gap", "gap", type=float, default=3.0, show_default=True, help="line spacing and swath L_SP, m")
@click.option("--altitude", "altitude", type=float, default=3.0, show_default=True, help="flight altitude, m")
@click.option("--speed", "speed", type=float, default=3.5, show_default=True, help="mission speed v_D, m/s")
@click.option("--direction", "direction", default="auto", show_default=True, help="line direction: auto or DEG (CCW from east)")
@click.option("--edge-offset", "edge_offset", type=float, default=0.0, show_default=True,
              help="headland: outermost lines' distance from the field edge, m")
@click.option("--vehicle", "vehicle", default=None, help="vehicle file, as written into the scenario (default: shipped)")
@click.option("--liquid", type=float, default=0.1, show_default=True, help="liquid level P_LQ in [0, 1]")
@click.option("--start-corner", type=click.Choice(["sw", "se", "nw", "ne"]), default="sw", show_default=True)
@click.option("--keep-out", "keep_out", multiple=True, type=click.Path(dir_okay=False, path_type=Path),
              help="GIS file of keep-out polygons (repeatable)")
@click.option("--obstacles", "obstacles", multiple=True, type=click.Path(dir_okay=False, path_type=Path),
              help="GIS file of known obstacles: points (diameter_m) or polygons, with height_m (repeatable)")
@click.option("--obstacle-diameter", "ob_diameter", type=float, default=0.5, show_default=True,
              help="diameter of point obstacles without a diameter_m property, m")
@click.option("--obstacle-height", "ob_height", type=float, default=6.0, show_default=True,
              help="height of obstacles without a height_m property, m")
@click.option("--part", type=int, default=None, help="which part of a MultiPolygon field to import (0, 1, ...)")
@click.option("--name", default="", help="scenario name (default: the file name)")
@click.option("--json", "as_json", is_flag=True, help="print a JSON object (file, origin, lines, cells)")
@user_errors
def import_(file: Path, out: Path, crs: str | None, gap: float, altitude: float, speed: float, direction: str, edge_offset: float,
            vehicle: str | None, liquid: float, start_corner: str, keep_out: tuple[Path, ...], obstacles: tuple[Path, ...],
            ob_diameter: float, ob_height: float, part: int | None, name: str, as_json: bool) -> None:
    """Import a field from a GeoJSON, KML or WKT FILE (lon/lat, or a projected CRS with --crs) into a
    scenario with a coverage route: local ENU metres around the field's centre, origin recorded in [geo]."""
    import tomllib

    from ..io.files import write_bytes_atomic
    from ..mission.fields import to_toml
    from ..mission.gis import import_field, scenario_table
    from ..mission.scenario import scenario_from_dict

    imported = import_field(file, crs=crs, keep_out_files=keep_out, obstacle_files=obstacles,
                            obstacle_diameter_m=ob_diameter, obstacle_height_m=ob_height, part=part)
    raw = scenario_table(imported, path_gap_m=gap, altitude_m=altitude, speed_mps=speed, direction=parse_direction(direction),
                         liquid_level=liquid, edge_offset_m=edge_offset, vehicle=vehicle, name=name, start_corner=start_corner)
    text = to_toml(raw, [f"Imported by sprayavoid fields import from {file.name} ({imported.frame.source_crs}).",
                         "x east, y north in metres from the [geo] origin (WGS84, ground level)."])
    option_of = {"mission.boustrophedon.path_gap_m": "--gap", "mission.boustrophedon.altitude_m": "--altitude",
                 "mission.speed_mps": "--speed", "liquid_level": "--liquid",
                 "mission.boustrophedon.edge_offset_m": "--edge-offset"}
    try:
        sc = scenario_from_dict(tomllib.loads(text), base_dir=out.resolve().parent, file=out)
    except ConfigError as exc:
        if exc.field in option_of:
            raise ConfigError(exc.message.split("\n")[0], field=option_of[exc.field]) from None
        raise ConfigError(exc.message.split("\n")[0], file=file, field=exc.field) from None
    write_bytes_atomic(out, text)
    plan = sc.coverage_plan()
    m = sc.mission()
    info = {"out": str(out), "origin_lon_deg": imported.frame.origin_lon_deg, "origin_lat_deg": imported.frame.origin_lat_deg,
            "area_m2": round(float(imported.polygon().area), 2), "keep_out_zones": len(imported.holes_m),
            "obstacles": len(imported.obstacles), "waypoints": m.n_waypoints,
            "cells": len(plan.cells) if plan is not None else 1,
            "direction_deg": plan.direction_deg if plan is not None else None}
    if as_json:
        print_json(info)
    else:
        print_table([(k, str(v)) for k, v in info.items() if k != "out"] + [("written", str(out))],
                    title=f"field {file.name} imported")
