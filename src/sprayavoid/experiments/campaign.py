"""Safety campaign: thousands of missions over random fields, noisy sensors and wind, on all cores,
summarized per group as counts of failures and clearance / coverage percentiles.

Groups of the full campaign (``quick`` flies a few of each, 48 missions in all):

========================  =====================================================================
``sparse-10``             random sparse 30 × 30 m fields (5–8 poles, trees and boxes, footprints
``sparse-100``            ≥ 6 m apart, 1–8 m tall) at P_LQ = 0.1 and at 1.0 (the same fields)
``clusters-10``           dense-cluster layouts (groups of 2–4 obstacles 2–4 m apart) at 0.1 and 1.0
``clusters-100``
``segment3-noise``        Segment 3 at the 3 m gap with sensor noise (radar σ 0.1 m and 1°, laser
                          σ 0.02 m, 2 % dropouts, 1 % false returns), one seed per run
``crosswind``             random sparse fields at 3 m/s of wind across the lines, with drag
``headwind``              … and along the lines (head wind on the first line, tail wind on the next)
========================  =====================================================================

Wind groups fly the shipped ``paper_drag`` vehicle (the paper vehicle with estimated body drag)
with its own avoidance profile, levels alternating 0.1 / 1.0 by field index. Fields are written to
``OUT/fields/<set>/`` by :mod:`sprayavoid.mission.fields`; seeds derive from ``seed``
(:func:`group_seed`), so a new ``seed`` gives new fields and noise. Runs are flown by
:func:`sprayavoid.experiments.runner.run_all` (records only, no trajectories) into ``OUT/runs/``;
``OUT/campaign.json`` holds the report (:func:`run_campaign`).
"""

from __future__ import annotations

import json
import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..io.tables import write_json
from ..mission.fields import FieldOptions, write_fields
from ..mission.scenario import load_scenario, shipped_scenario_path
from .runner import RunSpec, run_all

DEFAULT_OUT = Path("out/campaign")
#: Simulated-time limit of a field mission, s: ≈ 2 × the slowest completed mission seen (a dense
#: cluster field at P_LQ 1.0 with 13 avoidances took 1808 s; most fly 230 s at 0.1 and 560 s at 1.0).
FIELD_TIME_LIMIT_S = 3600.0
#: Levels of the field groups.
LEVELS = (0.1, 1.0)
#: Wind speed of the wind groups, m/s.
WIND_MPS = 3.0
#: Sensor noise of the Segment 3 group (the ``[sensor_noise]`` table).
NOISE = {
    "radar_range_sigma_m": 0.1,
    "radar_azimuth_sigma_deg": 1.0,
    "laser_range_sigma_m": 0.02,
    "dropout_prob": 0.02,
    "false_return_prob": 0.01,
}
#: Fractions of d_s counted as close calls.
CLOSE_CALLS_DS = (0.9, 0.5)
#: Percentiles reported, %.
PERCENTILES = {"min": 0.0, "p1": 1.0, "p5": 5.0, "median": 50.0}

#: The campaign's groups, in the order they are flown.
GROUP_NAMES = ("sparse-10", "sparse-100", "clusters-10", "clusters-100", "segment3-noise", "crosswind", "headwind")
#: Runs per set in the full and the quick campaign.
FULL_SIZES = {"sparse": 1000, "clusters": 200, "noise": 200, "wind": 100}
QUICK_SIZES = {"sparse": 10, "clusters": 6, "noise": 8, "wind": 4}

#: Field size of the field groups, m: 30 × 30 m (10 lines of 30 m at the 3 m gap) halves the
#: campaign's flight time (28–31 min on two cores of the session-11 VM; the goal is 20) while each field
#: has as many obstacles (5–8) as the 40 × 40 m fields the issue measured on: denser, so no easier.
FIELD_SIZE_M = 30.0
SPARSE = FieldOptions(
    size_x_m=FIELD_SIZE_M, size_y_m=FIELD_SIZE_M, obstacles=(5, 8), min_spacing_m=6.0, time_limit_s=FIELD_TIME_LIMIT_S
)
CLUSTERS = FieldOptions(
    size_x_m=FIELD_SIZE_M, size_y_m=FIELD_SIZE_M, obstacles=(6, 10), min_spacing_m=6.0, clusters=True,
    time_limit_s=FIELD_TIME_LIMIT_S,
)


