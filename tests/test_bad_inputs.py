"""Bad input, every file type and command (issue 13): one line, exit 2, the file and the field
named, the allowed range given, no traceback, and no work started.

The file cases are derived from the schemas themselves: every bounded number of the vehicle,
scenario, avoidance, sensor-noise, sprayer and sweep models is set just beyond each of its
bounds, to NaN and to text; every strict boolean to ``"yes"``; every choice to a word it does not
allow. ``docs/errors.md`` is the table of these cases with the message each gets; it is checked
here and rewritten with ``SPRAYAVOID_WRITE_ERRORS_DOC=1 python -m pytest tests/test_bad_inputs.py``.
"""

from __future__ import annotations

import os
import re
import typing
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner
from pydantic import BaseModel

from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.cli.main import cli
from sprayavoid.mission.scenario import MissionSpec, SimOptions, SprayerSpec, shipped_scenario_path
from sprayavoid.report.option_tables import field_bounds
from sprayavoid.sensors.noise import SensorNoise
from sprayavoid.vehicle.gains import ControlGains
from sprayavoid.vehicle.params import Drag, Frame, Limits, Rotors, Tank, default_vehicle_path
from sprayavoid.vehicle.sensor_specs import LaserConfig, RadarConfig

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "errors.md"


@dataclass(frozen=True)
class Case:
    """One bad input: the file kind, the dotted field, the TOML value written, why it is bad."""

    kind: str  # "vehicle" | "scenario"
    field: str  # dotted path, e.g. "frame.mass_kg"
    value: str  # TOML text of the value
    why: str

    @property
    def id(self) -> str:
        return f"{self.kind}:{self.field}={self.value}"


def _beyond(name: str, bound: float, is_int: bool) -> str:
    step = 1 if is_int else max(abs(bound) * 0.01, 1e-3)
    v = {"gt": bound, "ge": bound - step, "lt": bound, "le": bound + step}[name]
    return str(int(v)) if is_int else repr(float(v))


def _model_cases(kind: str, table: str, model: type[BaseModel]) -> list[Case]:
    cases = []
    for name, info in model.model_fields.items():
        ann = info.annotation
        field = f"{table}.{name}" if table else name
        origin = typing.get_origin(ann)
        if ann is bool:
            cases.append(Case(kind, field, '"yes"', "a boolean must be true or false"))
        elif origin is typing.Literal:
            cases.append(Case(kind, field, '"no-such-choice"', f"one of {list(typing.get_args(ann))}"))
        elif ann in (float, int):
            for bname, bound in field_bounds(info).items():
                cases.append(Case(kind, field, _beyond(bname, bound, ann is int), f"must be {bname} {bound:g}"))
            if ann is float:
                cases.append(Case(kind, field, "nan", "not a number"))
            cases.append(Case(kind, field, '"ten"', "text where a number belongs"))
    return cases


VEHICLE_TABLES = {
    "frame": Frame, "rotors": Rotors, "tank": Tank, "limits": Limits, "drag": Drag, "control": ControlGains,
    "sensors.radar": RadarConfig, "sensors.lasers": LaserConfig,
}
SCENARIO_TABLES = {
    "mission": MissionSpec, "avoidance": AvoidanceOptions, "sensor_noise": SensorNoise, "sprayer": SprayerSpec,
    "sim": SimOptions,
}
CASES = [c for t, m in VEHICLE_TABLES.items() for c in _model_cases("vehicle", t, m)]
CASES += [c for t, m in SCENARIO_TABLES.items() for c in _model_cases("scenario", t, m)]
CASES += [
    Case("scenario", "liquid_level", "1.5", "must be le 1"),
    Case("scenario", "liquid_level", "-0.1", "must be ge 0"),
    Case("scenario", "liquid_level", "nan", "not a number"),
    Case("scenario", "seed", "-1", "must be ge 0"),
    Case("scenario", "time_limit_s", "0.0", "must be gt 0"),
    Case("scenario", "time_limit_s", "1e7", "must be le 1e6"),
    Case("scenario", "no_such_key", "1", "an unknown key (a typo) is an error, not ignored"),
    Case("vehicle", "frame.no_such_key", "1", "an unknown key (a typo) is an error, not ignored"),
    Case("vehicle", "gravity_mps2", "0.0", "must be gt 0"),
]


