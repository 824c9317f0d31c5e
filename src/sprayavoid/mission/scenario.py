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

import copy
import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import shapely
from pydantic import Field, StrictBool, field_validator, model_validator
from shapely.geometry import Point, Polygon

from ..avoidance.options import AvoidanceOptions
from ..config import StrictModel, read_toml, validate
from ..errors import ConfigError
from ..sensors.noise import SensorNoise
from ..vehicle.params import Vehicle, default_vehicle_path, load_vehicle
from ..world.obstacles import Obstacle
from ..world.specs import BoxSpec, CylinderSpec, FieldSpec, ObstacleSpec, PolygonSpec
from .boustrophedon import boustrophedon_waypoints, rectangle
from .coverage_plan import CoveragePlan, best_direction, plan_coverage
from .waypoints import MIN_LEG_HORIZONTAL_M, TAKEOFF_XY_TOLERANCE_M, Mission

Finite = Annotated[float, Field(allow_inf_nan=False)]
Point2 = tuple[Finite, Finite]
Point3 = tuple[Finite, Finite, Finite]

#: Swath width of an explicit-waypoint mission when ``mission.swath_width_m`` is not given, m.
DEFAULT_SWATH_WIDTH_M = 3.0
#: Lower bound of the default time limit, s.
MIN_DEFAULT_TIME_LIMIT_S = 900.0


# --- file model ---------------------------------------------------------------------------
class BoustrophedonSpec(StrictModel):
    """``[mission.boustrophedon]``: a back-and-forth route over a rectangle or a polygon field.

    A convex field without holes gets the single boustrophedon of
    :func:`~sprayavoid.mission.boustrophedon.boustrophedon_waypoints` (the paper's routes); a concave
    field or one with ``holes_m`` gets a cell decomposition
    (:func:`~sprayavoid.mission.coverage_plan.plan_coverage`, docs/fields.md).
    """

    x_range_m: tuple[Finite, Finite] | None = Field(None, description="field rectangle [x_min, x_max], m")
    y_range_m: tuple[Finite, Finite] | None = Field(None, description="field rectangle [y_min, y_max], m")
    polygon_m: list[Point2] | None = Field(
        None, description="field polygon vertices (concave allowed), m (instead of the ranges)"
    )
    holes_m: list[list[Point2]] = Field(
        default_factory=list, description="keep-out zones inside the field (ponds, buildings), each a vertex list, m"
    )
    path_gap_m: float = Field(gt=0.0, le=1000.0, description="L_SP: line spacing and swath width, m")
    altitude_m: float = Field(gt=0.0, le=500.0, description="flight altitude of the lines, m")
    start_corner: Literal["sw", "se", "nw", "ne"] | Point2 = Field(
        "nw", description="bounding-box corner (sw, se, nw, ne) or [x, y] point the route starts nearest"
    )
    direction_deg: Annotated[float, Field(ge=-360.0, le=360.0)] | Literal["auto"] = Field(
        0.0, description="line direction, CCW from world x, deg, or \"auto\" (the direction with the fewest lines)"
    )
    last_line: Literal["far_edge", "within"] = Field(
        "far_edge", description="width not a multiple of the gap: add a line on the far edge, or keep whole gaps only"
    )
    edge_offset_m: float = Field(
        0.0, ge=0.0, le=1000.0, description="headland: first/last line distance from the field's outer edge, m"
    )

    @field_validator("start_corner", mode="before")
    @classmethod
    def _corner(cls, v: Any) -> Any:
        if isinstance(v, str) and v not in ("sw", "se", "nw", "ne"):
            raise ValueError(f"must be one of 'sw', 'se', 'nw', 'ne' or an [x, y] point, got {v!r}")
        if not isinstance(v, (str, list, tuple)):
            raise ValueError(f"must be one of 'sw', 'se', 'nw', 'ne' or an [x, y] point, got {v!r}")
        return v

    @field_validator("direction_deg", mode="before")
    @classmethod
    def _direction(cls, v: Any) -> Any:
        if isinstance(v, str) and v != "auto":
            raise ValueError(f"must be a number of degrees or \"auto\", got {v!r}")
        return v

    @model_validator(mode="after")
    def _one_field_shape(self) -> BoustrophedonSpec:
        has_rect = self.x_range_m is not None or self.y_range_m is not None
        if has_rect and self.polygon_m is not None:
            raise ValueError("give either x_range_m and y_range_m, or polygon_m, not both")
        if not has_rect and self.polygon_m is None:
            raise ValueError("give the field as x_range_m and y_range_m, or as polygon_m")
        if has_rect:
            if self.x_range_m is None or self.y_range_m is None:
                raise ValueError("a rectangle needs both x_range_m and y_range_m")
            for name, (lo, hi) in (("x_range_m", self.x_range_m), ("y_range_m", self.y_range_m)):
                if not lo < hi:
                    raise ValueError(f"{name} must be [min, max] with min < max, got [{lo:g}, {hi:g}]")
        else:
            poly = Polygon(self.polygon_m)
            if len(self.polygon_m) < 3 or not poly.is_valid or poly.area <= 0.0:
                raise ValueError(
                    "polygon_m must be a simple polygon (no self-intersection) with at least 3 vertices and positive area"
                )
        outer = self.outer_polygon()
        for i, h in enumerate(self.holes_m):
            hole = Polygon(h)
            if len(h) < 3 or not hole.is_valid or hole.area <= 0.0:
                raise ValueError(f"holes_m[{i}] must be a simple polygon with at least 3 vertices and positive area")
            if not outer.intersects(hole):
                raise ValueError(f"holes_m[{i}] lies outside the field")
        if self.holes_m and Polygon(outer.exterior).difference(shapely.union_all(self.keep_out())).area <= 0.0:
            raise ValueError("holes_m cover the whole field")
        return self

    def outer_polygon(self) -> Polygon:
        """The field's outer boundary (without the holes)."""
        if self.polygon_m is not None:
            return Polygon(self.polygon_m)
        assert self.x_range_m is not None and self.y_range_m is not None
        return rectangle(self.x_range_m[0], self.x_range_m[1], self.y_range_m[0], self.y_range_m[1])

    def keep_out(self) -> list[Polygon]:
        """The keep-out zones, as polygons."""
        return [shapely.normalize(Polygon(h)) for h in self.holes_m]

    def field_polygon(self) -> Polygon:
        return self.outer_polygon()

    def needs_cells(self) -> bool:
        """True when the field is concave or has holes: the route is a cell decomposition."""
        if self.holes_m:
            return True
        poly = self.outer_polygon()
        return poly.convex_hull.area - poly.area > 1e-9 * max(1.0, poly.area)