def drag_vehicle_path() -> Path:
    """The shipped paper vehicle with body drag (``data/vehicles/paper_drag.toml``)."""
    return Path(str(resources.files("sprayavoid") / "data" / "vehicles" / "paper_drag.toml"))


def drag_profile_path() -> Path:
    """The avoidance profile identified for :func:`drag_vehicle_path`."""
    return Path(str(resources.files("sprayavoid") / "data" / "profiles" / "paper_drag.toml"))


def group_seed(seed: int, k: int) -> int:
    """Seed of set ``k`` of a campaign of ``seed`` (fields: the generator seed; noise: the first run seed)."""
    return int(seed) * 1000 + k


@dataclass
class Group:
    """One group of the campaign: its runs and, per run, what identifies it in the failure list."""

    name: str
    description: str
    specs: list[RunSpec] = field(default_factory=list)
    labels: list[dict[str, Any]] = field(default_factory=list)


def field_cost(level: float, clusters: bool = False) -> float:
    """Relative run time of a field mission (the pool starts the longest first): a field takes
    ≈ 230 s of flight at P_LQ 0.1 and ≈ 560 s at 1.0 (slower avoidance), a cluster field ≈ 1.5 × more."""
    return (1.0 + 1.4 * level) * (1.5 if clusters else 1.0)


def _field_specs(group: str, files: Sequence[Path], levels: Sequence[float], overrides: tuple[str, ...] = (),
                 clusters: bool = False) -> Group:
    g = Group(group, "")
    for i, f in enumerate(files):
        level = levels[i % len(levels)]
        g.specs.append(RunSpec(segment=0, run_id=f.stem, scenario=str(f), liquid_level=level, overrides=overrides,
                               save_ticks=False, save_trajectory=False, folder=group, cost=field_cost(level, clusters),
                               overlap=False))
        g.labels.append({"field": f"{f.parent.name}/{f.name}", "index": i, "liquid_level": level})
    return g


def plan(out_dir: str | Path, seed: int = 0, quick: bool = False, overrides: Sequence[str] = ()) -> list[Group]:
    """Write the campaign's fields into ``out_dir/fields`` and return its groups (nothing is flown).
    ``overrides`` (``dotted.key=value``, as ``sprayavoid run --set``) apply to every mission, after
    the group's own (e.g. ``mission.patch="end"`` flies every field with the patch route)."""
    groups = _plan(Path(out_dir), seed, quick)
    if overrides:
        for g in groups:
            g.specs = [replace(s, overrides=(*s.overrides, *overrides)) for s in g.specs]
    return groups


def _plan(out: Path, seed: int, quick: bool) -> list[Group]:
    n = QUICK_SIZES if quick else FULL_SIZES
    sparse = write_fields(out / "fields" / "sparse", n["sparse"], group_seed(seed, 0), SPARSE)
    clusters = write_fields(out / "fields" / "clusters", n["clusters"], group_seed(seed, 1), CLUSTERS)
    wind_fields = write_fields(out / "fields" / "wind", n["wind"], group_seed(seed, 2), SPARSE)
    groups: list[Group] = []
    for lv in LEVELS:
        g = _field_specs(f"sparse-{round(lv * 100)}", sparse, [lv])
        g.description = f"random sparse 30 x 30 m fields, 5-8 obstacles >= 6 m apart, P_LQ = {lv:g}"
        groups.append(g)
    for lv in LEVELS:
        g = _field_specs(f"clusters-{round(lv * 100)}", clusters, [lv], clusters=True)
        g.description = f"dense clusters of 2-4 obstacles 2-4 m apart in 30 x 30 m fields, P_LQ = {lv:g}"
        groups.append(g)
    seg3 = shipped_scenario_path("paper/segment3_gap3")
    noise = Group("segment3-noise", "Segment 3, 3 m gap, sensor noise " + ", ".join(f"{k} {v:g}" for k, v in NOISE.items()))
    level = load_scenario(seg3).liquid_level
    s0 = group_seed(seed, 3) * 1000
    for k in range(n["noise"]):
        s = s0 + k
        noise.specs.append(RunSpec(
            segment=0, run_id=f"seed{s}", scenario=str(seg3), liquid_level=level,
            overrides=(*(f"sensor_noise.{key}={val!r}" for key, val in NOISE.items()), f"seed={s}"),
            save_ticks=False, save_trajectory=False, folder=noise.name, cost=0.6, overlap=False,
        ))
        noise.labels.append({"seed": s, "liquid_level": level})
    groups.append(noise)
    drag = (f"vehicle={json.dumps(str(drag_vehicle_path()))}", f"profile={json.dumps(str(drag_profile_path()))}", "sim.drag=true")
    for name, wind, what in (("crosswind", (0.0, WIND_MPS, 0.0), "across the lines (+y)"),
                             ("headwind", (-WIND_MPS, 0.0, 0.0), "along the lines (-x: head wind on the first line)")):
        g = _field_specs(name, wind_fields, LEVELS, (*drag, f"sim.wind_mps=[{wind[0]!r}, {wind[1]!r}, {wind[2]!r}]"))
        g.description = f"random sparse fields, {WIND_MPS:g} m/s wind {what}, drag on, P_LQ alternating 0.1 / 1.0"
        groups.append(g)
    return groups