def _set(text: str, field: str, value: str) -> str:
    """``text`` (a TOML file) with ``field`` (dotted: table.key) set to ``value``: the key's line
    replaced in its table, added under the table's header, or a new table appended."""
    table, _, key = field.rpartition(".")
    lines = text.splitlines()
    header = f"[{table}]" if table else None
    start = 0
    if header is not None:
        idx = [i for i, ln in enumerate(lines) if ln.strip() == header]
        if not idx:
            return text.rstrip("\n") + f"\n\n{header}\n{key} = {value}\n"
        start = idx[0] + 1
    is_header = re.compile(r"^\[\[?[A-Za-z0-9_.]+\]\]?\s*(#.*)?$")
    end = next((i for i in range(start, len(lines)) if is_header.match(lines[i])), len(lines))
    pat = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for i in range(start, end):
        if pat.match(lines[i]):
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n"
    lines.insert(start, f"{key} = {value}")
    return "\n".join(lines) + "\n"


def _invoke(case: Case, tmp_path: Path):
    if case.kind == "vehicle":
        p = tmp_path / "vehicle.toml"
        p.write_text(_set(default_vehicle_path().read_text(encoding="utf-8"), case.field, case.value), encoding="utf-8")
        return p, CliRunner().invoke(cli, ["vehicle", "show", str(p)])
    p = tmp_path / "scenario.toml"
    p.write_text(_set(shipped_scenario_path("demo").read_text(encoding="utf-8"), case.field, case.value), encoding="utf-8")
    return p, CliRunner().invoke(cli, ["run", str(p), "--out", str(tmp_path / "out"), "--quiet"])


def _message(r, p: Path) -> str:
    return r.output.strip().replace(str(p), p.name)


def test_there_are_at_least_150_cases():
    assert len(CASES) + len(COMMANDS) >= 150, len(CASES)
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_a_bad_value_is_one_line_naming_the_file_and_the_field(case, tmp_path, no_flight):
    p, r = _invoke(case, tmp_path)
    assert r.exit_code == 2, (case, r.output)
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in r.output, r.output
    assert str(p) in lines[0], lines[0]
    leaf = case.field.rpartition(".")[2]
    assert leaf in lines[0], lines[0]  # the field is named
    if case.value == "nan":
        assert "not a number" in lines[0]
    if case.why.startswith("must be"):  # the allowed bound is given: "… than 0", "… or equal to 20"
        m = re.search(r"(?:than|equal to) (-?[0-9.e+-]+)", lines[0])
        assert m and float(m.group(1)) == pytest.approx(float(case.why.split()[-1])), lines[0]
    assert not (tmp_path / "out" / "summary.json").exists()


# --- commands: options, sweep files, profiles, the field generator, paths, encodings ------------
@dataclass(frozen=True)
class Cmd:
    """A bad command line (with the files it names): what it is, the arguments, the words the one
    error line must contain."""

    what: str
    args: tuple[str, ...]
    words: tuple[str, ...]
    files: tuple[tuple[str, str], ...] = ()

    @property
    def id(self) -> str:
        return self.what.replace(" ", "-")


