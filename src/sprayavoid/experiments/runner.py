"""Run a list of experiment runs on all cores and keep what the figures need.

One run = one shipped scenario at one liquid level with ``--set`` style overrides
(:class:`RunSpec`). A worker flies it (:func:`execute`), writes into the run's folder

- ``trajectory.parquet``: the flown path decimated to 20 Hz (t, x, y, z, vx, vy, vz, roll_deg,
  pitch_deg, yaw_deg, phase, leg) for the trajectory figures,
- ``ticks.parquet``: the 10 Hz tick log (sensor readings, commands, states), if asked,
- ``coverage.json``: the ideal, sprayed and uncovered regions as WKT (from the full-rate path,
  the same one the coverage number comes from), if asked,
- ``record.json`` last: the run's parameters, metrics, state sequence and timeline. Its
  presence marks the run complete, so ``resume`` can reuse it,

and returns the record. Every file is written atomically. Nothing here draws.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import signal
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from .. import __version__
from ..app.run import RunOutcome, dense_columns, run_scenario
from ..control.phases import PH_TRACK
from ..io.tables import write_json, write_table
from ..metrics.coverage import coverage
from ..metrics.summary import SUMMARY_KEYS
from ..mission.scenario import load_scenario, shipped_scenario_path
from ..sim.core import L_LEG, L_PHASE, L_T
from .states import avoidance_timeline, state_sequence

log = logging.getLogger(__name__)

#: Rate of the saved (decimated) trajectory, Hz.
TRAJECTORY_RATE_HZ = 20.0
#: Columns of the saved trajectory.
TRAJECTORY_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "roll_deg", "pitch_deg", "yaw_deg", "phase", "leg")
#: Simplification tolerance of the saved coverage geometry (drawing only; numbers are exact), m.
COVERAGE_WKT_TOLERANCE_M = 0.005
#: Format version of ``record.json``; a stored record of another version is never reused.
RECORD_VERSION = 2

#: Summary keys copied into a record (the rest of the summary, e.g. the resolved scenario, is kept
#: under ``scenario``).
METRIC_KEYS = ("status", "reason", *SUMMARY_KEYS, "sim_time_s", "wall_time_s", "rtf", "v_a_source")
#: Summary keys copied into a record only when the summary has them (features that may be off).
OPTIONAL_METRIC_KEYS = (
    "shield_interventions", "sprayable_coverage_pct", "sprayable_coverage_before_patch_pct", "missed_near_obstacles_m2",
    "missed_slivers_m2", "lines_time_s", "patch_time_s", "patch_time_pct", "patch_length_m", "patch_passes",
    "patch_unreachable_m2", "leg_ends_given_up", "sprayed_outside_m2",
)


@dataclass(frozen=True)
class RunSpec:
    """One run of an experiment.

    Attributes
    ----------
    segment: the paper's test segment (1–4)
    run_id: unique within the segment; also the run's folder name
    scenario: shipped scenario name (``"paper/segment1"``) or a scenario file path
    liquid_level: P_LQ
    overrides: ``dotted.key=value`` items applied to the scenario (as ``sprayavoid run --set``)
    params: the run's parameters as reported in the segment's table (name → JSON value)
    save_ticks: write the tick log (sensor readings, commands, states)
    save_coverage: write the coverage geometry
    save_trajectory: write the 20 Hz trajectory (large campaigns keep only the records)
    cost: relative run time estimate (longest runs are started first)
    overlap: compute ``overlap_m2`` (the area sprayed twice); the safety campaign, which reports
        no dose figure, skips it (``None`` in its records) — it is the costliest coverage figure
    """

    segment: int
    run_id: str
    scenario: str
    liquid_level: float
    overrides: tuple[str, ...] = ()
    params: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)
    save_ticks: bool = True
    save_coverage: bool = False
    save_trajectory: bool = True
    cost: float = 1.0
    folder: str = ""  # the runs' sub-folder (default ``segment<N>``)
    overlap: bool = True

    def key(self) -> str:
        """Fingerprint of everything that determines the run's result (for ``resume``)."""
        path = self.scenario_path()
        fields = asdict(self)
        for name in ("save_trajectory", "overlap"):
            if fields[name]:  # the default: keys of runs stored before the option existed stay valid
                del fields[name]
        text = json.dumps(
            {**fields, "cost": None, "version": __version__, "record": RECORD_VERSION, "file": path.read_text()},
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def scenario_path(self) -> Path:
        p = Path(self.scenario)
        return p if p.suffix == ".toml" and p.is_file() else shipped_scenario_path(self.scenario)

    def run_dir(self, out_dir: Path) -> Path:
        return Path(out_dir) / "runs" / (self.folder or f"segment{self.segment}") / self.run_id


# --- one run -------------------------------------------------------------------------------
def decimated_trajectory(outcome: RunOutcome, rate_hz: float = TRAJECTORY_RATE_HZ) -> dict[str, np.ndarray]:
    """The dense log at ``rate_hz`` (first and last rows always kept), named columns."""
    cols = dense_columns(outcome.result)
    t = cols["t"]
    if len(t) == 0:
        return {k: np.zeros(0) for k in TRAJECTORY_COLUMNS}
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    step = max(1, int(round(1.0 / (rate_hz * dt))))
    idx = np.arange(0, len(t), step)
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
    return {k: np.asarray(cols[k])[idx] for k in TRAJECTORY_COLUMNS}


def _coverage_wkt(outcome: RunOutcome) -> dict[str, Any]:
    traj = outcome.trajectory
    end = outcome.result.mission_time_s
    if math.isfinite(end):
        traj = traj.until(end)
    cov = coverage(outcome.scenario.mission(), traj.xy, traj.spraying)

    def wkt(g) -> str:
        return shapely.to_wkt(shapely.simplify(g, COVERAGE_WKT_TOLERANCE_M), rounding_precision=4)

    return {
        "coverage_pct": cov.coverage_pct,
        "ideal": wkt(cov.ideal),
        "sprayed": wkt(cov.sprayed),
        "uncovered": shapely.to_wkt(cov.uncovered, rounding_precision=4),
    }


def _main_flight_start(outcome: RunOutcome) -> float | None:
    d = outcome.result.dense
    if len(d) == 0:
        return None
    on_leg = np.nonzero((d[:, L_LEG] >= 1) & (d[:, L_PHASE] == PH_TRACK))[0]
    return float(d[on_leg[0], L_T]) if len(on_leg) else None


def execute(spec: RunSpec, out_dir: Path) -> dict[str, Any]:
    """Fly one run, write its files into its folder and return its record."""
    scenario = load_scenario(spec.scenario_path(), overrides=list(spec.overrides), liquid=spec.liquid_level)
    outcome = run_scenario(scenario, overlap=spec.overlap, tick_log=spec.save_ticks)  # a log not written is not kept
    run_dir = spec.run_dir(out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    if spec.save_trajectory:
        files["trajectory"] = "trajectory.parquet"
        write_table(run_dir / files["trajectory"], decimated_trajectory(outcome))
    if spec.save_ticks:
        files["ticks"] = "ticks.parquet"
        write_table(run_dir / files["ticks"], outcome.result.ticks)
    if spec.save_coverage:
        files["coverage"] = "coverage.json"
        write_json(run_dir / files["coverage"], _coverage_wkt(outcome))
    s = outcome.summary
    transitions = outcome.result.transitions
    footprints = [shapely.to_wkt(fp, rounding_precision=5) for fp, _ in scenario.obstacle_footprints()]
    record = {
        "record_version": RECORD_VERSION,
        "segment": spec.segment,
        "run_id": spec.run_id,
        "key": spec.key(),
        "scenario": spec.scenario,
        "liquid_level": spec.liquid_level,
        "overrides": list(spec.overrides),
        "params": dict(spec.params),
        "metrics": {**{k: s.get(k) for k in METRIC_KEYS}, **{k: s[k] for k in OPTIONAL_METRIC_KEYS if k in s}},
        "safe_distance_m": scenario.safe_distance_m,
        "speed_mps": scenario.mission().speed_mps,
        "path_gap_m": scenario.mission().path_gap_m,
        "main_flight_start_s": _main_flight_start(outcome),
        "state_sequence": state_sequence(transitions),
        "timeline_s": avoidance_timeline(transitions),
        "transitions": transitions,
        "waypoints_m": np.asarray(scenario.mission().waypoints).tolist(),
        "field_m": [list(p) for p in scenario.field.boundary_m],
        "obstacle_footprints_wkt": footprints,
        "files": files,
        "resolved_scenario": s.get("scenario"),
    }
    write_json(run_dir / "record.json", record)
    return json.loads((run_dir / "record.json").read_text())


def load_record(spec: RunSpec, out_dir: Path) -> dict[str, Any] | None:
    """The stored record of ``spec`` if it is complete and was made from the same inputs."""
    p = spec.run_dir(out_dir) / "record.json"
    if not p.is_file():
        return None
    try:
        rec = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if rec.get("record_version") != RECORD_VERSION or rec.get("key") != spec.key():
        return None
    if not all((p.parent / f).is_file() for f in rec.get("files", {}).values()):
        return None
    return rec


# --- many runs -----------------------------------------------------------------------------
def warm_up() -> None:
    """Load (or, on a cold cache, compile) the compiled loop: a 0.3 s flight of Segment 1."""
    sc = load_scenario(shipped_scenario_path("paper/segment1"), overrides=["time_limit_s=0.3"], liquid=1.0)
    run_scenario(sc)


def _init_worker() -> None:
    """A pool worker: Ctrl-C goes to the parent, which stops the workers (:func:`_stop`); the
    worker ends with its parent even when the parent is killed outright (Linux); then load the
    compiled loop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    warm_up()


def _die_with_parent() -> None:
    """Ask Linux to send SIGTERM to this process when its parent dies (prctl PR_SET_PDEATHSIG), so
    a SIGKILLed command leaves no pool workers behind; elsewhere nothing is done."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued runs and end the running ones at once."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _execute_in_worker(args: tuple[RunSpec, str]) -> dict[str, Any]:
    spec, out_dir = args
    return execute(spec, Path(out_dir))


Progress = Callable[[int, int, RunSpec], None]


def run_all(
    specs: Sequence[RunSpec],
    out_dir: Path,
    workers: int | None = None,
    resume: bool = False,
    progress: Progress | None = None,
) -> list[dict[str, Any]]:
    """Run every spec (reusing complete stored runs if ``resume``); records in the specs' order.

    ``workers``: processes (default: all cores); 1 runs here without a pool. The compiled loop is
    loaded in this process first (forked workers inherit it) and once in each worker.
    ``progress(done, total, spec)`` is called after each finished run (reused runs count as done).
    """
    out_dir = Path(out_dir)
    ids = [s.run_dir(out_dir) for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("run ids must be unique within a segment (or a spec's folder)")
    records: list[dict[str, Any] | None] = [None] * len(specs)
    todo: list[int] = []
    for i, spec in enumerate(specs):
        rec = load_record(spec, out_dir) if resume else None
        if rec is None:
            todo.append(i)
        else:
            records[i] = rec
    total = len(specs)
    done = total - len(todo)
    log.info("%d runs into %s: %d to fly, %d reused", total, out_dir, len(todo), done)
    if progress and done:
        progress(done, total, specs[0])
    todo.sort(key=lambda i: -specs[i].cost)
    workers = (os.cpu_count() or 1) if workers is None else max(1, int(workers))
    if workers == 1 or len(todo) <= 1:
        for i in todo:
            records[i] = execute(specs[i], out_dir)
            done += 1
            if progress:
                progress(done, total, specs[i])
    else:
        warm_up()
        pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), initializer=_init_worker)
        try:
            futures = {pool.submit(_execute_in_worker, (specs[i], str(out_dir))): i for i in todo}
            for fut in as_completed(futures):
                i = futures[fut]
                records[i] = fut.result()
                done += 1
                if progress:
                    progress(done, total, specs[i])
        except BaseException:
            # Ctrl-C (or a failed run): stop now rather than after every queued run; the runs that
            # finished are on disk (each written atomically) and a resume reuses them
            _stop(pool)
            raise
        pool.shutdown()
    return [r for r in records if r is not None]
