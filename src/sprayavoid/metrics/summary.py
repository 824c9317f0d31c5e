"""All metrics of one flight as the ``summary.json`` dictionary (issue 5; docs/method.md §9).

The simulation adds ``status``, ``sim_time_s``, ``wall_time_s``, ``rtf`` and the scenario's
resolved parameters; this module produces the flight's measured figures, in this order:

=========================== ======================================================
key                         meaning
=========================== ======================================================
mission_time_s              takeoff start to completion of the last leg, s
actual_length_m             3-D flown length, takeoff included, m
ideal_length_m              waypoint polyline length, takeoff included, m
increased_length_m          actual − ideal, m
coverage_pct                A_CP (Eq 31), % (null for a mission without legs)
coverage_area_m2            A_C, sprayed area inside the ideal region, m²
ideal_area_m2               A_CI (Eq 30), m²
avg_z_fall_cm               time-weighted mean of max(0, z_ref − z) while spraying, cm
max_z_fall_cm               its maximum, cm
y_max_move_cm               largest |cross-track| from the current leg line, cm
roll_max_pos_deg            largest roll to the right-wing-down (positive) side, deg
roll_max_neg_deg            largest roll to the negative side, as a magnitude, deg
min_clearance_m             smallest centre-to-obstacle distance, m (null without obstacles)
collisions                  number of contact episodes (a body part meets an obstacle; the
                            arms alone without a body model)
safe_distance_shortfall_m   max(0, d_s − min clearance), m
avoidances                  number of avoidances (first sidestep … back in q0)
avoidance_sides             side of each avoidance, "left" / "right"
contact_part                part touching at the first contact: "arm", "rotor", "tank",
                            "gear", "boom" (null without contact)
contact_obstacle            the obstacle it touches: its name, or its index if unnamed (null)
min_body_clearance_m        smallest 3-D distance from the whole body to an obstacle, m (0 in
                            contact; null without obstacles)
min_body_clearance_part     the body part at that distance (null without obstacles)
min_body_clearance_obstacle the obstacle at that distance: name or index (null)
min_clearance_obstacle      the obstacle at min_clearance_m (centre): name or index (null)
=========================== ======================================================

Obstacles are named by their ``name`` when they have one, else by their index (an integer).

Non-finite numbers (NaN, inf) become ``None`` so that the dictionary is valid JSON.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from ..mission.waypoints import Mission
from ..vehicle.body import BodyModel, body_model
from .coverage import DEFAULT_TOLERANCE_M, coverage
from .flight import flight_metrics
from .safety import ObstacleGeometry, avoidance_events, safety_metrics
from .trajectory import Trajectory

if TYPE_CHECKING:
    from ..mission.scenario import Scenario

__all__ = ["SUMMARY_KEYS", "Trajectory", "compute_metrics", "scenario_metrics"]

SUMMARY_KEYS = (
    "mission_time_s",
    "actual_length_m",
    "ideal_length_m",
    "increased_length_m",
    "coverage_pct",
    "coverage_area_m2",
    "ideal_area_m2",
    "avg_z_fall_cm",
    "max_z_fall_cm",
    "y_max_move_cm",
    "roll_max_pos_deg",
    "roll_max_neg_deg",
    "min_clearance_m",
    "collisions",
    "safe_distance_shortfall_m",
    "avoidances",
    "avoidance_sides",
    "contact_part",
    "contact_obstacle",
    "min_body_clearance_m",
    "min_body_clearance_part",
    "min_body_clearance_obstacle",
    "min_clearance_obstacle",
)


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _label(index: int, names: Sequence[str] | None) -> str | int | None:
    """An obstacle's name, or its index if it has none; None for index −1."""
    if index < 0:
        return None
    if names is not None and index < len(names) and names[index]:
        return str(names[index])
    return int(index)


