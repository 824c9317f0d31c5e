"""Randomized fields: boustrophedon spray missions over a rectangle with random obstacles.

The generator is pure: :func:`generate_field` takes a seeded ``numpy.random.Generator`` and
:class:`FieldOptions` and returns a raw scenario table (the same schema as
``scenarios/paper/segment3_gap3.toml``); :func:`field_toml` turns it into TOML text with a header
comment naming the generator version, the seed and the index. File *i* of seed *S* draws from
its own stream (:func:`field_rng`), so it is the same byte for byte whatever ``--count`` is.
:func:`write_fields` is the only function here that touches the disk.

Layout (world ENU, m): the field is ``[0, size_x_m] × [0, size_y_m]``; the route starts at the
``start_corner`` (takeoff there, climb straight up) and runs lines along x, ``path_gap_m`` apart.
Obstacles stand anywhere in the field and in a ``margin_m`` band around it. A fraction
``route_fraction`` of the placements is drawn within :data:`ROUTE_OFFSET_M` of the route's turn
points (the line ends) or of a point on a connecting leg between two lines — the places a
uniform draw rarely hits and where the avoidance has the least room. Kinds:

- ``pole``: cylinder, diameter :data:`POLE_DIAMETER_M`;
- ``tree``: cylinder, diameter :data:`TREE_DIAMETER_M`;
- ``box``: box, sides :data:`BOX_SIDE_M`, yaw uniform in [−90°, 90°).

Spacing is the gap between footprints (surface to surface), not between centres. Without
``clusters`` every pair is at least ``min_spacing_m`` apart; with ``clusters`` the obstacles come
in groups of :data:`CLUSTER_SIZE` whose members are :data:`CLUSTER_GAP_M` from their nearest
group member, and groups are at least ``min_spacing_m`` apart. No footprint comes within
``takeoff_clear_m`` of the takeoff point (the scenario validation needs more than the arm length).

>>> opts = FieldOptions(obstacles=(3, 3))
>>> raw = generate_field(field_rng(7, 0), opts)
>>> len(raw["obstacles"]), raw["mission"]["boustrophedon"]["x_range_m"]
(3, [0.0, 40.0])
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, StrictBool, field_validator, model_validator
from shapely.geometry import Point

from ..config import StrictModel, validate
from ..io.files import write_bytes_atomic
from ..io.toml_text import toml_value
from ..world.specs import BoxSpec, CylinderSpec
from .boustrophedon import boustrophedon_waypoints, rectangle
from .scenario import obstacle_footprint, scenario_from_dict

#: Version of the generator; part of every file's header. Bump it when the same seed would
#: give other fields.
GENERATOR_VERSION = 1
#: Obstacle kinds.
KINDS = ("pole", "tree", "box")
Kind = Literal["pole", "tree", "box"]
#: Pole diameters, m.
POLE_DIAMETER_M = (0.1, 0.5)
#: Tree (trunk and crown as one cylinder) diameters, m.
TREE_DIAMETER_M = (1.0, 3.0)
#: Box side lengths, m.
BOX_SIDE_M = (0.5, 2.0)
#: Obstacles per cluster.
CLUSTER_SIZE = (2, 4)
#: Gap between a cluster member and its nearest member, m.
CLUSTER_GAP_M = (2.0, 4.0)
#: Radius around a turn point or connecting-leg point a route placement is drawn in, m.
ROUTE_OFFSET_M = 1.5
#: Placement attempts per obstacle before the layout is started again.
ATTEMPTS_PER_OBSTACLE = 200
#: Layout restarts before giving up (the options leave too little room).
MAX_RESTARTS = 50
#: File name pattern of :func:`write_fields`.
FILE_PATTERN = "field_{index:05d}.toml"

Range = tuple[float, float]


class FieldOptions(StrictModel):
    """What a generated field looks like (the options of ``sprayavoid fields generate``)."""

    size_x_m: float = Field(40.0, ge=4.0, le=2000.0, description="field extent along x (along the lines), m")
    size_y_m: float = Field(40.0, ge=4.0, le=2000.0, description="field extent along y (across the lines), m")
    path_gap_m: float = Field(3.0, gt=0.0, le=100.0, description="L_SP, line spacing, m")
    speed_mps: float = Field(3.5, gt=0.0, le=30.0, description="v_D, mission speed, m/s")
    altitude_m: float = Field(3.0, gt=0.0, le=500.0, description="flight altitude, m")
    liquid_level: float = Field(0.1, ge=0.0, le=1.0, description="P_LQ, tank level 0 … 1")
    start_corner: Literal["sw", "se", "nw", "ne"] = Field("sw", description="takeoff corner of the field")
    kinds: tuple[Kind, ...] = Field(KINDS, description="obstacle kinds drawn from (uniformly)")
    obstacles: tuple[int, int] = Field((5, 8), description="obstacle count per field [min, max]")
    min_spacing_m: float = Field(6.0, ge=0.0, le=1000.0, description="gap between footprints (between clusters), m")
    clusters: StrictBool = Field(False, description="dense clusters of 2–4 obstacles 2–4 m apart")
    heights_m: Range = Field((1.0, 8.0), description="obstacle heights [min, max], m")
    margin_m: float = Field(3.0, ge=0.0, le=100.0, description="band outside the field obstacles may stand in, m")
    route_fraction: float = Field(0.3, ge=0.0, le=1.0, description="share of placements near turn points and connecting legs")
    takeoff_clear_m: float = Field(4.0, ge=1.0, le=100.0, description="no footprint closer to the takeoff point, m")
    safe_distance_multiplier: float = Field(2.0, gt=0.0, le=20.0, description="x in d_s = x l_DA")
    time_limit_s: float | None = Field(None, gt=0.0, le=1e6, description="simulated-time limit (default: the scenario's)")

    @field_validator("kinds")
    @classmethod
    def _kinds(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        if not v:
            raise ValueError(f"give at least one kind of {', '.join(KINDS)}")
        if len(set(v)) != len(v):
            raise ValueError(f"each kind at most once, got {', '.join(v)}")
        return v

    @field_validator("obstacles")
    @classmethod
    def _count(cls, v: tuple[int, int]) -> tuple[int, int]:
        lo, hi = v
        if not 0 <= lo <= hi <= 200:
            raise ValueError(f"must be min-max with 0 <= min <= max <= 200, got {lo}-{hi}")
        return v

    @field_validator("heights_m")
    @classmethod
    def _heights(cls, v: Range) -> Range:
        lo, hi = v
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.1 <= lo <= hi <= 1000.0):
            raise ValueError(f"must be min-max with 0.1 <= min <= max <= 1000 m, got {lo:g}-{hi:g}")
        return v

    @model_validator(mode="after")
    def _room(self) -> FieldOptions:
        if self.path_gap_m > min(self.size_x_m, self.size_y_m):
            raise ValueError(
                f"path_gap_m {self.path_gap_m:g} m is larger than the field ({self.size_x_m:g} × {self.size_y_m:g} m)"
            )
        return self

    def area_m(self) -> tuple[float, float, float, float]:
        """Where obstacle centres may be: (x_min, x_max, y_min, y_max) of the field grown by the margin, m."""
        return (-self.margin_m, self.size_x_m + self.margin_m, -self.margin_m, self.size_y_m + self.margin_m)


def field_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of field ``index`` of ``seed`` (independent of how many fields are made)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index), GENERATOR_VERSION]))


def route_waypoints(options: FieldOptions) -> np.ndarray:
    """The boustrophedon waypoints (N, 3) the generated scenario will fly, m."""
    poly = rectangle(0.0, options.size_x_m, 0.0, options.size_y_m)
    return boustrophedon_waypoints(poly, options.path_gap_m, altitude_m=options.altitude_m, start_corner=options.start_corner)


def turn_points(waypoints: np.ndarray) -> np.ndarray:
    """The line ends of a boustrophedon route (every waypoint after the climb), (N − 2, 2), m."""
    return np.asarray(waypoints)[2:, :2]


def connecting_legs(waypoints: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(start, end) xy of each leg joining two lines (wp[2] → wp[3], wp[4] → wp[5], …), m."""
    wp = np.asarray(waypoints)[:, :2]
    return [(wp[i], wp[i + 1]) for i in range(2, len(wp) - 1, 2)]