SWEEP_OK = 'scenario = "demo"\n[grid]\nliquid_level = [0.1]\n'
PROFILE = "profile.toml"
COMMANDS = [
    Cmd("run liquid above 1", ("run", "demo", "--out", "{tmp}/o", "--liquid", "2"), ("liquid_level", "--liquid")),
    Cmd("run set without value", ("run", "demo", "--out", "{tmp}/o", "--set", "novalue"), ("--set",)),
    Cmd("run set unknown key", ("run", "demo", "--out", "{tmp}/o", "--set", "mission.nope=1"), ("nope",)),
    Cmd("run set bad value", ("run", "demo", "--out", "{tmp}/o", "--set", "mission.speed_mps=-1"), ("speed_mps", "--set")),
    Cmd("run unknown scenario", ("run", "no/such", "--out", "{tmp}/o"), ("not found", "sprayavoid scenarios")),
    Cmd("run unknown option", ("run", "demo", "--out", "{tmp}/o", "--bogus"), ("--bogus", "--help")),
    Cmd("run missing out", ("run", "demo"), ("--out",)),
    Cmd("run out under a file", ("run", "demo", "--out", "{tmp}/plain/o"), ("cannot create or write",), (("plain", "x"),)),
    Cmd("run out in proc", ("run", "demo", "--out", "/proc/sprayavoid-no/o"), ("cannot create or write",)),
    Cmd("run scenario is a folder", ("run", "{tmp}/adir", "--out", "{tmp}/o"), ("is a folder",), (("adir/x", ""),)),
    Cmd("run utf16 scenario", ("run", "{tmp}/u.toml", "--out", "{tmp}/o"), ("UTF-16",), (("u.toml", "\ufeffname = 1"),)),
    Cmd("run not toml", ("run", "{tmp}/t.toml", "--out", "{tmp}/o"), ("not valid TOML",), (("t.toml", "name = = 1"),)),
    Cmd("run missing vehicle file", ("run", "{tmp}/s.toml", "--out", "{tmp}/o"), ("vehicle", "not found"),
        (("s.toml", 'vehicle = "nope.toml"\nliquid_level = 0.1\n[mission]\nspeed_mps = 3.5\n'
          "waypoints_m = [[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0]]\n"),)),
    Cmd("sweep grid key unknown", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("nope",),
        (("sw.toml", 'scenario = "demo"\n[grid]\n"mission.nope" = [1]\n'),)),
    Cmd("sweep grid value bad", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("liquid_level", "grid"),
        (("sw.toml", 'scenario = "demo"\n[grid]\nliquid_level = [0.1, 7.0]\n'),)),
    Cmd("sweep grid list empty", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("grid",),
        (("sw.toml", 'scenario = "demo"\n[grid]\nliquid_level = []\n'),)),
    Cmd("sweep seed in grid", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("seed",),
        (("sw.toml", 'scenario = "demo"\n[grid]\nseed = [1, 2]\n'),)),
    Cmd("sweep repeats zero", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("repeats",),
        (("sw.toml", 'scenario = "demo"\nrepeats = 0\n'),)),
    Cmd("sweep unknown key", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("repeat",),
        (("sw.toml", 'scenario = "demo"\nrepeat = 2\n'),)),
    Cmd("sweep no scenario", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("scenario",),
        (("sw.toml", "[grid]\nliquid_level = [0.1]\n"),)),
    Cmd("sweep scenarios match nothing", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o"), ("scenarios",),
        (("sw.toml", 'scenarios = ["nothing/*.toml"]\n'),)),
    Cmd("sweep workers zero", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o", "--workers", "0"), ("--workers",),
        (("sw.toml", SWEEP_OK),)),
    Cmd("sweep resume and fresh", ("sweep", "{tmp}/sw.toml", "--out", "{tmp}/o", "--resume", "--fresh"), ("contradict",),
        (("sw.toml", SWEEP_OK),)),
    Cmd("profile not toml", ("avoidance", "params", "--profile", "{tmp}/p.toml"), ("p.toml", "TOML"),
        (("p.toml", "[[["),)),
    Cmd("profile unknown key", ("avoidance", "params", "--profile", "{tmp}/p.toml"), ("p.toml",),
        (("p.toml", "nope = 1\n"),)),
    Cmd("profile missing", ("avoidance", "params", "--profile", "{tmp}/none.toml"), ("none.toml", "not found")),
    Cmd("avoidance params level", ("avoidance", "params", "--liquid", "1.5"), ("--liquid",)),
    Cmd("avoidance params speed", ("avoidance", "params", "--speed", "-1"), ("--speed",)),
    Cmd("sysid speeds text", ("sysid", "--out", "{tmp}/p.toml", "--speeds", "a,b"), ("--speeds", "not a number")),
    Cmd("sysid levels range", ("sysid", "--out", "{tmp}/p.toml", "--levels", "0.1,2"), ("--levels",)),
    Cmd("sysid drift too large", ("sysid", "--out", "{tmp}/p.toml", "--d-dr", "5"), ("--d-dr",)),
    Cmd("fields count zero", ("fields", "generate", "--out", "{tmp}/f", "--count", "0"), ("--count",)),
    Cmd("fields obstacles reversed", ("fields", "generate", "--out", "{tmp}/f", "--obstacles", "8-5"), ("--obstacles",)),
    Cmd("fields kinds unknown", ("fields", "generate", "--out", "{tmp}/f", "--kinds", "rock"), ("--kinds",)),
    Cmd("fields size text", ("fields", "generate", "--out", "{tmp}/f", "--size-m", "big"), ("--size-m",)),
    Cmd("fields import missing", ("fields", "import", "{tmp}/none.geojson", "--out", "{tmp}/f.toml"), ("none.geojson",)),
    Cmd("reproduce unknown segment", ("reproduce", "--segment", "7", "--out", "{tmp}/o"), ("--segment",)),
    Cmd("campaign unknown group", ("campaign", "--groups", "nope", "--out", "{tmp}/o"), ("--groups", "nope")),
    Cmd("campaign bad override", ("campaign", "--quick", "--groups", "sparse-10", "--set", "mission.patch=sometimes",
                                  "--out", "{tmp}/o"), ("mission.patch", "sometimes")),
    Cmd("init unknown kind", ("init", "drone", "{tmp}/x.toml"), ("drone",)),
    Cmd("init existing file", ("init", "scenario", "{tmp}/x.toml"), ("exists", "--force"), (("x.toml", "mine"),)),
    Cmd("vehicle show missing", ("vehicle", "show", "{tmp}/none.toml"), ("none.toml",)),
    Cmd("unknown command", ("fly",), ("No such command", "fly")),
]