class GeoSpec(StrictModel):
    """``[geo]``: where the local ENU frame of an imported field lies on the Earth (``sprayavoid fields import``).

    x is east, y north, in metres, from the origin at ground level; map results back with
    :func:`sprayavoid.mission.gis.to_lonlat`.
    """

    source_file: str = Field("", max_length=1000, description="the GIS file the field was imported from")
    source_crs: str = Field(min_length=1, max_length=2000, description="CRS of the file's coordinates (e.g. EPSG:4326)")
    origin_lon_deg: float = Field(ge=-180.0, le=180.0, allow_inf_nan=False, description="ENU origin longitude (WGS84), deg")
    origin_lat_deg: float = Field(ge=-90.0, le=90.0, allow_inf_nan=False, description="ENU origin latitude (WGS84), deg")


class MissionSpec(StrictModel):
    """``[mission]``: explicit waypoints or a boustrophedon route, and how it is flown."""

    waypoints_m: list[Point3] | None = Field(
        None, description="[[x, y, z], ...] world ENU, m; [0] takeoff point, [1] directly above it"
    )
    boustrophedon: BoustrophedonSpec | None = None
    speed_mps: float = Field(gt=0.0, le=30.0, description="v_D, mission speed along the legs, m/s")
    takeoff_hold_s: float = Field(5.0, ge=0.0, le=600.0, description="hold after the takeoff climb, s")
    swath_width_m: float | None = Field(
        None, gt=0.0, le=100.0, description="L_SP of an explicit-waypoint mission, m (default 3 m)"
    )
    patch: Literal["off", "end"] = Field(
        "off", description="re-spray the missed pieces after the last line (\"end\") or not (\"off\"); docs/patch.md"
    )
    patch_min_area_m2: float = Field(
        0.5, ge=0.0, le=1e6, description="uncovered pieces smaller than this are not patched, m²"
    )

    @field_validator("waypoints_m")
    @classmethod
    def _waypoints(cls, v: list[tuple[float, float, float]] | None) -> list[tuple[float, float, float]] | None:
        if v is None:
            return v
        if len(v) < 2:
            raise ValueError(f"at least 2 waypoints are needed (the takeoff point and the point above it), got {len(v)}")
        for i, (_, _, z) in enumerate(v):
            if not 0.0 <= z <= 1000.0:
                raise ValueError(f"waypoint [{i}] has z = {z:g} m; allowed range 0 … 1000 m")
        (x0, y0, z0), (x1, y1, z1) = v[0], v[1]
        if math.hypot(x1 - x0, y1 - y0) > TAKEOFF_XY_TOLERANCE_M:
            raise ValueError(
                f"waypoint [1] ({x1:g}, {y1:g}) must be directly above the takeoff point [0] ({x0:g}, {y0:g}): "
                "the takeoff climb is vertical"
            )
        if not z1 > z0:
            raise ValueError(f"waypoint [1] must be above the takeoff point [0] (z {z1:g} m <= {z0:g} m)")
        for i in range(1, len(v) - 1):
            (xa, ya, _), (xb, yb, _) = v[i], v[i + 1]
            if math.hypot(xb - xa, yb - ya) < MIN_LEG_HORIZONTAL_M:
                raise ValueError(
                    f"waypoints [{i}] and [{i + 1}] are at the same horizontal position; legs after the takeoff "
                    f"must move at least {MIN_LEG_HORIZONTAL_M * 1000:g} mm horizontally"
                )
        return v

    @model_validator(mode="after")
    def _one_route(self) -> MissionSpec:
        if (self.waypoints_m is None) == (self.boustrophedon is None):
            raise ValueError("give either waypoints_m or a [mission.boustrophedon] table (exactly one)")
        if self.boustrophedon is not None and self.swath_width_m is not None:
            raise ValueError("swath_width_m is boustrophedon.path_gap_m for a boustrophedon mission; remove it")
        return self


