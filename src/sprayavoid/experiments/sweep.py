"""Parameter sweeps: one scenario (or a set of scenario files) flown over a grid of overrides
(and seeds), on all cores, resumable, with one results table.

A sweep file (TOML, validated on load)::

    scenario = "scenarios/paper/segment3_gap3.toml"   # relative to this file, or a shipped name
    name = "gap3-levels-speeds"                       # optional
    repeats = 2                                       # runs per grid point, seeds seed … seed+repeats−1
    seed = 0
    save_ticks = false                                # keep each run's tick log

    [grid]                                            # cartesian product; keys as for `run --set`
    liquid_level = [0.1, 0.5, 1.0]
    "mission.speed_mps" = [2.5, 3.5]
    "avoidance.safe_distance_multiplier" = [2.0, 3.0]

Instead of ``scenario``, ``scenarios = ["fields/*.toml", "more/", "x.toml"]`` flies every grid
point on each scenario file: entries are files, folders (their ``*.toml``) or glob patterns,
relative to the sweep file, or shipped names. A grid value may be any TOML value, including a
table or a list of tables (``obstacles = [[{type = "cylinder", ...}], []]`` varies the obstacles).

Every grid point is validated as a scenario before anything runs, so a bad key or value is one
clear message naming the sweep file and the grid key. Results: ``DIR/results.parquet`` (and
``results.csv``), one row per run with the scenario (for ``scenarios``), the grid values, the seed
and the summary metrics; ``DIR/sweep.json`` with the counts per status. Finished runs are reused
when the sweep is run again into the same folder with the same inputs (docs/method.md §11: an interrupted
sweep resumes).
"""

from __future__ import annotations

import glob
import itertools
import json
import re
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, StrictBool, field_validator, model_validator

from ..config import StrictModel, load_model
from ..errors import ConfigError
from ..io.files import check_writable_dir
from ..io.tables import write_json, write_table
from ..metrics.summary import SUMMARY_KEYS
from ..mission.scenario import load_scenario, shipped_scenario_path
from .runner import RunSpec, run_all

MAX_RUNS = 100_000
SWEEP_FOLDER = "sweep"


