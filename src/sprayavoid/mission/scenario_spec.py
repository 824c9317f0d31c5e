"""The scenario file's model (pydantic, strict): every table a scenario file may hold, with the
units, ranges and defaults of its fields (docs/scenarios.md is generated from them)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import shapely
from pydantic import Field, StrictBool, field_validator, model_validator
from shapely.geometry import Polygon

from ..avoidance.options import AvoidanceOptions
from ..config import StrictModel
from ..sensors.noise import SensorNoise
from ..world.specs import FieldSpec, ObstacleSpec
from .boustrophedon import rectangle
from .waypoints import MIN_LEG_HORIZONTAL_M, TAKEOFF_XY_TOLERANCE_M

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
    run_up: Literal["auto", "off"] = Field(
        "auto", description="\"auto\": lines flown past both ends, turns outside the field, so the pump is at speed "
        "where the swath begins (sprayer rule \"speed\"; in cells kept d_s from the keep-out zones); \"off\": "
        "turns at the line ends (the paper)"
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


