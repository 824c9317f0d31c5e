"""Scenario files: one TOML file names everything a run needs (docs/method.md §10–§11; docs/scenarios.md).

A scenario file is validated on load (pydantic, unknown keys rejected); every error is a
:class:`~sprayavoid.errors.ConfigError` naming the file, the dotted field and the allowed
values. Relative paths (``vehicle``, ``profile``) are resolved against the scenario file's
folder. ``--set dotted.key=value`` overrides are applied to the raw table before validation
(:func:`apply_overrides`), so they are checked exactly like the file.

>>> sc = load_scenario(shipped_scenario_path("paper/segment3_gap4"))
>>> sc.mission().n_waypoints, sc.mission().ideal_length_m, sc.liquid_level
(9, 175.0, 0.1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapely.geometry import Point, Polygon

from ..avoidance.options import AvoidanceOptions
from ..config import read_toml, validate
from ..errors import ConfigError
from ..sensors.noise import SensorNoise
from ..vehicle.params import Vehicle, default_vehicle_path, load_vehicle
from ..world.obstacles import Obstacle
from ..world.specs import BoxSpec, CylinderSpec, FieldSpec, PolygonSpec
from .boustrophedon import boustrophedon_waypoints
from .coverage_plan import CoveragePlan, best_direction, plan_coverage
from .overrides import apply_overrides
from .scenario_spec import (
    DEFAULT_SWATH_WIDTH_M,
    MIN_DEFAULT_TIME_LIMIT_S,
    BoustrophedonSpec,
    Finite,
    GeoSpec,
    MissionSpec,
    Point2,
    Point3,
    ScenarioFile,
    SimOptions,
    SprayerSpec,
)
from .shipped import list_shipped_scenarios, shipped_scenario_path, shipped_scenarios_dir
from .waypoints import Mission


# --- footprints (independent of the world model; same geometry) --------------------------
def obstacle_footprint(spec: CylinderSpec | BoxSpec | PolygonSpec) -> Polygon:
    """Footprint polygon of an obstacle spec: the world obstacle's own
    (:attr:`sprayavoid.world.obstacles.Obstacle.footprint`; cylinders as an inscribed 128-gon)."""
    return Obstacle.from_spec(spec).footprint


def _describe(spec: CylinderSpec | BoxSpec | PolygonSpec) -> str:
    label = f" {spec.name!r}" if spec.name else ""
    if isinstance(spec, PolygonSpec):
        return f"polygon{label}"
    return f"{spec.type}{label} at ({spec.center_m[0]:g}, {spec.center_m[1]:g})"


# --- the resolved scenario ----------------------------------------------------------------
def _missing(path: Path) -> str:
    """Why ``path`` is not a file we can read: "not found", "is a folder" or "is not a regular file"."""
    if path.is_dir():
        return "is a folder, not a file"
    return "is not a regular file" if path.exists() else "not found"


def _resolve_path(value: str, base_dir: Path) -> Path:
    p = Path(value).expanduser()
    return p if p.is_absolute() else (base_dir / p)


#: the default time limit of a mission with a patch route (``mission.patch = "end"``), × the
#: lines' default: measured, the patch took up to 5.4 × the lines' flight at full tank (Segment 4)
PATCH_TIME_LIMIT_FACTOR = 3.0


def _default_time_limit(mission: Mission) -> float:
    """Generous simulated-time limit: 5 × (climb at 1 m/s + hold + legs at v_D + 10 s per leg), ≥ 900 s."""
    climb = float(mission.waypoints[1, 2] - mission.waypoints[0, 2])
    est = climb / 1.0 + mission.takeoff_hold_s + sum(leg.length_m / mission.speed_mps + 10.0 for leg in mission.legs)
    return max(MIN_DEFAULT_TIME_LIMIT_S, 5.0 * est)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario with its paths resolved, vehicle loaded and mission built.

    Attributes
    ----------
    spec: the validated file contents (after overrides)
    file: the scenario file, or None for a scenario built from a dict
    vehicle: the loaded vehicle
    vehicle_path: the vehicle file used
    profile_path: the avoidance profile file, or None (the caller picks the default)
    field: the field (given, the boustrophedon field, or the waypoints' bounding box grown by
        half the swath width)
    time_limit_s: the simulated-time limit (given or the default estimate)
    overrides: the ``--set`` items applied
    """

    spec: ScenarioFile
    file: Path | None
    vehicle: Vehicle
    vehicle_path: Path
    profile_path: Path | None
    field: FieldSpec
    time_limit_s: float
    _mission: Mission
    overrides: tuple[str, ...] = ()
    _plan: CoveragePlan | None = None

    # --- convenient views ---
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def liquid_level(self) -> float:
        return self.spec.liquid_level

    @property
    def seed(self) -> int:
        return self.spec.seed

    @property
    def obstacles(self) -> tuple[CylinderSpec | BoxSpec | PolygonSpec, ...]:
        return tuple(self.spec.obstacles)

    @property
    def avoidance(self) -> AvoidanceOptions:
        return self.spec.avoidance

    @property
    def sensor_noise(self) -> SensorNoise:
        return self.spec.sensor_noise

    @property
    def sim(self) -> SimOptions:
        return self.spec.sim

    @property
    def sprayer(self) -> SprayerSpec:
        return self.spec.sprayer

    @property
    def safe_distance_m(self) -> float:
        """d_s = x l_DA (Eq 16), m."""
        return self.spec.avoidance.safe_distance_multiplier * self.vehicle.frame.arm_length_m

    def mission(self) -> Mission:
        return self._mission

    def coverage_plan(self) -> CoveragePlan | None:
        """The cell-decomposition plan of a concave field or one with holes, else None."""
        return self._plan

    def keep_out_polygons(self) -> list[Polygon]:
        """The mission's keep-out zones (``mission.boustrophedon.holes_m``)."""
        return list(self._mission.keep_out)

    def obstacle_footprints(self) -> list[tuple[Polygon, float]]:
        """``(footprint, height m)`` per obstacle, for :mod:`sprayavoid.metrics.safety` (built once
        per scenario: the metrics, the record and the figures of a run each ask; shapely's
        polygons are immutable, so the list handed out is a fresh one over the same pairs)."""
        cached = self.__dict__.get("_footprints")
        if cached is None:
            cached = tuple((obstacle_footprint(o), o.height_m) for o in self.spec.obstacles)
            object.__setattr__(self, "_footprints", cached)
        return list(cached)

    def field_polygon(self) -> Polygon:
        return Polygon(self.field.boundary_m)

    def resolved_dict(self) -> dict[str, Any]:
        """Every resolved parameter, JSON-friendly (for ``summary.json``)."""
        m = self._mission
        spec = self.spec.model_dump(mode="json")
        out = {
            "name": self.name,
            "scenario_file": None if self.file is None else str(self.file),
            "overrides": list(self.overrides),
            "vehicle_file": str(self.vehicle_path),
            "vehicle_name": self.vehicle.name,
            "vehicle_hash": self.vehicle.dynamics_hash(),
            "profile_file": None if self.profile_path is None else str(self.profile_path),
            "liquid_level": self.liquid_level,
            "seed": self.seed,
            "time_limit_s": self.time_limit_s,
            "safe_distance_m": self.safe_distance_m,
            "mission": {**spec["mission"], **m.to_dict()},
            "obstacles": spec["obstacles"],
            "field": {"boundary_m": [list(p) for p in self.field.boundary_m]},
            "avoidance": spec["avoidance"],
            "sensor_noise": spec["sensor_noise"],
            "sim": spec["sim"],
            "sprayer": spec["sprayer"],
        }
        if spec.get("geo") is not None:
            out["geo"] = spec["geo"]
        return out