@pytest.mark.parametrize("case", COMMANDS, ids=[c.id for c in COMMANDS])
def test_a_bad_command_line_is_one_line_and_exit_2(case, tmp_path, no_flight):
    for name, content in case.files:
        f = tmp_path / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(content, encoding="utf-16" if content.startswith("\ufeff") else "utf-8")
    args = [a.replace("{tmp}", str(tmp_path)) for a in case.args]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 2, (case, r.output)
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in r.output, r.output
    for w in case.words:
        assert w in lines[0], (w, lines[0])


def _render() -> str:
    rows = ["| file | field | value | why it is refused |", "|---|---|---|---|"]
    rows += [f"| {c.kind} | `{c.field}` | `{c.value}` | {c.why} |" for c in CASES]
    return (
        "# Errors: what bad input gets\n\n"
        "Every mistake in a file or an option is one line on stderr, `error: FILE: field 'NAME': what is wrong "
        "(got VALUE)`, with exit code 2 and nothing written or flown. Exit codes: 0 the command did its work, "
        "1 a mission did not complete (collision, blocked, timeout), 2 bad input, 130 interrupted (Ctrl-C; "
        "finished files are kept, each written atomically).\n\n"
        f"The {len(CASES)} cases below are the test suite `tests/test_bad_inputs.py` (generated from the file "
        "schemas: every bounded number just beyond each bound, NaN and text; every boolean as `\"yes\"`; every "
        "choice as an unknown word), each run through the command line (`sprayavoid vehicle show` for vehicle "
        "files, `sprayavoid run` for scenarios). More cases (paths, encodings, options, sweeps, the field "
        "generator) are in `tests/test_cli_inputs.py` and the command tests.\n\n"
        + "\n".join(rows) + "\n\n"
        f"## Command lines, sweep files, profiles, the field generator, paths and encodings ({len(COMMANDS)} cases)\n\n"
        "| case | command | the error line says |\n|---|---|---|\n"
        + "\n".join(
            f"| {c.what} | `sprayavoid {' '.join(a.replace('{tmp}/', '') for a in c.args)}` | "
            + ", ".join(f"`{w}`" for w in c.words) + " |"
            for c in COMMANDS
        )
        + "\n"
    )