# --- report --------------------------------------------------------------------------------
def _percentiles(values: Sequence[float]) -> dict[str, float | None]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return {k: None for k in PERCENTILES}
    return {k: float(np.percentile(v, p)) for k, p in PERCENTILES.items()}


def _failed(m: dict[str, Any]) -> bool:
    return m.get("status") != "completed" or bool(m.get("collisions") or 0)


def group_report(group: Group, records: Sequence[dict[str, Any]], wall_seconds: float) -> dict[str, Any]:
    """The numbers of one group from its run records.

    Clearances: ``clearance_m`` / ``clearance_ds`` are the summary's ``min_clearance_m`` (vehicle
    centre to the nearest obstacle surface, the distance d_s is defined on) in m and as a fraction of
    d_s; ``below_0_9_ds`` / ``below_0_5_ds`` count missions under 0.9 d_s / 0.5 d_s;
    ``body_clearance_m`` is the whole body's (``min_body_clearance_m``, 0 in contact). Shield
    interventions are the summary's ``shield_interventions`` (0 when the summary has none).
    """
    metrics = [r["metrics"] for r in records]
    status = Counter(m.get("status") for m in metrics)
    ds = [float(r["safe_distance_m"]) for r in records]
    clear = [m.get("min_clearance_m") for m in metrics]
    clear_ds = [None if c is None else c / d for c, d in zip(clear, ds, strict=True)]
    shield = [int(m.get("shield_interventions") or 0) for m in metrics]
    out: dict[str, Any] = {
        "group": group.name,
        "description": group.description,
        "runs": len(records),
        "status_counts": dict(sorted(status.items())),
        "collisions": sum(1 for m in metrics if m.get("status") == "collision" or (m.get("collisions") or 0) > 0),
        "blocked": status.get("blocked", 0),
        "timeouts": status.get("timeout", 0),
        "diverged": status.get("diverged", 0),
        "completed": status.get("completed", 0),
        # missions that ended a leg short of its end, held off it by a remembered obstacle
        "leg_ends_given_up": sum(1 for m in metrics if (m.get("leg_ends_given_up") or 0) > 0),
        "safe_distance_m": ds[0] if ds and all(d == ds[0] for d in ds) else None,
        "clearance_m": _percentiles(clear),
        "clearance_ds": _percentiles(clear_ds),
        "body_clearance_m": _percentiles([m.get("min_body_clearance_m") for m in metrics]),
    }
    for frac in CLOSE_CALLS_DS:
        key = f"below_{str(frac).replace('.', '_')}_ds"
        out[key] = sum(1 for c in clear_ds if c is not None and c < frac)
    out["coverage_pct"] = _percentiles([m.get("coverage_pct") for m in metrics])
    out["sprayable_coverage_pct"] = _percentiles([m.get("sprayable_coverage_pct") for m in metrics])
    if any(m.get("patch_time_s") is not None for m in metrics):
        # with the patch route (issue 11): its extra time, and the collisions after the lines were
        # done (on patch legs: a mission that collided on a line never finished its lines)
        out["patch_time_pct"] = _percentiles([m.get("patch_time_pct") for m in metrics])
        out["patch_collisions"] = sum(1 for m in metrics if (m.get("collisions") or 0) > 0 and m.get("lines_time_s") is not None)
    out["shield_interventions"] = {
        "total": sum(shield), "per_mission_mean": (sum(shield) / len(shield)) if shield else 0.0,
        "per_mission_max": max(shield, default=0), "missions_with": sum(1 for s in shield if s > 0),
    }
    out["sim_seconds"] = float(sum(m.get("sim_time_s") or 0.0 for m in metrics))
    out["wall_seconds"] = wall_seconds
    return out


