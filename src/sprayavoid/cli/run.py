"""``sprayavoid run`` and ``sprayavoid demo``: fly a scenario and write its results."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from ..app.run import RUN_FILES, run_scenario, write_outcome
from ..config import read_toml
from ..errors import ConfigError
from ..io.files import OutputLock, prepare_output_folder
from ..mission.scenario import list_shipped_scenarios, load_scenario, shipped_scenario_path, shipped_scenarios_dir
from .common import compile_notice, print_json, print_table, user_errors


class Progress:
    """A one-line progress display on stderr (simulated time, state), at most 10 updates/s."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def __call__(self, t: float, limit: float, state: str) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        click.echo(f"\r  simulating t = {t:7.1f} s (limit {limit:.0f} s)  state {state:<3}", nl=False, err=True)

    def close(self) -> None:
        if self.enabled:
            click.echo("\r" + " " * 60 + "\r", nl=False, err=True)


def _fmt(v, unit: str = "", digits: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}{unit}"
    return f"{v}{unit}"


def _sides(n: int, sides: list[str], shown: int = 8) -> str:
    """The avoidance count and sides: every side up to ``shown`` of them, else the count per side
    (a fine-gap mission can avoid a thousand times; its table must stay one line)."""
    if len(sides) <= shown:
        return f"{n} {sides}"
    counts = ", ".join(f"{side} {sides.count(side)}" for side in sorted(set(sides)))
    return f"{n} ({counts})"


def resolve_scenario(arg: str | Path) -> Path:
    """A scenario file, or the name of a shipped scenario (``demo``, ``paper/segment1``) when no
    such file exists; neither is one clear error pointing at ``sprayavoid scenarios``."""
    p = Path(arg)
    if p.exists():
        return p
    names = list_shipped_scenarios()
    name = str(arg)[:-5] if str(arg).endswith(".toml") else str(arg)
    if name in names:
        return shipped_scenario_path(name)
    raise ConfigError(
        "file not found, and no shipped scenario has this name (list them with `sprayavoid scenarios`)", file=p
    )


def fly_and_report(scenario_path: Path, out: Path, liquid: float | None, sets: tuple[str, ...], csv: bool,
                   figures: bool, quiet: bool, force: bool = False, as_json: bool = False) -> dict:
    scenario = load_scenario(scenario_path, overrides=list(sets), liquid=liquid)
    if not quiet:
        compile_notice()
    # before the flight (an unwritable --out would fail only at the end): the lock checks the folder
    # can be written and keeps a second process out; stale temporaries of a killed run are removed
    with OutputLock(out):
        prepare_output_folder(out, RUN_FILES, force)
        return _fly_and_report(scenario, scenario_path, out, csv, figures, quiet, as_json)


def _fly_and_report(scenario, scenario_path: Path, out: Path, csv: bool, figures: bool, quiet: bool,
                    as_json: bool) -> dict:
    if not quiet:
        click.echo(f"scenario {scenario.name} ({scenario_path}), liquid {scenario.liquid_level:.2f}, "
                   f"{len(scenario.mission().legs)} legs, {len(scenario.obstacles)} obstacles", err=True)
    progress = Progress(not quiet)
    try:
        outcome = run_scenario(scenario, progress=progress)
    finally:
        progress.close()
    paths = write_outcome(outcome, out, csv=csv, figures=figures)
    s = outcome.summary
    if as_json:
        print_json({"summary": s, "written": {k: str(v) for k, v in paths.items()}})
    elif not quiet:
        print_table(
            [
                ("status", f"{s['status']} ({s['reason']})"),
                ("mission time", _fmt(s["mission_time_s"], " s", 1)),
                ("length actual / ideal", f"{_fmt(s['actual_length_m'], ' m')} / {_fmt(s['ideal_length_m'], ' m')}"),
                ("coverage", _fmt(s["coverage_pct"], " %")),
                ("avoidances", _sides(s["avoidances"], s["avoidance_sides"])),
                ("min clearance", _fmt(s["min_clearance_m"], " m")),
                ("min body clearance", f"{_fmt(s.get('min_body_clearance_m'), ' m')} ({s.get('min_body_clearance_part')})"),
                ("collisions", str(s["collisions"]) + (f" ({s['contact_part']})" if s.get("contact_part") else "")),
                ("shield", f"{s.get('shield_interventions', 0)} interventions, {s.get('shield_active_s', 0.0):.1f} s"),
                ("flown over", ", ".join(f"{f['obstacle']} ({_fmt(f['vertical_clearance_m'], ' m')} clear)"
                                         for f in s.get("flown_over", [])) or "none"),
                ("y max move / z max fall", f"{_fmt(s['y_max_move_cm'], ' cm', 1)} / {_fmt(s['max_z_fall_cm'], ' cm', 1)}"),
                ("simulated / wall", f"{s['sim_time_s']:.1f} s / {s['wall_time_s']:.3f} s (rtf {s['rtf']:.0f})"),
                ("written", ", ".join(str(p) for p in paths.values())),
            ],
            title="result",
        )
    return s


@click.command("run")
@click.argument("scenario")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True, help="output folder")
@click.option("--liquid", type=float, default=None, help="override the liquid level P_LQ in [0, 1]")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a scenario field (TOML value), repeatable")
@click.option("--csv", is_flag=True, help="also write log.csv")
@click.option("--no-figures", is_flag=True, help="skip the figures")
@click.option("--quiet", is_flag=True, help="no progress and no result table")
@click.option("--force", is_flag=True, help="replace an earlier result in --out (a folder holding other files is still refused)")
@click.option("--json", "as_json", is_flag=True, help="print {summary, written} as JSON on stdout instead of the table")
@user_errors
def run(scenario: str, out: Path, liquid: float | None, sets: tuple[str, ...], csv: bool, no_figures: bool, quiet: bool,
        force: bool, as_json: bool) -> None:
    """Fly SCENARIO (a .toml file, or a shipped name such as `demo`: see `sprayavoid scenarios`) in closed
    loop and write summary.json, log.parquet, trajectory.parquet and figures to --out, which must be a new
    or empty folder (--force replaces an earlier result). Exit 0 when the mission completed, 1 when it
    did not (collision, blocked, timeout), 2 on bad input, 130 when interrupted."""
    s = fly_and_report(resolve_scenario(scenario), out, liquid, sets, csv, not no_figures, quiet, force, as_json)
    if s["status"] != "completed":
        sys.exit(1)


@click.command("demo")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=Path("out/demo"), show_default=True)
@user_errors
def demo(out: Path) -> None:
    """Fly the shipped demo scenario (the paper's Segment 1 at 10 %) and write its results (an earlier
    demo result in --out is replaced)."""
    s = fly_and_report(shipped_scenario_path("demo"), out, None, (), False, True, False, force=True)
    if s["status"] != "completed":
        sys.exit(1)


@click.command("scenarios")
@click.option("--json", "as_json", is_flag=True, help="print a JSON list of {name, description, file}")
@user_errors
def scenarios(as_json: bool) -> None:
    """List the shipped scenarios (names for `run`, `sweep` and the experiments), one line each."""
    root = shipped_scenarios_dir()
    rows = []
    for name in list_shipped_scenarios():
        path = root / f"{name}.toml"
        try:
            description = str(read_toml(path).get("description", ""))
        except ConfigError:
            description = ""
        rows.append({"name": name, "description": description, "file": str(path)})
    if as_json:
        print_json(rows)
        return
    width = max((len(r["name"]) for r in rows), default=0)
    for r in rows:
        click.echo(f"{r['name']:<{width}}  {r['description']}".rstrip())