def test_docs_errors_md_lists_these_cases():
    text = _render()
    if os.environ.get("SPRAYAVOID_WRITE_ERRORS_DOC"):
        DOC.write_text(text, encoding="utf-8")
    assert DOC.read_text(encoding="utf-8") == text, (
        "docs/errors.md is stale: SPRAYAVOID_WRITE_ERRORS_DOC=1 python -m pytest tests/test_bad_inputs.py"
    )


FIELD_SCENARIO = """name = "x"
liquid_level = 0.1
[mission]
speed_mps = 3.5
[mission.boustrophedon]
x_range_m = [0.0, 10.0]
y_range_m = [0.0, 10.0]
path_gap_m = 3.0
altitude_m = 3.0
[field]
boundary_m = {boundary}
"""


@pytest.mark.parametrize(
    "boundary, words",
    [
        ("[[0, 0], [10, 10], [10, 0], [0, 10]]", "crosses itself"),  # a bow tie
        ("[[0, 0], [10, 0], [10, 10], [0, 10], [5, -5]]", "crosses itself"),
        ("[[0, 0], [5, 0], [10, 0]]", "zero area"),  # on one line
    ],
)
def test_a_field_boundary_says_what_is_wrong_with_it(tmp_path, no_flight, boundary, words):
    p = tmp_path / "f.toml"
    p.write_text(FIELD_SCENARIO.format(boundary=boundary), encoding="utf-8")
    r = CliRunner().invoke(cli, ["run", str(p), "--out", str(tmp_path / "o"), "--quiet"])
    assert r.exit_code == 2 and words in r.output and "field" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1


def test_a_route_too_large_to_fly_is_refused_up_front_with_the_numbers(tmp_path, no_flight):
    """A 10 × 10 km field at a 3 m gap (33,000 km of lines) is refused before it is planned."""
    import time

    p = tmp_path / "huge.toml"
    p.write_text(FIELD_SCENARIO.format(boundary="[[0, 0], [10, 0], [10, 10], [0, 10]]")
                 .replace("[0.0, 10.0]", "[0.0, 10000.0]"), encoding="utf-8")
    t0 = time.perf_counter()
    r = CliRunner().invoke(cli, ["run", str(p), "--out", str(tmp_path / "o"), "--quiet"])
    assert r.exit_code == 2 and "spray lines" in r.output and "km" in r.output and "path_gap_m" in r.output, r.output
    assert time.perf_counter() - t0 < 10.0  # refused, not planned


@pytest.mark.parametrize("value", ['"sometimes"', "1.5", "true"])
def test_a_bad_run_up_names_the_field_and_its_values(tmp_path, no_flight, value):
    p = tmp_path / "f.toml"
    text = FIELD_SCENARIO.format(boundary="[[0, 0], [10, 0], [10, 10], [0, 10]]")
    p.write_text(text.replace("altitude_m = 3.0\n", f"altitude_m = 3.0\nrun_up = {value}\n"), encoding="utf-8")
    r = CliRunner().invoke(cli, ["run", str(p), "--out", str(tmp_path / "o"), "--quiet"])
    assert r.exit_code == 2 and "mission.boustrophedon.run_up" in r.output and "auto" in r.output, r.output
    assert str(p.name) in r.output and "Traceback" not in r.output
    assert len(r.output.strip().splitlines()) == 1