def failures(group: Group, records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The group's failed runs (not completed, or any collision)."""
    out = []
    for label, rec in zip(group.labels, records, strict=True):
        m = rec["metrics"]
        if _failed(m):
            out.append({"group": group.name, "run_id": rec["run_id"], **label, "status": m.get("status"),
                        "reason": m.get("reason"), "min_clearance_m": m.get("min_clearance_m"),
                        "min_body_clearance_m": m.get("min_body_clearance_m"), "contact_part": m.get("contact_part"),
                        "shield_interventions": int(m.get("shield_interventions") or 0)})
    return out


Progress = Callable[[int, int, RunSpec], None]


def run_campaign(
    out_dir: str | Path = DEFAULT_OUT,
    seed: int = 0,
    quick: bool = False,
    workers: int | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    groups: Sequence[str] | None = None,
    overrides: Sequence[str] = (),
) -> dict[str, Any]:
    """Fly the campaign (or the named ``groups`` of it), with ``overrides`` on every mission
    (checked on each group's first mission before anything flies); write and return the report.

    The report: ``seed``, ``quick``, ``groups`` (one :func:`group_report` each), ``failures`` (every
    failed run), ``runs``, ``collisions``, ``wall_seconds``, ``sim_seconds``. ``progress(done, total,
    spec)`` counts over the whole campaign. All groups share one pool of workers (longest runs
    first), so a group's ``wall_seconds`` is its share of the campaign's wall time, in proportion
    to its runs' flight times (``wall_time_s`` of their summaries).
    """
    out = Path(out_dir)
    t0 = time.perf_counter()
    todo = plan(out, seed=seed, quick=quick, overrides=overrides)
    if groups is not None:
        unknown = sorted(set(groups) - {g.name for g in todo})
        if unknown:
            raise ValueError(f"unknown campaign group(s) {', '.join(unknown)}")
        todo = [g for g in todo if g.name in groups]
    for g in todo:  # a bad override fails here, with its key named, not in a worker mid-campaign
        s = g.specs[0]
        load_scenario(s.scenario_path(), overrides=list(s.overrides), liquid=s.liquid_level)
    # one pool for every group, longest runs first over the whole campaign: no pool start and
    # no idle core waiting for a group's last run between groups
    specs = [s for g in todo for s in g.specs]
    total = len(specs)
    step = (lambda d, _t, spec: progress(d, total, spec)) if progress is not None else None
    records = run_all(specs, out, workers=workers, resume=resume, progress=step)
    wall = time.perf_counter() - t0
    flown = [float(r["metrics"].get("wall_time_s") or 0.0) for r in records]
    total_flown = sum(flown)
    share = wall / total_flown if total_flown > 0 else 0.0
    reports, failed, start = [], [], 0
    for g in todo:
        mine = records[start : start + len(g.specs)]
        reports.append(group_report(g, mine, share * sum(flown[start : start + len(g.specs)])))
        failed.extend(failures(g, mine))
        start += len(g.specs)
    report = {
        "seed": seed,
        "quick": quick,
        "overrides": list(overrides),
        "runs": total,
        "collisions": sum(r["collisions"] for r in reports),
        "wall_seconds": time.perf_counter() - t0,
        "sim_seconds": sum(r["sim_seconds"] for r in reports),
        "groups": reports,
        "failures": failed,
    }
    write_json(out / "campaign.json", report)
    return report