class SimOptions(StrictModel):
    """``[sim]``: simulation options (all off / paper values by default)."""

    physics_rate_hz: int = Field(1000, ge=100, le=20000, description="physics and low-level control rate, Hz")
    wind_mps: Point3 = Field((0.0, 0.0, 0.0), description="steady wind velocity in the world frame, m/s")
    drag: StrictBool = Field(False, description="apply the vehicle file's [drag] coefficients")
    tank_drain: StrictBool = Field(False, description="drain the tank while spraying (mass, CoM and inertia change)")
    application_rate_l_per_ha: float = Field(
        20.0, gt=0.0, le=10000.0, description="spray dose; flow = rate × swath × ground speed (like a real sprayer), L/ha"
    )
    flow_lps: float | None = Field(None, gt=0.0, le=100.0, description="constant flow instead of the dose, L/s")
    liquid_density_kg_per_l: float = Field(1.0, gt=0.0, le=5.0, description="density of the liquid, kg/L")

    @field_validator("wind_mps")
    @classmethod
    def _wind(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if math.hypot(*v) > 50.0:
            raise ValueError(f"wind speed {math.hypot(*v):.1f} m/s is outside the allowed range 0 … 50 m/s")
        return v

    @model_validator(mode="after")
    def _one_flow(self) -> SimOptions:
        if self.flow_lps is not None and "application_rate_l_per_ha" in self.model_fields_set:
            raise ValueError("set either application_rate_l_per_ha or flow_lps, not both")
        return self

    def flow_lps_at(self, ground_speed_mps: float, swath_width_m: float) -> float:
        """Spray flow while spraying at ``ground_speed_mps``, L/s (used when ``tank_drain``)."""
        if self.flow_lps is not None:
            return self.flow_lps
        return self.application_rate_l_per_ha * swath_width_m * ground_speed_mps / 10_000.0


class SprayerSpec(StrictModel):
    """``[sprayer]``: when the pump runs (:mod:`sprayavoid.sim.sprayer`).

    ``rule = "speed"`` is a real sprayer controller (ArduPilot's ``AC_Sprayer``): on a spray leg the
    pump runs only while the ground speed is at least ``min_speed_mps``, switching on after
    ``on_delay_s`` above it and off after ``off_delay_s`` below it. ``rule = "legs"`` is the
    paper's assumption: the pump runs along the spray legs and their alignments, at any speed.
    """

    rule: Literal["speed", "legs"] = Field("speed", description="\"speed\" (a real sprayer) or \"legs\" (the paper)")
    min_speed_mps: float = Field(1.0, ge=0.0, le=30.0, description="pump off below this ground speed, m/s (SPRAY_SPEED_MIN)")
    on_delay_s: float = Field(0.1, ge=0.0, le=60.0, description="above the minimum speed this long before the pump starts, s")
    off_delay_s: float = Field(1.0, ge=0.0, le=60.0, description="below the minimum speed this long before the pump stops, s")


class ScenarioFile(StrictModel):
    """A scenario file (top level)."""

    name: str = Field("", max_length=200, description="scenario name (default: the file name)")
    description: str = Field("", max_length=10_000)
    vehicle: str | None = Field(None, min_length=1, description="vehicle file, relative to this file (default: shipped)")
    profile: str | None = Field(None, min_length=1, description="avoidance profile file, relative to this file")
    liquid_level: float = Field(ge=0.0, le=1.0, allow_inf_nan=False, description="P_LQ, tank level 0 … 1")
    mission: MissionSpec
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    field: FieldSpec | None = None
    geo: GeoSpec | None = None
    avoidance: AvoidanceOptions = AvoidanceOptions()
    sensor_noise: SensorNoise = SensorNoise()
    sprayer: SprayerSpec = SprayerSpec()
    seed: int = Field(0, ge=0, le=2**63 - 1, description="seed of all randomness (sensor noise, faults)")
    time_limit_s: float | None = Field(None, gt=0.0, le=1e6, description="simulated-time limit, s")
    sim: SimOptions = SimOptions()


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


# --- overrides ----------------------------------------------------------------------------
_KEY_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def _parse_value(text: str) -> Any:
    """A ``--set`` value as a TOML literal; bare words that are not TOML become strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def _parse_key(key: str, item: str, file: str | Path | None = None) -> list[str | int]:
    parts: list[str | int] = []
    for chunk in key.split("."):
        if chunk.isdigit():
            parts.append(int(chunk))
            continue
        m = _KEY_PART.match(chunk)
        if not m:
            raise ConfigError(
                f'--set {item!r}: invalid key {key!r} (expected dotted.key=value, e.g. avoidance.recovery="position")',
                file=file,
            )
        parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return parts


def apply_overrides(
    raw: dict[str, Any], overrides: list[str] | tuple[str, ...], file: str | Path | None = None
) -> dict[str, Any]:
    """Return a copy of the raw scenario table with ``dotted.key=value`` overrides applied.

    Values are TOML literals (``0.5``, ``true``, ``"position"``, ``[1.0, 0.0, 0.0]``); a bare word
    that is not valid TOML is taken as a string. List items are addressed as ``obstacles[0].x``
    or ``obstacles.0.x``. Missing tables are created; unknown keys are left for validation to
    reject, so an override can never add a field the file could not have. Malformed items raise
    :class:`ConfigError` naming ``file`` (the scenario being overridden), if given.
    """
    out = copy.deepcopy(raw)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected dotted.key=value", file=file)
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"--set {item!r}: empty key", file=file)
        path = _parse_key(key, item, file)
        value = _parse_value(text)
        node: Any = out
        for i, part in enumerate(path):
            last = i == len(path) - 1
            parent = ".".join(str(p) for p in path[:i]) or "the top level"
            if isinstance(part, int):
                if not isinstance(node, list):
                    raise ConfigError(f"--set {item!r}: {parent} is not a list", file=file, field=key)
                if not 0 <= part < len(node):
                    raise ConfigError(
                        f"--set {item!r}: index {part} out of range (the list has {len(node)} items)", file=file, field=key
                    )
            elif not isinstance(node, dict):
                raise ConfigError(f"--set {item!r}: {parent} is a value, not a table", file=file, field=key)
            if last:
                node[part] = value
            else:
                nxt = node[part] if (isinstance(part, int) or part in node) else None
                if nxt is None:
                    nxt = {}
                    node[part] = nxt
                node = nxt
    return out


# --- the resolved scenario ----------------------------------------------------------------
def _missing(path: Path) -> str:
    """Why ``path`` is not a file we can read: "not found", "is a folder" or "is not a regular file"."""
    if path.is_dir():
        return "is a folder, not a file"
    return "is not a regular file" if path.exists() else "not found"


def _resolve_path(value: str, base_dir: Path) -> Path:
    p = Path(value).expanduser()
    return p if p.is_absolute() else (base_dir / p)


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
        """``(footprint, height m)`` per obstacle, for :mod:`sprayavoid.metrics.safety`."""
        return [(obstacle_footprint(o), o.height_m) for o in self.spec.obstacles]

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
        # a patch route after the lines may take as long as the lines again (docs/patch.md)
        time_limit = _default_time_limit(mission) * (2.0 if spec.mission.patch == "end" else 1.0)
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


# --- shipped scenarios --------------------------------------------------------------------
def shipped_scenarios_dir() -> Path:
    """Folder of the scenarios that ship with the package (``scenarios/`` at the repository top)."""
    return Path(str(resources.files("sprayavoid") / "data" / "scenarios"))


def list_shipped_scenarios() -> list[str]:
    """Names of the shipped scenarios, e.g. ``"demo"``, ``"paper/segment1"``."""
    root = shipped_scenarios_dir()
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*.toml"))


def shipped_scenario_path(name: str) -> Path:
    """Path of a shipped scenario by name (``"demo"``, ``"paper/segment3_gap2"``; ``.toml`` optional)."""
    root = shipped_scenarios_dir()
    p = root / (name if name.endswith(".toml") else f"{name}.toml")
    if not p.is_file():
        raise ConfigError(f"no shipped scenario {name!r}; available: {', '.join(list_shipped_scenarios())}")
    return p