def compute_metrics(
    traj: Trajectory,
    mission: Mission,
    obstacles: Sequence[ObstacleGeometry] = (),
    *,
    arm_length_m: float,
    safe_distance_m: float,
    arm_angle_rad: float = math.pi / 4,
    states: Iterable[object] | None = None,
    end_time_s: float | None = None,
    coverage_tolerance_m: float = DEFAULT_TOLERANCE_M,
    body: BodyModel | None = None,
    obstacle_names: Sequence[str] | None = None,
) -> dict[str, Any]:
    """The ``summary.json`` metrics of a flight.

    Parameters
    ----------
    traj: the flown trajectory (dense log or a decimated copy)
    mission: the mission flown (ideal path, swath width, legs)
    obstacles: ``(footprint polygon, height m)`` of each obstacle
    arm_length_m, arm_angle_rad: l_DA and α of the vehicle (arm tips for collisions)
    safe_distance_m: d_s = x l_DA, m
    states: the avoidance machine's state per log row (``"q0"`` … ``"q10"``), for the
        avoidance count and sides; ``None`` → 0 avoidances
    end_time_s: completion time of the last leg, s; later samples are ignored (default: all)
    coverage_tolerance_m: decimation tolerance of the coverage computation, m
    body: the vehicle's whole body for contact and body clearance
        (:func:`sprayavoid.vehicle.body.body_model`); ``None`` → the arms alone
    obstacle_names: name of each obstacle ("" for none), for the obstacle keys
    """
    if end_time_s is not None:
        traj = traj.until(end_time_s)
    fm = flight_metrics(traj, mission, end_time_s)
    cov = coverage(mission, traj.xy, traj.spraying, coverage_tolerance_m)
    saf = safety_metrics(
        traj.t,
        traj.pos,
        traj.euler,
        obstacles,
        arm_length_m=arm_length_m,
        safe_distance_m=safe_distance_m,
        arm_angle_rad=arm_angle_rad,
        body=body,
    )
    n_av, sides = avoidance_events(states) if states is not None else (0, [])
    out: dict[str, Any] = {
        "mission_time_s": _finite(fm.mission_time_s),
        "actual_length_m": _finite(fm.actual_length_m),
        "ideal_length_m": _finite(fm.ideal_length_m),
        "increased_length_m": _finite(fm.increased_length_m),
        "coverage_pct": _finite(cov.coverage_pct),
        "coverage_area_m2": _finite(cov.coverage_area_m2),
        "ideal_area_m2": _finite(cov.ideal_area_m2),
        "avg_z_fall_cm": _finite(fm.avg_z_fall_cm),
        "max_z_fall_cm": _finite(fm.max_z_fall_cm),
        "y_max_move_cm": _finite(fm.y_max_move_cm),
        "roll_max_pos_deg": _finite(fm.roll_max_pos_deg),
        "roll_max_neg_deg": _finite(fm.roll_max_neg_deg),
        "min_clearance_m": _finite(saf.min_clearance_m),
        "collisions": int(saf.collisions),
        "safe_distance_shortfall_m": _finite(saf.safe_distance_shortfall_m),
        "avoidances": int(n_av),
        "avoidance_sides": list(sides),
        "contact_part": saf.first_collision_part,
        "contact_obstacle": _label(saf.first_collision_obstacle, obstacle_names),
        "min_body_clearance_m": _finite(saf.min_body_clearance_m),
        "min_body_clearance_part": saf.min_body_clearance_part,
        "min_body_clearance_obstacle": _label(saf.min_body_clearance_obstacle, obstacle_names),
        "min_clearance_obstacle": _label(saf.min_clearance_obstacle, obstacle_names),
    }
    assert tuple(out) == SUMMARY_KEYS
    return out


def scenario_metrics(
    traj: Trajectory,
    scenario: Scenario,
    *,
    states: Iterable[object] | None = None,
    end_time_s: float | None = None,
) -> dict[str, Any]:
    """:func:`compute_metrics` with the mission, obstacles (and names), the vehicle's arm geometry
    and whole body, and d_s taken from a scenario."""
    v = scenario.vehicle
    return compute_metrics(
        traj,
        scenario.mission(),
        scenario.obstacle_footprints(),
        arm_length_m=v.frame.arm_length_m,
        arm_angle_rad=v.arm_angle_rad,
        safe_distance_m=scenario.safe_distance_m,
        states=states,
        end_time_s=end_time_s,
        body=body_model(v),
        obstacle_names=[o.name for o in scenario.obstacles],
    )