def _start_point(b: BoustrophedonSpec, poly: Polygon) -> tuple[float, float]:
    if isinstance(b.start_corner, str):
        x0, y0, x1, y1 = poly.bounds
        return {"sw": (x0, y0), "se": (x1, y0), "nw": (x0, y1), "ne": (x1, y1)}[b.start_corner]
    return (float(b.start_corner[0]), float(b.start_corner[1]))


#: the most spray lines a generated route may have (a 3 km wide field at a 1.5 m gap): beyond it
#: the route is refused before it is planned, with the numbers (planning and flying it would take
#: hours of the machine for one run)
MAX_ROUTE_LINES = 2000


def _check_route_size(b: BoustrophedonSpec, poly: Polygon, speed_mps: float, file: Path | None) -> None:
    """Refuse a generated route too large to plan and fly in one run, before any planning."""
    x0, y0, x1, y1 = poly.bounds
    width = math.hypot(x1 - x0, y1 - y0)  # the widest the field can be across any line direction
    lines = width / b.path_gap_m + 1.0
    if lines > MAX_ROUTE_LINES:
        length = poly.area / b.path_gap_m
        raise ConfigError(
            f"path_gap_m = {b.path_gap_m:g} m is too small for this field: it needs up to ≈ {lines:,.0f} spray "
            f"lines (≈ {length / 1000:,.0f} km, ≈ {length / speed_mps / 3600:,.0f} h at {speed_mps:g} m/s) and a "
            f"route may have at most {MAX_ROUTE_LINES}: split the field or widen the gap",
            file=file, field="mission.boustrophedon.path_gap_m",
        )