class SweepFile(StrictModel):
    """A sweep file (see the module docstring)."""

    scenario: str | None = Field(None, min_length=1, description="scenario file (relative to the sweep file) or shipped name")
    scenarios: list[str] | None = Field(
        None, description="scenario files, folders or glob patterns (relative to the sweep file), or shipped names"
    )
    name: str = Field("", max_length=200)
    repeats: int = Field(1, ge=1, le=10_000, description="runs per grid point (seeds seed … seed + repeats − 1)")
    seed: int = Field(0, ge=0, le=2**62)
    save_ticks: StrictBool = False
    grid: dict[str, list[Any]] = Field(default_factory=dict, description="dotted scenario key → values")

    @field_validator("grid")
    @classmethod
    def _grid(cls, grid: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for key, values in grid.items():
            if key in ("seed",):
                raise ValueError("'seed' is set by `seed` and `repeats`, not by the grid")
            if len(values) == 0:
                raise ValueError(f"grid key '{key}' needs at least one value")
        return grid

    @field_validator("scenarios")
    @classmethod
    def _scenarios(cls, v: list[str] | None) -> list[str] | None:
        if v is not None and (not v or any(not s.strip() for s in v)):
            raise ValueError("give at least one scenario file, folder or pattern (no empty entries)")
        return v

    @model_validator(mode="after")
    def _one_source(self) -> SweepFile:
        if (self.scenario is None) == (self.scenarios is None):
            raise ValueError("give either scenario (one file) or scenarios (a list of files, folders or patterns)")
        return self


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_literal(v: Any) -> str:
    """A value as a TOML literal for a ``--set`` override (tables become inline tables)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_literal(x) for x in v) + "]"
    if isinstance(v, dict):
        items = (f"{k if _BARE_KEY.match(str(k)) else json.dumps(str(k))} = {_toml_literal(x)}" for k, x in v.items())
        return "{" + ", ".join(items) + "}"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _scenario_path(sweep_file: Path, scenario: str) -> Path:
    p = (sweep_file.parent / scenario).resolve()
    if p.is_file():
        return p
    try:
        return shipped_scenario_path(scenario)
    except ConfigError:
        raise ConfigError(f"scenario file not found: {p} (nor a shipped scenario of that name)", file=sweep_file,
                          field="scenario") from None


def _expand_scenarios(sweep_file: Path, entries: list[str]) -> list[Path]:
    """The scenario files of ``scenarios``: each entry a file, a folder (its ``*.toml``, sorted), a glob
    pattern (sorted matches) relative to the sweep file, or a shipped name; duplicates once."""
    out: list[Path] = []
    for i, entry in enumerate(entries):
        p = (sweep_file.parent / entry).resolve()
        if p.is_dir():
            found = sorted(q for q in p.glob("*.toml") if q.is_file())
        elif glob.has_magic(entry):
            found = sorted(Path(q).resolve() for q in glob.glob(str(sweep_file.parent / entry), recursive=True)
                           if q.endswith(".toml") and Path(q).is_file())
        elif p.is_file():
            found = [p]
        else:
            try:
                found = [shipped_scenario_path(entry)]
            except ConfigError:
                found = []
        if not found:
            raise ConfigError(f"{entry!r} matches no scenario file (looked for {p})", file=sweep_file, field=f"scenarios[{i}]")
        out.extend(q for q in found if q not in out)
    return out


def _slug(path: Path, base: Path) -> str:
    """A run-id prefix for a scenario file: its path relative to ``base`` without ``.toml``."""
    try:
        rel = path.relative_to(base).with_suffix("").as_posix()
    except ValueError:
        rel = path.with_suffix("").name
    return re.sub(r"[^A-Za-z0-9._-]+", "_", rel.replace("/", "__")).strip("_") or "scenario"


def _label(path: Path, base: Path) -> str:
    try:
        return path.relative_to(base).as_posix()
    except ValueError:
        return str(path)


def _point_error(exc: ConfigError, sweep_file: Path, point: dict[str, Any], many: bool) -> ConfigError:
    """A scenario that fails validation at a grid point, as an error of the sweep file."""
    f = exc.field
    from_grid = bool(f) and any(f == k or f.startswith((k + ".", k + "[")) for k in point)
    if many and not from_grid:  # the scenario file itself is bad
        return ConfigError(exc.format(), file=sweep_file, field="scenarios")
    return ConfigError(f"grid point {point}: {exc.format()}", file=sweep_file, field=f"grid.{f}" if f else "grid")


def plan(sweep_file: str | Path) -> tuple[SweepFile, list[RunSpec], list[dict[str, Any]]]:
    """Validate a sweep file and every scenario it makes; the run specs and their grid values."""
    path = Path(sweep_file)
    sweep = load_model(SweepFile, path)
    if sweep.scenario is not None:
        scens = [_scenario_path(path, sweep.scenario)]
    else:
        assert sweep.scenarios is not None
        scens = _expand_scenarios(path, sweep.scenarios)
    base_dir = path.resolve().parent
    keys = list(sweep.grid)
    combos = list(itertools.product(*(sweep.grid[k] for k in keys))) if keys else [()]
    n = len(scens) * len(combos) * sweep.repeats
    if n > MAX_RUNS:
        raise ConfigError(f"{n} runs: allowed at most {MAX_RUNS}", file=path, field="scenarios" if len(scens) > 1 else "grid")
    specs: list[RunSpec] = []
    values: list[dict[str, Any]] = []
    slugs: set[str] = set()
    for scen in scens:
        prefix = ""
        if sweep.scenarios is not None:  # one scenario keeps the run ids of earlier sweeps (resume)
            slug = _slug(scen, base_dir)
            prefix = slug if slug not in slugs else f"{slug}-{len(slugs)}"
            slugs.add(prefix)
            prefix += "-"
        for i, combo in enumerate(combos):
            point = dict(zip(keys, combo, strict=True))
            base = [f"{k}={_toml_literal(v)}" for k, v in point.items()]
            try:  # the grid point must be a valid scenario (checked once, before any run)
                sc = load_scenario(scen, overrides=base, override_source="the sweep's grid")
            except ConfigError as exc:
                raise _point_error(exc, path, point, sweep.scenarios is not None) from None
            for r in range(sweep.repeats):
                seed = sweep.seed + r
                specs.append(RunSpec(
                    segment=0, run_id=f"{prefix}run{i:05d}-s{seed}", scenario=str(scen), liquid_level=sc.liquid_level,
                    overrides=(*base, f"seed={seed}"), save_ticks=sweep.save_ticks, folder=SWEEP_FOLDER,
                    cost=sc.mission().ideal_length_m / sc.mission().speed_mps,
                ))
                scenario_col = {"scenario": _label(scen, base_dir)} if sweep.scenarios is not None else {}
                values.append({**scenario_col, **point, "seed": seed})
    return sweep, specs, values


def run_sweep(
    sweep_file: str | Path,
    out_dir: str | Path,
    workers: int | None = None,
    fresh: bool = False,
    progress: Callable[[int, int, RunSpec], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) a sweep; write ``results.parquet``/``.csv`` and ``sweep.json``; return the summary."""
    out = Path(out_dir)
    sweep, specs, values = plan(sweep_file)
    check_writable_dir(out)  # before any run (an unwritable --out would fail only at the end)
    t0 = time.perf_counter()
    records = run_all(specs, out, workers=workers, resume=not fresh, progress=progress)
    wall = time.perf_counter() - t0
    rows: dict[str, list[Any]] = {"run_id": [r["run_id"] for r in records]}
    for key in values[0]:
        col = [v[key] for v in values]
        rows[key] = [json.dumps(c) if isinstance(c, list | dict) else c for c in col]
    for key in ("status", "reason", *SUMMARY_KEYS, "sim_time_s", "wall_time_s"):
        col = [r["metrics"].get(key) for r in records]
        if key == "avoidance_sides":
            col = [",".join(c or []) for c in col]
        rows[key] = [np.nan if c is None else c for c in col]
    write_table(out / "results.parquet", {k: np.asarray(v) for k, v in rows.items()}, csv=True)
    summary = {
        "sweep_file": str(Path(sweep_file)),
        "name": sweep.name or Path(sweep_file).stem,
        "scenarios": len({spec.scenario for spec in specs}),
        "runs": len(records),
        "status_counts": dict(Counter(r["metrics"]["status"] for r in records)),
        "collisions": int(sum((r["metrics"].get("collisions") or 0) for r in records)),
        "wall_seconds": wall,
        "sim_seconds": float(sum(r["metrics"].get("sim_time_s") or 0.0 for r in records)),
        "results": str(out / "results.parquet"),
    }
    write_json(out / "sweep.json", summary)
    return summary
