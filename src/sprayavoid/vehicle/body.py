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
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from ..world.kernels import distances_kernel, prism_distance, slab_gap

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


@njit(cache=True)
def arm_tip_points(rows, tips):
    """World positions (N·M, 3) of M body points (x, y in the rotor plane) for dense-log rows
    (t, x, y, z, vx, vy, vz, qw..qz, ...)."""
    n = rows.shape[0]
    out = np.empty((n * tips.shape[0], 3))
    for i in range(n):
        w, x, y, z = rows[i, 7], rows[i, 8], rows[i, 9], rows[i, 10]
        b1x, b1y, b1z = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)
        b2x, b2y, b2z = 2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)
        for j in range(tips.shape[0]):
            k = i * tips.shape[0] + j
            out[k, 0] = rows[i, 1] + tips[j, 0] * b1x + tips[j, 1] * b2x
            out[k, 1] = rows[i, 2] + tips[j, 0] * b1y + tips[j, 1] * b2y
            out[k, 2] = rows[i, 3] + tips[j, 0] * b1z + tips[j, 1] * b2z
    return out


@njit(cache=True)
def first_contact(rows, tips, obs, edges):
    """Index of the first row whose body points ``tips`` (e.g. :func:`arm_points`) touch or
    enter an obstacle, or −1.

    Rows whose centre is farther than the farthest body point from every obstacle cannot touch
    and are skipped before the body points are tested.
    """
    n = rows.shape[0]
    if n == 0 or obs.shape[0] == 0:
        return -1
    reach = 0.0
    for j in range(tips.shape[0]):
        r = np.sqrt(tips[j, 0] ** 2 + tips[j, 1] ** 2)
        if r > reach:
            reach = r
    centres = np.empty((n, 3))
    for i in range(n):
        centres[i, 0] = rows[i, 1]
        centres[i, 1] = rows[i, 2]
        centres[i, 2] = rows[i, 3]
    dc = distances_kernel(centres, obs, edges)
    m = tips.shape[0]
    for i in range(n):
        near = False
        for k in range(obs.shape[0]):
            if dc[i, k] <= reach:
                near = True
                break
        if not near:
            continue
        d = distances_kernel(arm_tip_points(rows[i : i + 1], tips), obs, edges)
        for j in range(m):
            for k in range(obs.shape[0]):
                if d[j, k] <= 0.0:
                    return i
    return -1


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


# --- compiled body tests -------------------------------------------------------------------
@njit(cache=True)
def _rot_quat(w, x, y, z, R):
    """Body→world rotation of a unit quaternion into R (3, 3)."""
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def _rot_euler(roll, pitch, yaw, R):
    """Body→world rotation R = Rz(yaw) Ry(pitch) Rx(roll) into R (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr


@njit(cache=True, inline="always")
def _to_world(R, px, py, pz, bx, by, bz):
    """A body-frame point (bx, by, bz) in the world for the drone centre (px, py, pz) and the
    rotation R (body → world), m."""
    return (
        px + R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz,
        py + R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz,
        pz + R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz,
    )


@njit(cache=True)
def _lower_bound(x, y, z, obs, k):
    """A lower bound of the 3-D distance of (x, y, z) to obstacle k (exact for a circle), m."""
    dx = x - obs[k, 1]
    dy = y - obs[k, 2]
    dh = math.sqrt(dx * dx + dy * dy) - obs[k, 3]
    if dh < 0.0:
        dh = 0.0
    dz = slab_gap(z, obs[k, 4])
    return math.sqrt(dh * dh + dz * dz)


@njit(cache=True)
def _contains(x, y, z, obs, edges, k):
    """Whether (x, y, z) lies in obstacle k's closed prism (footprint × [0, height])."""
    if z < 0.0 or z > obs[k, 4]:
        return False
    dx = x - obs[k, 1]
    dy = y - obs[k, 2]
    if dx * dx + dy * dy > obs[k, 3] * obs[k, 3]:
        return False
    if obs[k, 0] == 0.0:
        return True
    e0 = int(obs[k, 5])
    inside = True
    for e in range(e0, e0 + int(obs[k, 6])):
        if edges[e, 0] * x + edges[e, 1] * y > edges[e, 2]:
            inside = False
            break
    return inside


@njit(cache=True)
def _touching_parts(px, py, pz, R, points, prims, obs, edges, k):
    """Bit mask (1 << part code) of the parts with a sample point in obstacle k, for the body at
    (px, py, pz) with rotation R."""
    mask = 0
    for q in range(prims.shape[0]):
        part = int(prims[q, 6])
        bit = 1 << part
        if mask & bit:
            continue
        bx, by, bz = prims[q, 0], prims[q, 1], prims[q, 2]
        cx, cy, cz = _to_world(R, px, py, pz, bx, by, bz)
        r = prims[q, 3]
        if _lower_bound(cx, cy, cz, obs, k) > r or prism_distance(cx, cy, cz, obs, edges, k) > r:
            continue  # the primitive's bounding sphere is clear of the obstacle
        j0 = int(prims[q, 4])
        for j in range(j0, j0 + int(prims[q, 5])):
            ux, uy, uz = points[j, 0], points[j, 1], points[j, 2]
            x, y, z = _to_world(R, px, py, pz, ux, uy, uz)
            if _contains(x, y, z, obs, edges, k):
                mask |= bit
                break
    return mask