# --- drawing -------------------------------------------------------------------------------
def _r(x: float, digits: int = 2) -> float:
    return float(round(float(x), digits))


def _draw_shape(rng: np.random.Generator, kind: str, center: tuple[float, float], heights: Range) -> dict[str, Any]:
    h = _r(rng.uniform(*heights), 1)
    c = [_r(center[0]), _r(center[1])]
    if kind == "box":
        length, width = (_r(rng.uniform(*BOX_SIDE_M)) for _ in range(2))
        yaw = _r(rng.uniform(-90.0, 90.0), 1)
        return {"type": "box", "center_m": c, "length_m": length, "width_m": width, "height_m": h, "yaw_deg": yaw}
    lo, hi = POLE_DIAMETER_M if kind == "pole" else TREE_DIAMETER_M
    return {"type": "cylinder", "center_m": c, "diameter_m": _r(rng.uniform(lo, hi)), "height_m": h}


def _footprint(ob: dict[str, Any]):
    spec = BoxSpec(**ob) if ob["type"] == "box" else CylinderSpec(**ob)
    return obstacle_footprint(spec)


def _outer_radius(ob: dict[str, Any]) -> float:
    if ob["type"] == "box":
        return 0.5 * math.hypot(ob["length_m"], ob["width_m"])
    return 0.5 * ob["diameter_m"]