def _build_mission(
    spec: MissionSpec, file: Path | None, safe_distance_m: float
) -> tuple[Mission, FieldSpec | None, CoveragePlan | None]:
    if spec.boustrophedon is not None:
        b = spec.boustrophedon
        poly = b.field_polygon()
        ring = list(poly.exterior.coords)[:-1]
        _check_route_size(b, poly, spec.speed_mps, file)
        try:
            if b.needs_cells():
                plan = plan_coverage(
                    poly, b.path_gap_m, direction_deg=b.direction_deg, keep_out_buffer_m=safe_distance_m,
                    edge_offset_m=b.edge_offset_m, start_xy=_start_point(b, poly), last_line=b.last_line,
                    keep_out=b.keep_out(),
                )
                xy = plan.route_xy
                z = float(b.altitude_m)
                wp = [(xy[0, 0], xy[0, 1], 0.0)] + [(x, y, z) for x, y in xy]
                mission = Mission(wp, spec.speed_mps, b.path_gap_m, spec.takeoff_hold_s, spray_legs=plan.spray,
                                  keep_out=tuple(b.keep_out()))
                return mission, FieldSpec(boundary_m=ring), plan
            direction = b.direction_deg
            if direction == "auto":
                direction = best_direction(poly, b.path_gap_m, edge_offset_m=b.edge_offset_m, last_line=b.last_line)
            wp = boustrophedon_waypoints(
                poly,
                b.path_gap_m,
                altitude_m=b.altitude_m,
                start_corner=b.start_corner,
                direction_deg=direction,
                last_line=b.last_line,
                edge_offset_m=b.edge_offset_m,
            )
        except ValueError as exc:
            raise ConfigError(str(exc), file=file, field="mission.boustrophedon") from None
        try:
            mission = Mission(wp, spec.speed_mps, b.path_gap_m, spec.takeoff_hold_s)
        except ValueError as exc:  # lines so close that a connecting leg has no length
            raise ConfigError(
                f"{exc}: path_gap_m = {b.path_gap_m:g} m is too small for a route over this field", file=file,
                field="mission.boustrophedon.path_gap_m",
            ) from None
        return mission, FieldSpec(boundary_m=ring), None
    assert spec.waypoints_m is not None
    swath = spec.swath_width_m if spec.swath_width_m is not None else DEFAULT_SWATH_WIDTH_M
    try:
        return Mission(spec.waypoints_m, spec.speed_mps, swath, spec.takeoff_hold_s), None, None
    except ValueError as exc:  # the model validators catch these first; keep the message if not
        raise ConfigError(str(exc), file=file, field="mission.waypoints_m") from None


def _waypoint_field(mission: Mission) -> FieldSpec:
    xy = mission.waypoints[:, :2]
    h = 0.5 * mission.path_gap_m
    return FieldSpec.rectangle(
        float(xy[:, 0].min()) - h, float(xy[:, 0].max()) + h, float(xy[:, 1].min()) - h, float(xy[:, 1].max()) + h
    )


