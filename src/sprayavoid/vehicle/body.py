"""Collision and clearance tests of the vehicle body against the obstacles, compiled.

Two models of the vehicle:

- **Arms only** (:func:`arm_points`, :func:`first_contact`): docs/method.md §9 starts from a collision when an
  arm tip (l_DA from the centre, in the rotor plane) enters an obstacle; a thin pole can pass
  between the tips and through the hub, so the whole arm, from the centre to the tip, is tested
  (as :mod:`sprayavoid.metrics.safety` does exactly). The arms are sampled every
  ``ARM_SAMPLE_M`` — thinner than any obstacle worth simulating.
- **Whole body** (:class:`BodyModel`, :func:`body_model`, :func:`body_contact`, issue 15): the
  arms, the four rotor discs (radius ``body.rotor_radius_m`` in the rotor plane at the arm tips),
  the tank box (``tank`` size, centre ``tank.offset_m`` below the centre) and the optional
  landing-gear and spray-boom boxes of the vehicle file (docs/vehicles.md), in 3-D. Each part is
  a set of *primitives* (one arm, one rotor disc, one box) and each primitive a set of body-frame
  sample points no more than ``BODY_SAMPLE_M`` apart: along a segment, over a disc (rings), over
  a box's six faces. A part touches an obstacle when one of its points lies in the obstacle's
  prism footprint × [0, height] (boundary included): the top counts, a part above it does not
  touch. A solid box is represented by its surface — a prism standing on the ground cannot be
  inside a box above the ground without crossing its surface — so penetrations shallower than
  the sample spacing can be missed, and body clearances are exact to within the spacing.

Every test skips first what cannot matter: rows whose centre is farther than the body's reach
from every obstacle, then primitives whose bounding sphere is clear of the obstacle, and (for
clearance) samples whose cheap bounding-circle bound already exceeds the best distance found.

Packed obstacles are the layout of :mod:`sprayavoid.world.kernels` (``obs``, ``edges``);
:func:`pack_footprints` builds it from ``(footprint polygon, height)`` pairs.

The compiled tests are in :mod:`~sprayavoid.vehicle.body_kernels`; this module builds the body
models, wraps the first-contact kernel (:func:`body_contact`) and re-exports the kernels.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .body_kernels import (  # noqa: F401 (re-exported: the compiled tests)
    _contains,
    _lower_bound,
    _rot_euler,
    _rot_quat,
    _to_world,
    _touching_parts,
    arm_tip_points,
    body_clearance_kernel,
    body_contact_kernel,
    first_body_contact,
    first_contact,
)

if TYPE_CHECKING:
    from ..vehicle.params import Vehicle

#: spacing of the test points along each arm, m
ARM_SAMPLE_M = 0.01
#: largest spacing of the body sample points (segments, disc rings, box faces), m
BODY_SAMPLE_M = 0.01
#: body parts by part code (the order is the priority when several parts touch at once)
PART_NAMES = ("arm", "rotor", "tank", "gear", "boom")
PART_ARM, PART_ROTOR, PART_TANK, PART_GEAR, PART_BOOM = range(5)
#: columns of :attr:`BodyModel.prims`
PRIM_COLS = 7


def arm_points(tips: np.ndarray, spacing_m: float = ARM_SAMPLE_M) -> np.ndarray:
    """Body-frame (x, y) test points along each arm from the centre (included once) to the tip."""
    n = max(1, int(np.ceil(np.hypot(*tips[0]) / spacing_m)))
    f = np.arange(1, n + 1) / n
    pts = [np.zeros((1, 2))] + [np.outer(f, tip) for tip in tips]
    return np.ascontiguousarray(np.vstack(pts))


# --- whole-body model --------------------------------------------------------------------
@dataclass(frozen=True)
class BodyModel:
    """Body-frame sample points of the vehicle's solid parts, grouped into primitives.

    Attributes
    ----------
    points: (P, 3) body-frame (FLU) sample points, m; each primitive's points are contiguous
    prims: (Q, 7) one row per primitive (an arm, a rotor disc, a box), in part order: bounding
        sphere centre x, y, z (body frame, m) and radius (m), first row in ``points``, point
        count, part code (index into :data:`PART_NAMES`)
    reach_m: largest distance of a sample point from the drone centre, m
    """

    points: np.ndarray
    prims: np.ndarray
    reach_m: float

    @property
    def parts(self) -> tuple[str, ...]:
        """Names of the parts present, in part order."""
        codes = sorted({int(c) for c in self.prims[:, 6]})
        return tuple(PART_NAMES[c] for c in codes)

    def part_points(self, part: str) -> np.ndarray:
        """(n, 3) body-frame sample points of one part (empty if absent), m."""
        code = PART_NAMES.index(part)
        rows = [self.points[int(q[4]) : int(q[4]) + int(q[5])] for q in self.prims if int(q[6]) == code]
        return np.vstack(rows) if rows else np.zeros((0, 3))


def segment_points(a: Sequence[float], b: Sequence[float], spacing_m: float = BODY_SAMPLE_M) -> np.ndarray:
    """(n, 3) points from ``a`` to ``b`` (both included), at most ``spacing_m`` apart, m."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m))
    return a + np.outer(np.arange(n + 1) / n, b - a)


