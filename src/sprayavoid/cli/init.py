"""``sprayavoid init vehicle|scenario|sweep FILE``: write a commented template that validates."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import click

from ..errors import ConfigError
from ..io.files import check_writable_file, write_bytes_atomic
from .common import user_errors

#: what each kind's template is made of: (package data file, header added in front)
_VEHICLE_HEADER = """\
# A sprayavoid vehicle, written by `sprayavoid init vehicle` from the paper's vehicle (Table 2) with
# body drag: edit the numbers to your own drone. Every field, unit, range and default, the drag
# model and its sign convention: docs/vehicles.md. Check it with `sprayavoid vehicle show THIS_FILE`,
# then identify its avoidance profile (the drift the avoidance speed is chosen from):
#   sprayavoid sysid THIS_FILE --out THIS_FILE_WITHOUT_.toml.profile.toml
# and name both in a scenario (`vehicle = "..."`, `profile = "..."`).
#
"""
TEMPLATES = {
    "vehicle": (("vehicles", "paper_drag.toml"), _VEHICLE_HEADER),
    "scenario": (("templates", "scenario.toml"), ""),
    "sweep": (("templates", "sweep.toml"), ""),
}


def template_text(kind: str) -> str:
    """The text of the ``kind`` template (``vehicle``, ``scenario`` or ``sweep``)."""
    (folder, name), header = TEMPLATES[kind]
    text = resources.files("sprayavoid").joinpath("data", folder, name).read_text(encoding="utf-8")
    if kind == "vehicle":  # the shipped file's own header speaks of itself: keep from `name =` on
        text = text[text.index("\nname =") + 1 :].replace('name = "paper-table2-drag"', 'name = "my-vehicle"', 1)
    return header + text


def validate(kind: str, path: Path) -> None:
    """Load the written file as what it is (raises ConfigError when it does not validate)."""
    if kind == "vehicle":
        from ..vehicle.params import load_vehicle

        load_vehicle(path)
    elif kind == "scenario":
        from ..mission.scenario import load_scenario

        load_scenario(path)
    else:
        from ..experiments.sweep import plan

        plan(path)


@click.command("init")
@click.argument("kind", type=click.Choice(sorted(TEMPLATES)))
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--force", is_flag=True, help="overwrite FILE if it exists")
@user_errors
def init(kind: str, file: Path, force: bool) -> None:
    """Write a commented KIND template (vehicle, scenario or sweep) to FILE, ready to edit; it validates
    as written. An existing FILE is kept unless --force."""
    if file.exists() and not force:
        raise ConfigError("exists; choose another file or use --force to overwrite it", file=file)
    check_writable_file(file)
    write_bytes_atomic(file, template_text(kind))
    validate(kind, file)
    next_step = {
        "vehicle": f"sprayavoid vehicle show {file}",
        "scenario": f"sprayavoid run {file} --out out/{file.stem}",
        "sweep": f"sprayavoid sweep {file} --out out/{file.stem}",
    }[kind]
    click.echo(f"wrote {kind} template {file}; next: {next_step}", err=True)