@njit(cache=True)
def first_body_contact(rows, points, prims, reach, obs, edges):
    """``(row, part, obstacle)`` of the first dense-log row (t, x, y, z, vx, vy, vz, qw, qx, qy,
    qz, ...) at which a body part touches an obstacle, or ``(-1, -1, -1)``.

    When several parts touch in that row, the first in part order is reported (then the lowest
    obstacle index). Rows whose centre is farther than ``reach`` from every obstacle are skipped
    before any body point is transformed.
    """
    R = np.empty((3, 3))
    for i in range(rows.shape[0]):
        px, py, pz = rows[i, 1], rows[i, 2], rows[i, 3]
        near = False
        for k in range(obs.shape[0]):
            if _lower_bound(px, py, pz, obs, k) <= reach:
                near = True
                break
        if not near:
            continue
        _rot_quat(rows[i, 7], rows[i, 8], rows[i, 9], rows[i, 10], R)
        best_part = -1
        best_k = -1
        for k in range(obs.shape[0]):
            if _lower_bound(px, py, pz, obs, k) > reach:
                continue
            mask = _touching_parts(px, py, pz, R, points, prims, obs, edges, k)
            if mask == 0:
                continue
            p = 0
            while not (mask >> p) & 1:
                p += 1
            if best_part < 0 or p < best_part:
                best_part = p
                best_k = k
        if best_k >= 0:
            return i, best_part, best_k
    return -1, -1, -1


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


@njit(cache=True)
def body_contact_kernel(pos, euler, points, prims, reach, obs, edges):
    """(N, n_obstacles) int64 bit masks (1 << part code) of the parts touching each obstacle at
    each sample ``pos`` (N, 3), ``euler`` (N, 3) roll, pitch, yaw (R = Rz Ry Rx)."""
    n, m = pos.shape[0], obs.shape[0]
    out = np.zeros((n, m), dtype=np.int64)
    R = np.empty((3, 3))
    for i in range(n):
        px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
        rotated = False
        for k in range(m):
            if _lower_bound(px, py, pz, obs, k) > reach:
                continue
            if not rotated:
                _rot_euler(euler[i, 0], euler[i, 1], euler[i, 2], R)
                rotated = True
            out[i, k] = _touching_parts(px, py, pz, R, points, prims, obs, edges, k)
    return out


@njit(cache=True)
def body_clearance_kernel(pos, euler, points, prims, reach, obs, edges):
    """``(distance m, sample, obstacle, part code)`` of the smallest 3-D distance from any body
    sample point to any obstacle over the samples ``pos`` (N, 3), ``euler`` (N, 3); 0 in contact;
    ``(inf, -1, -1, -1)`` without samples or obstacles.

    Samples are visited in increasing order of a lower bound (centre bound minus the body's
    reach) and the search stops when that bound reaches the best distance found; within a
    sample, primitives and points whose cheap bounds cannot beat it are skipped.
    """
    n, m = pos.shape[0], obs.shape[0]
    best = np.inf
    bi, bk, bp = -1, -1, -1
    if n == 0 or m == 0:
        return best, bi, bk, bp
    lb = np.empty(n)
    for i in range(n):
        v = np.inf
        for k in range(m):
            d = _lower_bound(pos[i, 0], pos[i, 1], pos[i, 2], obs, k)
            if d < v:
                v = d
        lb[i] = v - reach
    order = np.argsort(lb)
    R = np.empty((3, 3))
    for i in order:
        if lb[i] >= best:
            break
        px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
        rotated = False
        for k in range(m):
            if _lower_bound(px, py, pz, obs, k) - reach >= best:
                continue
            if prism_distance(px, py, pz, obs, edges, k) - reach >= best:
                continue
            if not rotated:
                _rot_euler(euler[i, 0], euler[i, 1], euler[i, 2], R)
                rotated = True
            for q in range(prims.shape[0]):
                bx, by, bz = prims[q, 0], prims[q, 1], prims[q, 2]
                cx, cy, cz = _to_world(R, px, py, pz, bx, by, bz)
                r = prims[q, 3]
                if _lower_bound(cx, cy, cz, obs, k) - r >= best:
                    continue
                if prism_distance(cx, cy, cz, obs, edges, k) - r >= best:
                    continue
                j0 = int(prims[q, 4])
                for j in range(j0, j0 + int(prims[q, 5])):
                    ux, uy, uz = points[j, 0], points[j, 1], points[j, 2]
                    x, y, z = _to_world(R, px, py, pz, ux, uy, uz)
                    if _lower_bound(x, y, z, obs, k) >= best:
                        continue
                    d = prism_distance(x, y, z, obs, edges, k)
                    if d < best:
                        best = d
                        bi, bk, bp = i, k, int(prims[q, 6])
                        if best == 0.0:
                            return best, bi, bk, bp
    return best, bi, bk, bp
