"""Run a scenario end to end: resolve it, fly the closed loop, compute the metrics, write the
results. This is what ``sprayavoid run`` and the experiments call.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..avoidance.config import AvoidanceConfig
from ..errors import ConfigError
from ..io.tables import write_json, write_table
from ..metrics.summary import scenario_metrics
from ..metrics.trajectory import Trajectory
from ..mission.run_up import line_legs, run_up_route
from ..mission.scenario import Scenario
from ..mission.waypoints import Mission
from ..sim.core import L_LEG, L_PHASE, L_POS, L_QUAT, L_T
from ..sim.loop import LoopSettings, RunResult, Simulator
from ..sim.patch_phase import PatchSettings
from ..sim.policy import AvoidancePolicy, PaperMachine
from ..sim.run_up import dry_start_m, level_acceleration
from ..sim.sprayer import Sprayer
from ..sysid.profile import Profile, default_profile, load_profile
from ..vehicle.params import Vehicle
from ..vehicle.quat import euler_from_quat
from ..world.world import World

log = logging.getLogger(__name__)

#: dense-log decimation: one row every this many 1 kHz steps (5 → 200 Hz; the metrics change by
#: well under a millimetre / a hundredth of a percent, see tests/test_sim_run.py)
LOG_EVERY = 5


@dataclass
class RunOutcome:
    """A finished run: the raw logs, the trajectory the metrics used and the summary."""

    scenario: Scenario
    result: RunResult
    trajectory: Trajectory
    summary: dict[str, Any]


def flight_vehicle(scenario: Scenario) -> Vehicle:
    """The scenario's vehicle with the body drag switched off unless ``[sim] drag = true``.

    Wind acts only through drag, so a wind without drag would be silently ignored: that is an
    error naming ``sim.wind_mps``.
    """
    v = scenario.vehicle
    has_drag = scenario.sim.drag and any(c > 0.0 for c in (*v.drag.linear_ns_per_m, *v.drag.quadratic_ns2_per_m2))
    if any(w != 0.0 for w in scenario.sim.wind_mps) and not has_drag:
        raise ConfigError(
            "wind acts on the vehicle only through body drag: set `sim.drag = true` and give non-zero "
            "`[drag]` coefficients in the vehicle file (the paper's vehicle has none)",
            file=scenario.file,
            field="sim.wind_mps",
        )
    if scenario.sim.drag:
        return v
    return v.model_copy(update={"drag": v.drag.model_copy(update={"linear_ns_per_m": (0.0, 0.0, 0.0),
                                                                    "quadratic_ns2_per_m2": (0.0, 0.0, 0.0)})})


def resolve_profile(scenario: Scenario) -> Profile:
    """The avoidance profile of the scenario's vehicle (its own file or the shipped one).

    A profile identified for another d_DR than the scenario's is an error: its v_A would not give
    the drift the machine plans with.
    """
    vehicle = scenario.vehicle
    path = scenario.profile_path
    profile = load_profile(path, vehicle) if path is not None else default_profile(vehicle)
    drift = scenario.avoidance.drift_m
    if abs(profile.d_dr_m - drift) > 1e-9:
        raise ConfigError(
            f"the avoidance profile was identified for d_DR = {profile.d_dr_m:g} m but the scenario asks for "
            f"{drift:g} m; run `sprayavoid sysid VEHICLE_FILE --d-dr {drift:g} --out PROFILE.toml` and set `profile`",
            file=scenario.file,
            field="avoidance.drift_m",
        )
    return profile


def loop_settings(scenario: Scenario, tick_log: bool = True) -> LoopSettings:
    """The loop settings of a scenario (rates, limits, wind, tank drain; ``tick_log`` False: the run
    keeps only the time and the machine's state of each tick, for a batch run that writes no log)."""
    m = scenario.mission()
    sim = scenario.sim
    drain_kg_per_m = drain_kg_per_s = 0.0
    if sim.tank_drain:
        if sim.flow_lps is not None:
            drain_kg_per_s = sim.flow_lps * sim.liquid_density_kg_per_l
        else:
            # dose × swath: litres per metre of spray line
            drain_kg_per_m = sim.application_rate_l_per_ha * m.path_gap_m / 10_000.0 * sim.liquid_density_kg_per_l
    waypoints = np.asarray(m.waypoints, dtype=float)
    extension = run_up_extension_m(scenario)
    if extension > 0.0:
        keep_out = scenario.keep_out_polygons()
        forbidden = shapely.union_all([z.buffer(scenario.safe_distance_m) for z in keep_out]) if keep_out else None
        waypoints = run_up_route(waypoints, extension, line_legs(len(waypoints) - 2, m.spray_legs), forbidden)
    return LoopSettings(
        waypoints=waypoints,
        speed_mps=m.speed_mps,
        liquid_level=scenario.liquid_level,
        time_limit_s=scenario.time_limit_s,
        takeoff_hold_s=m.takeoff_hold_s,
        seed=scenario.seed,
        physics_hz=float(sim.physics_rate_hz),
        log_every=LOG_EVERY,
        wind_mps=tuple(sim.wind_mps),
        drain_kg_per_m=drain_kg_per_m,
        drain_kg_per_s=drain_kg_per_s,
        spray_legs=m.spray_legs,
        sprayer=Sprayer.from_spec(scenario.sprayer),
        swath_width_m=m.path_gap_m,
        patch=patch_settings(scenario),
        tick_log=tick_log,
    )


def run_up_extension_m(scenario: Scenario) -> float:
    """How far each spray line is flown past its ends (``mission.boustrophedon.run_up = "auto"``,
    :func:`~sprayavoid.mission.run_up.run_up_route`): the dry start at the scenario's liquid
    level (:func:`~sprayavoid.sim.run_up.dry_start_m`), so the pump runs from where the line
    begins; 0 without a run-up (``"off"``, the sprayer rule ``"legs"``, a waypoint route), m. A
    field planned in cells runs its lines up too, each end only as far as it stays d_s from the
    keep-out zones (:func:`~sprayavoid.mission.run_up.run_up_route`)."""
    b = scenario.spec.mission.boustrophedon
    sprayer = scenario.sprayer
    if b is None or b.run_up == "off" or sprayer.rule != "speed":
        return 0.0
    acc = level_acceleration(scenario.vehicle, scenario.liquid_level)
    return dry_start_m(acc, sprayer.min_speed_mps, sprayer.on_delay_s)


#: the patch route keeps this far inside the field grown by half a swath (overshoot at pass ends), m
PATCH_EDGE_ROOM_M = 0.3


def patch_settings(scenario: Scenario) -> PatchSettings | None:
    """The patch phase of a scenario (None when ``mission.patch = "off"``): the route keeps d_s
    from the scenario's obstacle footprints (the surveyed obstacle map, docs/patch.md)."""
    spec = scenario.spec.mission
    if spec.patch == "off":
        return None
    from ..metrics.coverage import ideal_region

    m = scenario.mission()
    legs = m.legs
    longest = max(legs, key=lambda leg: leg.length_m) if legs else None
    return PatchSettings(
        mode=spec.patch, min_area_m2=spec.patch_min_area_m2, ideal=ideal_region(m),
        footprints=tuple(fp for fp, _ in scenario.obstacle_footprints()), safe_distance_m=scenario.safe_distance_m,
        width_m=m.path_gap_m, line_direction_rad=longest.heading_rad if longest is not None else 0.0,
        pump_min_speed_mps=scenario.sprayer.min_speed_mps if scenario.sprayer.rule == "speed" else 0.0,
        pump_on_delay_s=scenario.sprayer.on_delay_s if scenario.sprayer.rule == "speed" else 0.0,
        keep_out=tuple(scenario.keep_out_polygons()),
        # the patch stays inside the field grown by half a swath, less room for the flown path's overshoot
        bounds=scenario.field_polygon().buffer(max(0.0, 0.5 * m.path_gap_m - PATCH_EDGE_ROOM_M), join_style="mitre"),
    )


def trajectory_of(result: RunResult, mission: Mission) -> Trajectory:
    """The metrics' view of the dense log (spraying on during the legs and their alignments,
    on the legs the ``mission`` sprays)."""
    d = result.dense
    if len(d) == 0:
        raise ValueError("the run produced no samples")
    phase = d[:, L_PHASE]
    leg = d[:, L_LEG].astype(np.int64)
    pump = result.spray.get("pump") if result.spray else None
    # the sprayer model's pump (issue 11) when the run has one, else the mission's sprayer rule
    has_pump = pump is not None and len(pump) == len(d)
    spraying = np.asarray(pump, dtype=bool) if has_pump else mission.spraying(phase, leg)
    return Trajectory(t=d[:, L_T], pos=d[:, L_POS], euler=euler_from_quat(d[:, L_QUAT]), spraying=spraying, leg=leg)


def simulator(scenario: Scenario, policy: AvoidancePolicy | None = None, tick_log: bool = True) -> Simulator:
    """The step-wise closed loop of ``scenario`` (:class:`~sprayavoid.sim.loop.Simulator`), with
    an avoidance ``policy`` of your own (default: the paper's machine). Fly it with ``step()``;
    :func:`outcome` computes the summary of what it flew (``tick_log``: :func:`loop_settings`)."""
    vehicle = flight_vehicle(scenario)
    velocity = resolve_profile(scenario).velocity()
    log.info("flying %s: vehicle %s, liquid %.2f, %d obstacles, v_A from %s", scenario.name, vehicle.name,
             scenario.liquid_level, len(scenario.obstacles), velocity.source)
    world = World.from_specs(scenario.obstacles, scenario.field)
    avoidance = AvoidanceConfig.from_vehicle(vehicle, scenario.avoidance, velocity)
    sim = Simulator(vehicle, world, avoidance, loop_settings(scenario, tick_log), noise=scenario.sensor_noise, policy=policy)
    sim.scenario = scenario
    return sim


def run_scenario(
    scenario: Scenario, progress=None, policy: AvoidancePolicy | None = None, overlap: bool = True, tick_log: bool = True
) -> RunOutcome:
    """Fly ``scenario`` to the end and compute its summary (nothing is written; ``overlap``:
    compute ``overlap_m2``, else it is None; ``tick_log`` False: the result's tick log holds only
    the time and the machine's state — the summary is the same)."""
    sim = simulator(scenario, policy, tick_log)
    sim.fly(progress)
    return outcome(scenario, sim, overlap=overlap)


def outcome(scenario: Scenario, sim: Simulator, overlap: bool = True) -> RunOutcome:
    """The logs and the summary of what ``sim`` (:func:`simulator` of ``scenario``) has flown
    (``overlap``: compute ``overlap_m2``, else it is None)."""
    result, vehicle, world = sim.result(), sim.vehicle, sim.world
    traj = trajectory_of(result, scenario.mission())
    end = result.mission_time_s if math.isfinite(result.mission_time_s) else None
    # avoidances are counted from the paper machine's state per tick (the tick log); another
    # policy's states mean nothing to that count (it reports 0)
    states = result.ticks["state"] if isinstance(sim.policy, PaperMachine) else None
    metrics = scenario_metrics(traj, scenario, states=states, end_time_s=end)
    # the mission time is the flight's own completion instant (exact, not the decimated log's)
    metrics["mission_time_s"] = result.mission_time_s if result.status == "completed" else None
    metrics.update(spray_summary(traj, scenario, result, end, overlap=overlap))
    summary: dict[str, Any] = {
        "status": result.status,
        "reason": result.reason,
        **metrics,
        "shield_interventions": int(result.shield.get("interventions", 0)),
        "shield_active_s": float(result.shield.get("active_s", 0.0)),
        "joins_planned": int(result.shield.get("joins_planned", 0)),
        "leg_starts_moved": int(result.shield.get("leg_starts_moved", 0)),
        "legs_skipped": int(result.shield.get("legs_skipped", 0)),
        "leg_ends_given_up": int(result.shield.get("leg_ends_given_up", 0)),
        "flown_over": flown_over_report(result, world, scenario, vehicle),
        "sim_time_s": result.sim_time_s,
        "wall_time_s": result.wall_time_s,
        "rtf": result.sim_time_s / result.wall_time_s if result.wall_time_s > 0 else None,
        "timing_s": result.timing_s,
        "v_a_source": sim.avoidance.velocity.source,
        "transitions": result.transitions,
        "scenario": scenario.resolved_dict(),
    }
    log.info("%s: %s (%s), %.1f s simulated in %.2f s", scenario.name, result.status, result.reason,
             result.sim_time_s, result.wall_time_s)
    return RunOutcome(scenario, result, traj, summary)


def spray_summary(
    traj: Trajectory, scenario: Scenario, result: RunResult, end: float | None, overlap: bool = True
) -> dict[str, Any]:
    """Sprayable coverage, missed pieces, overlap (unless ``overlap`` is off) and the patch figures (issue 11)."""
    from ..metrics.coverage import ideal_region
    from ..metrics.missed import spray_metrics

    m = scenario.mission()
    return spray_metrics(
        traj.until(end) if end is not None else traj, ideal_region(m), [fp for fp, _ in scenario.obstacle_footprints()],
        safe_distance_m=scenario.safe_distance_m, width_m=m.path_gap_m, patch=result.spray.get("patch"),
        overlap=overlap,
    )


def flown_over_report(result: RunResult, world: World, scenario: Scenario, vehicle: Vehicle) -> list[dict[str, Any]]:
    """The obstacles the 3-D threat rule judged lower than the body and flew over on purpose,
    each with its name, the radar's bound on its top and the vertical clearance of the body's
    lowest point over it (None when the vehicle never passed over it), m."""
    from shapely import contains_xy

    from ..sim.loop import body_bottom_m

    bottom = body_bottom_m(vehicle)
    reach = vehicle.frame.arm_length_m + (vehicle.body.rotor_radius_m or 0.0)
    d = result.dense
    out = []
    footprints = scenario.obstacle_footprints()
    for entry in result.flown_over:
        k = entry["obstacle"]
        ob = scenario.obstacles[k]
        fp = footprints[k][0].buffer(reach)
        sub = d[::5]
        over = contains_xy(fp, sub[:, 1], sub[:, 2]) if len(sub) else np.zeros(0, dtype=bool)
        vertical = float(sub[over, 3].min()) - bottom - ob.height_m if over.any() else None
        out.append({
            "obstacle": getattr(ob, "name", None) or k, "height_m": ob.height_m, "top_bound_m": entry["top_bound_m"],
            "vertical_clearance_m": vertical,
        })
    return out


def dense_columns(result: RunResult) -> dict[str, np.ndarray]:
    """The dense log as named columns (plus Euler angles in degrees)."""
    cols = {name: result.dense[:, i] for i, name in enumerate(result.dense_columns)}
    e = np.degrees(euler_from_quat(result.dense[:, L_QUAT])) if len(result.dense) else np.zeros((0, 3))
    cols.update(roll_deg=e[:, 0], pitch_deg=e[:, 1], yaw_deg=e[:, 2])
    spray = result.spray or {}
    if spray.get("pump") is not None and len(spray["pump"]) == len(result.dense):
        cols["pump"] = np.asarray(spray["pump"], dtype=bool)  # the sprayer's pump (issue 11)
    if spray.get("patch_rows") is not None and len(spray["patch_rows"]) == len(result.dense):
        cols["patch"] = np.asarray(spray["patch_rows"], dtype=bool)  # a patch leg
    return cols


#: every file :func:`write_outcome` may write (the ones this run does not write are removed, so a
#: second run into the same folder leaves no stale log or figure of the first)
RUN_FILES = ("summary.json", "log.parquet", "log.csv", "trajectory.parquet", "top_view.png", "timeseries.png")


def write_outcome(outcome: RunOutcome, out_dir: Path, csv: bool = False, figures: bool = True) -> dict[str, Path]:
    """Write ``summary.json``, ``log.parquet`` (+ ``log.csv``), ``trajectory.parquet`` and figures.

    The files of :data:`RUN_FILES` already in ``out_dir`` that this run does not write (an earlier
    run's ``log.csv`` or figures) are removed; ``summary.json`` is removed first, so that a folder
    interrupted while being rewritten never pairs an old summary with new logs.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").unlink(missing_ok=True)
    paths = {
        "summary": out_dir / "summary.json",
        "log": out_dir / "log.parquet",
        "trajectory": out_dir / "trajectory.parquet",
    }
    write_table(paths["log"], outcome.result.ticks, csv=csv)
    if csv:
        paths["log_csv"] = out_dir / "log.csv"
    write_table(paths["trajectory"], dense_columns(outcome.result))
    write_json(paths["summary"], outcome.summary)
    if figures:
        from ..report.run_figures import run_figures

        paths.update(run_figures(out_dir, outcome.scenario))
    written = {Path(p).name for p in paths.values()}
    for name in RUN_FILES:
        if name not in written:
            (out_dir / name).unlink(missing_ok=True)
    return paths