def _uniform_point(rng: np.random.Generator, area: tuple[float, float, float, float]) -> tuple[float, float]:
    x0, x1, y0, y1 = area
    return float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))


def _route_point(rng: np.random.Generator, turns: np.ndarray, legs: list[tuple[np.ndarray, np.ndarray]]) -> tuple[float, float]:
    """A point within ROUTE_OFFSET_M of a turn point (half the draws) or of a connecting-leg point."""
    if not legs or rng.random() < 0.5:
        base = turns[int(rng.integers(len(turns)))]
    else:
        a, b = legs[int(rng.integers(len(legs)))]
        base = a + rng.random() * (b - a)
    r = ROUTE_OFFSET_M * math.sqrt(rng.random())
    phi = rng.uniform(0.0, 2.0 * math.pi)
    return float(base[0] + r * math.cos(phi)), float(base[1] + r * math.sin(phi))


def _group_sizes(rng: np.random.Generator, n: int, clusters: bool) -> list[int]:
    if not clusters:
        return [1] * n
    lo, hi = CLUSTER_SIZE
    sizes: list[int] = []
    left = n
    while left > 0:
        s = left if left <= hi else int(rng.integers(lo, min(hi, left - lo) + 1))
        sizes.append(s)
        left -= s
    return sizes


def _layout(rng: np.random.Generator, options: FieldOptions, n: int) -> list[dict[str, Any]] | None:
    """One attempt at placing ``n`` obstacles; None if some obstacle found no room."""
    wp = route_waypoints(options)
    turns, legs = turn_points(wp), connecting_legs(wp)
    takeoff = Point(float(wp[0, 0]), float(wp[0, 1]))
    area = options.area_m()
    x0, x1, y0, y1 = area
    placed: list[tuple[dict[str, Any], Any, int, str]] = []  # (obstacle, footprint, group, kind)
    for g, size in enumerate(_group_sizes(rng, n, options.clusters)):
        members: list[tuple[dict[str, Any], Any]] = []
        for _ in range(size):
            for _attempt in range(ATTEMPTS_PER_OBSTACLE):
                kind = options.kinds[int(rng.integers(len(options.kinds)))]
                if not members:
                    near_route = rng.random() < options.route_fraction
                    center = _route_point(rng, turns, legs) if near_route else _uniform_point(rng, area)
                    ob = _draw_shape(rng, kind, center, options.heights_m)
                else:
                    anchor = members[int(rng.integers(len(members)))][0]
                    ob = _draw_shape(rng, kind, (0.0, 0.0), options.heights_m)
                    dist = _outer_radius(anchor) + _outer_radius(ob) + rng.uniform(*CLUSTER_GAP_M)
                    phi = rng.uniform(0.0, 2.0 * math.pi)
                    ax, ay = anchor["center_m"]
                    ob["center_m"] = [_r(ax + dist * math.cos(phi)), _r(ay + dist * math.sin(phi))]
                cx, cy = ob["center_m"]
                if not (x0 <= cx <= x1 and y0 <= cy <= y1):
                    continue
                fp = _footprint(ob)
                if fp.distance(takeoff) <= options.takeoff_clear_m:
                    continue
                if any(fq.distance(fp) < options.min_spacing_m for _, fq, gq, _ in placed if gq != g):
                    continue
                if members:
                    gaps = [fq.distance(fp) for _, fq in members]
                    if min(gaps) < CLUSTER_GAP_M[0] or min(gaps) > CLUSTER_GAP_M[1]:
                        continue
                members.append((ob, fp))
                placed.append((ob, fp, g, kind))
                break
            else:
                return None
    out = []
    for i, (ob, _, g, kind) in enumerate(placed):
        label = f"cluster {g + 1}: " if options.clusters else ""
        out.append({"type": ob["type"], "name": f"{label}{kind} {i + 1}", **{k: v for k, v in ob.items() if k != "type"}})
    return out