def disc_points(center: Sequence[float], radius_m: float, spacing_m: float = BODY_SAMPLE_M) -> np.ndarray:
    """(n, 3) points filling a horizontal (body x–y) disc: its centre and rings at most
    ``spacing_m`` apart, each ring sampled at most ``spacing_m`` apart along its arc, m."""
    c = np.asarray(center, dtype=float)
    rings = [c[None, :]]
    m = max(1, math.ceil(radius_m / spacing_m))
    for i in range(1, m + 1):
        r = radius_m * i / m
        k = max(3, math.ceil(2.0 * math.pi * r / spacing_m))
        a = 2.0 * math.pi * np.arange(k) / k
        rings.append(c + np.column_stack((r * np.cos(a), r * np.sin(a), np.zeros(k))))
    return np.vstack(rings)


def box_points(center: Sequence[float], size: Sequence[float], spacing_m: float = BODY_SAMPLE_M) -> np.ndarray:
    """(n, 3) points covering the six faces of a body-axis-aligned box, at most ``spacing_m``
    apart along each axis (corners and edges included), m."""
    c = np.asarray(center, dtype=float)
    half = np.asarray(size, dtype=float) / 2.0
    grids = [np.linspace(-h, h, max(2, math.ceil(2.0 * h / spacing_m) + 1)) for h in half]
    faces = []
    for d in range(3):
        u, v = [g for e, g in enumerate(grids) if e != d]
        uu, vv = np.meshgrid(u, v, indexing="ij")
        for sign in (-1.0, 1.0):
            f = np.empty((uu.size, 3))
            f[:, d] = sign * half[d]
            f[:, [e for e in range(3) if e != d]] = np.column_stack((uu.ravel(), vv.ravel()))
            faces.append(f)
    return c + np.unique(np.vstack(faces), axis=0)


Box = tuple[Sequence[float], Sequence[float]]