def scenario_from_dict(
    raw: dict[str, Any],
    *,
    base_dir: str | Path = ".",
    file: str | Path | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    liquid: float | None = None,
    override_source: str = "--set",
) -> Scenario:
    """Validate and resolve a raw scenario table (as read from TOML).

    ``overrides`` (``dotted.key=value``) and ``liquid`` (the ``--liquid`` option, replacing
    ``liquid_level``) are applied before validation. Paths resolve against ``base_dir``. An error
    in an overridden value ends with "(value from OVERRIDE_SOURCE)" (``--set``, a sweep's grid).
    """
    file_p = None if file is None else Path(file)
    base = Path(base_dir)
    data = apply_overrides(raw, list(overrides), file=file_p)
    if liquid is not None:
        data["liquid_level"] = liquid
    try:
        spec = validate(ScenarioFile, data, file=file_p)
    except ConfigError as exc:
        set_keys = {o.split("=", 1)[0].strip() for o in overrides} | ({"liquid_level"} if liquid is not None else set())
        if exc.field and any(exc.field == k or exc.field.startswith(k + ".") or exc.field.startswith(k + "[") for k in set_keys):
            source = "--liquid" if exc.field == "liquid_level" and liquid is not None else override_source
            raise ConfigError(f"{exc.message} (value from {source})", file=exc.file, field=exc.field) from None
        raise
    if not spec.name:
        spec = spec.model_copy(update={"name": file_p.stem if file_p is not None else "scenario"})

    # vehicle and profile files
    if spec.vehicle is None:
        vehicle_path = default_vehicle_path()
    else:
        vehicle_path = _resolve_path(spec.vehicle, base)
        if not vehicle_path.is_file():
            raise ConfigError(f"vehicle file {_missing(vehicle_path)}: {vehicle_path}", file=file_p, field="vehicle")
    vehicle = load_vehicle(vehicle_path)
    profile_path = None
    if spec.profile is not None:
        profile_path = _resolve_path(spec.profile, base)
        if not profile_path.is_file():
            raise ConfigError(f"avoidance profile file {_missing(profile_path)}: {profile_path}", file=file_p, field="profile")

    safe_distance = spec.avoidance.safe_distance_multiplier * vehicle.frame.arm_length_m
    mission, route_field, plan = _build_mission(spec.mission, file_p, safe_distance)

    # cross-field checks
    arm = vehicle.frame.arm_length_m
    x0, y0 = float(mission.waypoints[0, 0]), float(mission.waypoints[0, 1])
    takeoff = Point(x0, y0)
    for i, ob in enumerate(spec.obstacles):
        d = obstacle_footprint(ob).distance(takeoff)
        if d <= arm:
            where = "contains the takeoff point" if d == 0.0 else f"is {d:.3g} m from the takeoff point"
            raise ConfigError(
                f"{_describe(ob)} {where} ({x0:g}, {y0:g}); obstacles must be more than the arm length "
                f"l_DA = {arm:g} m away from it",
                file=file_p,
                field=f"obstacles[{i}]",
            )
    fld = spec.field or route_field or _waypoint_field(mission)
    time_limit = spec.time_limit_s
    if time_limit is None:
        # a patch route after the lines may take several times as long as the lines (docs/patch.md)
        time_limit = _default_time_limit(mission) * (PATCH_TIME_LIMIT_FACTOR if spec.mission.patch == "end" else 1.0)
    return Scenario(
        spec=spec,
        file=file_p,
        vehicle=vehicle,
        vehicle_path=vehicle_path,
        profile_path=profile_path,
        field=fld,
        time_limit_s=float(time_limit),
        overrides=tuple(overrides),
        _mission=mission,
        _plan=plan,
    )


def load_scenario(
    path: str | Path, overrides: list[str] | tuple[str, ...] = (), liquid: float | None = None,
    override_source: str = "--set",
) -> Scenario:
    """Read, override, validate and resolve a scenario file; errors are :class:`ConfigError`
    (an overridden value's error says it came from ``override_source``)."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError("is a folder, expected a scenario .toml file", file=p)
    raw = read_toml(p)
    return scenario_from_dict(raw, base_dir=p.resolve().parent, file=p, overrides=overrides, liquid=liquid,
                              override_source=override_source)


#: the names this module has always offered (the file model, the overrides and the shipped
#: registry now live in their own modules: scenario_spec, overrides, shipped)
__all__ = [
    "DEFAULT_SWATH_WIDTH_M", "MIN_DEFAULT_TIME_LIMIT_S", "MAX_ROUTE_LINES", "BoustrophedonSpec", "Finite", "GeoSpec",
    "MissionSpec", "Point2", "Point3", "Scenario", "ScenarioFile", "SimOptions", "SprayerSpec", "apply_overrides",
    "list_shipped_scenarios", "load_scenario", "obstacle_footprint", "scenario_from_dict", "shipped_scenario_path",
    "shipped_scenarios_dir",
]