def generate_obstacles(rng: np.random.Generator, options: FieldOptions) -> list[dict[str, Any]]:
    """Draw the obstacle count and place that many obstacles (raw ``[[obstacles]]`` tables).

    Raises ``ValueError`` when the options leave no room (too many obstacles for the spacing).
    """
    lo, hi = options.obstacles
    n = int(rng.integers(lo, hi + 1))
    for _ in range(MAX_RESTARTS):
        obs = _layout(rng, options, n)
        if obs is not None:
            return obs
    x0, x1, y0, y1 = options.area_m()
    raise ValueError(
        f"could not place {n} obstacles {options.min_spacing_m:g} m apart in {x1 - x0:g} × {y1 - y0:g} m "
        f"(field and margin) in {MAX_RESTARTS} tries; lower --obstacles or --min-spacing-m, or enlarge --size-m"
    )


def generate_field(rng: np.random.Generator, options: FieldOptions, name: str = "field") -> dict[str, Any]:
    """A raw scenario table: the boustrophedon mission of ``options`` with random obstacles."""
    o = options
    raw: dict[str, Any] = {
        "name": name,
        "description": (
            f"random {'cluster' if o.clusters else 'sparse'} field {o.size_x_m:g} x {o.size_y_m:g} m, "
            f"{o.path_gap_m:g} m gap at {o.speed_mps:g} m/s"
        ),
        "liquid_level": o.liquid_level,
    }
    if o.time_limit_s is not None:
        raw["time_limit_s"] = o.time_limit_s
    raw["mission"] = {
        "speed_mps": o.speed_mps,
        "takeoff_hold_s": 5.0,
        "boustrophedon": {
            "x_range_m": [0.0, o.size_x_m],
            "y_range_m": [0.0, o.size_y_m],
            "path_gap_m": o.path_gap_m,
            "altitude_m": o.altitude_m,
            "start_corner": o.start_corner,
            "direction_deg": 0.0,
        },
    }
    raw["obstacles"] = generate_obstacles(rng, o)
    raw["avoidance"] = {"safe_distance_multiplier": o.safe_distance_multiplier}
    return raw


# --- TOML ----------------------------------------------------------------------------------
def _table_lines(table: dict[str, Any]) -> list[str]:
    return [f"{k} = {toml_value(v)}" for k, v in table.items() if not isinstance(v, dict) and not _is_table_list(v)]


def _is_table_list(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def to_toml(raw: dict[str, Any], header: tuple[str, ...] | list[str] = ()) -> str:
    """A raw scenario table (values, tables, lists of tables, two levels deep) as TOML text."""
    lines = [f"# {h}" if h else "#" for h in header]
    lines += _table_lines(raw)

    def emit(prefix: str, table: dict[str, Any]) -> None:
        lines.extend(["", f"[{prefix}]", *_table_lines(table)])
        for k, v in table.items():
            if isinstance(v, dict):
                emit(f"{prefix}.{k}", v)

    for key, value in raw.items():
        if isinstance(value, dict):
            emit(key, value)
        elif _is_table_list(value):
            for item in value:
                lines.extend(["", f"[[{key}]]", *_table_lines(item)])
    return "\n".join(lines) + "\n"


def field_name(seed: int, index: int) -> str:
    return f"field-s{seed}-{index:05d}"


def field_toml(seed: int, index: int, options: FieldOptions) -> str:
    """The text of field ``index`` of ``seed``: header comment, then the scenario."""
    raw = generate_field(field_rng(seed, index), options, name=field_name(seed, index))
    opts = json.dumps(options.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    header = [
        f"Generated by sprayavoid fields generate (generator version {GENERATOR_VERSION}), seed {seed}, index {index}.",
        "Regenerate rather than edit: the same seed, index and options give this file byte for byte.",
        f"options: {opts}",
    ]
    return to_toml(raw, header)


# --- files ---------------------------------------------------------------------------------
def write_fields(
    out_dir: str | Path,
    count: int,
    seed: int,
    options: FieldOptions,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Write ``count`` fields as ``out_dir/field_00000.toml`` … atomically; every file is checked to
    load as a scenario before it is written. Returns the paths."""
    out = Path(out_dir)
    paths = []
    for i in range(count):
        text = field_toml(seed, i, options)
        p = out / FILE_PATTERN.format(index=i)
        scenario_from_dict(tomllib.loads(text), base_dir=out, file=p)  # a generator bug must not write a bad file
        write_bytes_atomic(p, text)
        paths.append(p)
        if progress is not None:
            progress(i + 1, count)
    return paths


def options_from(values: dict[str, Any]) -> FieldOptions:
    """Validate options (``ConfigError`` naming the field on a bad value)."""
    return validate(FieldOptions, values)