def build_body(
    arm_length_m: float,
    arm_angle_rad: float = math.pi / 4,
    *,
    rotor_radius_m: float | None = None,
    tank: Box | None = None,
    gear: Sequence[Box] = (),
    boom: Sequence[Box] = (),
    spacing_m: float = BODY_SAMPLE_M,
) -> BodyModel:
    """A body model from its geometry (body frame FLU, m).

    Parameters
    ----------
    arm_length_m, arm_angle_rad: l_DA and α: four arms from the centre to the rotors at
        (±l cos α, ±l sin α, 0) (:func:`sprayavoid.vehicle.rotors.rotor_positions`)
    rotor_radius_m: rotor disc radius in the rotor plane at each arm tip, m (None: no discs)
    tank: ``(centre, size)`` of the tank box, m (None: no tank)
    gear, boom: ``(centre, size)`` of each landing-gear and spray-boom box, m
    spacing_m: largest spacing of the sample points, m
    """
    from ..vehicle.rotors import rotor_positions

    if not (spacing_m > 0.0):
        raise ValueError(f"spacing_m must be > 0, got {spacing_m!r}")
    tips = np.column_stack((rotor_positions(arm_length_m, arm_angle_rad), np.zeros(4)))
    prims: list[tuple[int, np.ndarray, np.ndarray]] = []  # (part, sphere centre, points)
    for tip in tips:
        prims.append((PART_ARM, tip / 2.0, segment_points(np.zeros(3), tip, spacing_m)))
    if rotor_radius_m is not None:
        for tip in tips:
            prims.append((PART_ROTOR, tip, disc_points(tip, rotor_radius_m, spacing_m)))
    boxes = ([(PART_TANK, tank)] if tank is not None else []) + [(PART_GEAR, b) for b in gear] + [(PART_BOOM, b) for b in boom]
    for part, (centre, size) in boxes:
        prims.append((part, np.asarray(centre, dtype=float), box_points(centre, size, spacing_m)))
    table = np.empty((len(prims), PRIM_COLS))
    first = 0
    for q, (part, centre, pts) in enumerate(prims):
        r = float(np.max(np.linalg.norm(pts - centre, axis=1)))
        table[q] = (*centre, r * (1.0 + 1e-9) + 1e-12, first, len(pts), part)
        first += len(pts)
    points = np.ascontiguousarray(np.vstack([p for _, _, p in prims]))
    reach = float(np.max(np.linalg.norm(points, axis=1)))
    points.setflags(write=False)
    table.setflags(write=False)
    return BodyModel(points, table, reach * (1.0 + 1e-9) + 1e-12)


def vehicle_body_boxes(vehicle: Vehicle) -> dict[str, object]:
    """The :func:`build_body` arguments of a vehicle file (arms, rotors, tank, gear, boom)."""
    t = vehicle.tank
    return {
        "arm_length_m": vehicle.frame.arm_length_m,
        "arm_angle_rad": vehicle.arm_angle_rad,
        "rotor_radius_m": vehicle.rotor_radius_m,
        "tank": ((0.0, 0.0, -t.offset_m), (t.length_m, t.width_m, t.height_m)),
        "gear": tuple((tuple(b.center_m), tuple(b.size_m)) for b in vehicle.body.gear),
        "boom": tuple((tuple(b.center_m), tuple(b.size_m)) for b in vehicle.body.boom),
    }


@functools.lru_cache(maxsize=16)
def _cached_body(arm_length_m, arm_angle_rad, rotor_radius_m, tank, gear, boom, spacing_m) -> BodyModel:
    return build_body(
        arm_length_m, arm_angle_rad, rotor_radius_m=rotor_radius_m, tank=tank, gear=gear, boom=boom, spacing_m=spacing_m
    )


def body_model(vehicle: Vehicle, spacing_m: float = BODY_SAMPLE_M) -> BodyModel:
    """The whole-body model of a vehicle file: arms, rotor discs, tank, landing gear, boom."""
    a = vehicle_body_boxes(vehicle)
    return _cached_body(
        a["arm_length_m"], a["arm_angle_rad"], a["rotor_radius_m"], a["tank"], a["gear"], a["boom"], spacing_m
    )


def arms_body(arm_length_m: float, arm_angle_rad: float = math.pi / 4, spacing_m: float = BODY_SAMPLE_M) -> BodyModel:
    """The arms alone as a body model (the arms-only vehicle of docs/method.md §9)."""
    return _cached_body(arm_length_m, arm_angle_rad, None, None, (), (), spacing_m)


@dataclass(frozen=True)
class Contact:
    """A body part touching an obstacle: the row (of the rows tested), the part's name, the
    obstacle's index in the packed arrays."""

    row: int
    part: str
    obstacle: int


def body_contact(rows: np.ndarray, body: BodyModel, obs: np.ndarray, edges: np.ndarray) -> Contact | None:
    """The first of the dense-log ``rows`` at which ``body`` touches an obstacle, or None
    (:func:`first_body_contact`)."""
    if len(rows) == 0 or obs.shape[0] == 0:
        return None
    i, p, k = first_body_contact(np.ascontiguousarray(rows), body.points, body.prims, body.reach_m, obs, edges)
    return None if i < 0 else Contact(int(i), PART_NAMES[p], int(k))
