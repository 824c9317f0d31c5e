"""Safety metrics (docs/method.md §9): clearance, collisions, safe-distance shortfall, avoidance events.

Obstacles are given as ``(footprint polygon, height m)`` pairs — vertical prisms standing on
the ground, z ∈ [0, height] — so this module does not depend on the world model
(:attr:`sprayavoid.world.Obstacle.footprint` gives the polygons). A cylinder's footprint is
the caller's polygon (an inscribed n-gon), so clearances to it are exact to the n-gon:
r (1 − cos(π/n)), 0.03 mm for a 0.75 m cylinder as a 128-gon.

- Clearance (the paper's): 3-D distance from the vehicle centre to the nearest obstacle
  prism; 0 when the centre is inside one.
- Collision: the vehicle touches an obstacle when any of its four arms — the segments from
  the centre to the arm tips at l_DA, at ±α and 180° ± α from body x in the rotor plane,
  turned by the attitude — meets an obstacle prism. That includes every arm tip inside an
  obstacle (docs/method.md §9) and also a thin pole passing between the tips. Given the whole vehicle
  body (``body=``, :func:`sprayavoid.vehicle.body.body_model`: arms, rotor discs, tank, landing
  gear, spray boom; issue 15), a touch of any part counts too, in 3-D: a part above an
  obstacle's top does not touch it. ``collisions`` counts contact episodes (maximal runs of
  consecutive samples in contact), ``collisions_by_part`` those of each part.
- Body clearance: smallest 3-D distance from any sample point of the body (the arms alone
  without ``body=``) to any obstacle prism, exact to the body's sample spacing (1 cm).
- Safe-distance shortfall: ``max(0, d_s − min clearance)``.

Everything is vectorised: cheap bounding-circle bounds select the few samples that can
matter, and only those get exact distances and contact tests.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon

from ..vehicle.body import (
    PART_ARM,
    PART_NAMES,
    BodyModel,
    arms_body,
    body_clearance_kernel,
    body_contact_kernel,
)
from .flight import sample_weights

ObstacleGeometry = tuple[Polygon, float]

_STATE_RE = re.compile(r"^\s*q?(\d+)")


@dataclass(frozen=True)
class SafetyResult:
    """Safety figures of one flight.

    Attributes
    ----------
    min_clearance_m: smallest centre-to-obstacle distance, m (inf without obstacles)
    min_clearance_t_s: when it happened, s (NaN without obstacles)
    min_clearance_obstacle: index of that obstacle (−1 without obstacles)
    collisions: number of contact episodes
    first_collision_t_s: start of the first contact, s (None if none)
    collision_obstacles: indices of the obstacles touched, sorted
    safe_distance_m: d_s used for the shortfall, m
    safe_distance_shortfall_m: ``max(0, d_s − min_clearance_m)``, m
    safe_distance_violation_s: total time with clearance < d_s, s
    collisions_by_part: contact episodes of each body part (every name of
        :data:`~sprayavoid.vehicle.body.PART_NAMES`, 0 for a part the body does not have)
    first_collision_part: the part touching at the start of the first contact (the first in
        part order if several do), None if none
    first_collision_obstacle: index of the obstacle it touches (the lowest if several), −1 if none
    min_body_clearance_m: smallest distance from the body to an obstacle, m (0 in contact, inf
        without obstacles; in contact, the next three describe the first contact)
    min_body_clearance_t_s: when it happened, s (NaN without obstacles)
    min_body_clearance_obstacle: index of that obstacle (−1 without obstacles)
    min_body_clearance_part: the body part nearest to it (None without obstacles)
    """

    min_clearance_m: float
    min_clearance_t_s: float
    min_clearance_obstacle: int
    collisions: int
    first_collision_t_s: float | None
    collision_obstacles: tuple[int, ...]
    safe_distance_m: float
    safe_distance_shortfall_m: float
    safe_distance_violation_s: float
    collisions_by_part: Mapping[str, int] = field(default_factory=lambda: dict.fromkeys(PART_NAMES, 0))
    first_collision_part: str | None = None
    first_collision_obstacle: int = -1
    min_body_clearance_m: float = math.inf
    min_body_clearance_t_s: float = math.nan
    min_body_clearance_obstacle: int = -1
    min_body_clearance_part: str | None = None

    @property
    def collided(self) -> bool:
        return self.collisions > 0


# --- geometry helpers ---------------------------------------------------------------------
def rotation_matrices(euler: np.ndarray) -> np.ndarray:
    """Body→world rotations (N, 3, 3) from roll, pitch, yaw (N, 3), Z-Y-X: R = Rz(ψ) Ry(θ) Rx(φ)."""
    e = np.asarray(euler, dtype=float).reshape(-1, 3)
    cr, sr = np.cos(e[:, 0]), np.sin(e[:, 0])
    cp, sp = np.cos(e[:, 1]), np.sin(e[:, 1])
    cy, sy = np.cos(e[:, 2]), np.sin(e[:, 2])
    R = np.empty((len(e), 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def arm_tips(pos: np.ndarray, euler: np.ndarray, arm_length_m: float, arm_angle_rad: float = math.pi / 4) -> np.ndarray:
    """World positions (N, 4, 3) of the arm tips: front-left, back-left, back-right, front-right."""
    a = arm_angle_rad
    angles = np.array([a, math.pi - a, math.pi + a, -a])
    body = arm_length_m * np.column_stack((np.cos(angles), np.sin(angles), np.zeros(4)))  # (4, 3)
    R = rotation_matrices(euler)
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    return p[:, None, :] + np.einsum("nij,kj->nki", R, body)


def _bounding_circle(poly: Polygon) -> tuple[float, float, float]:
    """(cx, cy, R): a point inside the polygon and the radius of a circle about it holding the polygon."""
    rp = poly.representative_point() if not poly.convex_hull.equals(poly) else poly.centroid
    cx, cy = rp.x, rp.y
    ring = np.asarray(poly.exterior.coords)
    return cx, cy, float(np.max(np.hypot(ring[:, 0] - cx, ring[:, 1] - cy)))


def footprint_distance(poly: Polygon, xy: np.ndarray) -> np.ndarray:
    """Exact horizontal distance (n,) of points ``xy`` (n, 2) to a polygon footprint; 0 inside."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    out = np.zeros(len(xy))
    if len(xy) == 0:
        return out
    rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
    best = np.full(len(xy), np.inf)
    for ring in rings:
        a, b = ring[:-1], ring[1:]
        d = b - a
        dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        for start in range(0, len(xy), 4096):
            p = xy[start : start + 4096]
            rel = p[:, None, :] - a[None, :, :]
            s = np.clip(np.einsum("nij,ij->ni", rel, d) / dd, 0.0, 1.0)
            q = rel - s[..., None] * d[None, :, :]
            dist = np.sqrt(np.min(np.einsum("nij,nij->ni", q, q), axis=1))
            best[start : start + 4096] = np.minimum(best[start : start + 4096], dist)
    inside = shapely.intersects_xy(poly, xy[:, 0], xy[:, 1])
    out = np.where(inside, 0.0, best)
    return out


def prism_distance(poly: Polygon, height_m: float, pos: np.ndarray) -> np.ndarray:
    """3-D distance (n,) of points ``pos`` (n, 3) to the prism ``poly`` × [0, height]; 0 inside."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    dh = footprint_distance(poly, p[:, :2])
    dz = np.maximum(0.0, p[:, 2] - height_m)
    return np.hypot(dh, dz)


def clearance(pos: np.ndarray, obstacles: Sequence[ObstacleGeometry]) -> np.ndarray:
    """Clearance (N,) of every sample to the nearest obstacle, m (inf without obstacles). Exact, O(N × edges)."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    out = np.full(len(p), np.inf)
    for poly, h in obstacles:
        out = np.minimum(out, prism_distance(poly, h, p))
    return out


def _convex_pieces(poly: Polygon) -> list[Polygon]:
    """The polygon itself if convex, else its constrained Delaunay triangles (holes respected)."""
    if not poly.interiors and poly.convex_hull.area - poly.area <= 1e-12 * max(1.0, poly.area):
        return [poly]
    tris = shapely.constrained_delaunay_triangles(poly)
    return [t for t in tris.geoms if t.area > 0.0]


def pack_footprints(obstacles: Sequence[ObstacleGeometry]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pack ``(footprint, height)`` pairs into the compiled kernels' layout
    (:mod:`sprayavoid.world.kernels`): ``(obs, edges, owner)``.

    A non-convex footprint is split into convex pieces (triangles), each packed as a convex
    polygon of the obstacle's height; ``owner`` (n_pieces,) gives each piece's obstacle index.
    The distance to an obstacle is the smallest over its pieces, so it stays exact.
    """
    obs_rows: list[tuple[float, ...]] = []
    edge_rows: list[np.ndarray] = []
    owner: list[int] = []
    n_edges = 0
    for j, (poly, h) in enumerate(obstacles):
        for piece in _convex_pieces(poly):
            ring = np.asarray(shapely.orient_polygons(piece).exterior.coords)[:-1]
            keep = np.any(ring != np.roll(ring, -1, axis=0), axis=1)  # drop repeated vertices
            v = ring[keep]
            e = np.roll(v, -1, axis=0) - v
            normals = np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None]
            offsets = np.einsum("ij,ij->i", normals, v)
            c = v.mean(axis=0)
            r = float(np.max(np.hypot(v[:, 0] - c[0], v[:, 1] - c[1])))
            obs_rows.append((1.0, c[0], c[1], r * (1.0 + 1e-9) + 1e-9, float(h), n_edges, len(v)))
            edge_rows.append(np.column_stack((normals, offsets, v)))
            n_edges += len(v)
            owner.append(j)
    obs = np.array(obs_rows, dtype=np.float64).reshape(-1, 7)
    edges = np.concatenate(edge_rows) if edge_rows else np.zeros((0, 5))
    return np.ascontiguousarray(obs), np.ascontiguousarray(edges), np.array(owner, dtype=np.int64)


def _arms_touch(poly: Polygon, height_m: float, centre: np.ndarray, tips: np.ndarray) -> np.ndarray:
    """(n,) whether any arm (centre (n, 3) → tips (n, 4, 3)) meets the prism."""
    n = len(centre)
    if n == 0:
        return np.zeros(0, dtype=bool)
    c = np.repeat(centre[:, None, :], 4, axis=1).reshape(-1, 3)
    e = tips.reshape(-1, 3)
    dz = e[:, 2] - c[:, 2]
    # clip each arm to the slab 0 ≤ z ≤ height: parameter range [t0, t1] ⊂ [0, 1]
    flat = dz == 0.0
    in_slab = (c[:, 2] >= 0.0) & (c[:, 2] <= height_m)
    safe_dz = np.where(flat, 1.0, dz)
    ta = (0.0 - c[:, 2]) / safe_dz
    tb = (height_m - c[:, 2]) / safe_dz
    t0 = np.where(flat, 0.0, np.maximum(np.minimum(ta, tb), 0.0))
    t1 = np.where(flat, 1.0, np.minimum(np.maximum(ta, tb), 1.0))
    ok = np.where(flat, in_slab, t0 <= t1)
    hit = np.zeros(len(c), dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size:
        p0 = c[idx, :2] + t0[idx, None] * (e[idx, :2] - c[idx, :2])
        p1 = c[idx, :2] + t1[idx, None] * (e[idx, :2] - c[idx, :2])
        segs = shapely.linestrings(np.stack((p0, p1), axis=1))
        same = np.all(p0 == p1, axis=1)
        inter = np.empty(idx.size, dtype=bool)
        if np.any(~same):
            inter[~same] = shapely.intersects(poly, segs[~same])
        if np.any(same):
            inter[same] = shapely.intersects_xy(poly, p0[same, 0], p0[same, 1])
        hit[idx] = inter
    return hit.reshape(n, 4).any(axis=1)


def _touching(poly: Polygon, h: float, p: np.ndarray, e: np.ndarray, near: np.ndarray, arm: float, alpha: float) -> np.ndarray:
    """(len(near),) contact of the samples ``near`` with one obstacle."""
    if near.size == 0:
        return np.zeros(0, dtype=bool)
    shapely.prepare(poly)
    tips = arm_tips(p[near], e[near], arm, alpha)
    return _arms_touch(poly, h, p[near], tips)


def contact(
    pos: np.ndarray,
    euler: np.ndarray,
    obstacles: Sequence[ObstacleGeometry],
    arm_length_m: float,
    arm_angle_rad: float = math.pi / 4,
) -> np.ndarray:
    """(N, M) bool: sample i touches obstacle j (an arm of the vehicle meets its prism)."""
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    e = np.asarray(euler, dtype=float).reshape(-1, 3)
    out = np.zeros((len(p), len(obstacles)), dtype=bool)
    for j, (poly, h) in enumerate(obstacles):
        cx, cy, R = _bounding_circle(poly)
        reach = (arm_length_m * (1.0 + 1e-9) + R) ** 2
        near = np.flatnonzero((p[:, 0] - cx) ** 2 + (p[:, 1] - cy) ** 2 <= reach)
        out[near, j] = _touching(poly, h, p, e, near, arm_length_m, arm_angle_rad)
    return out


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def safety_metrics(
    t: np.ndarray,
    pos: np.ndarray,
    euler: np.ndarray,
    obstacles: Sequence[ObstacleGeometry],
    *,
    arm_length_m: float,
    safe_distance_m: float,
    arm_angle_rad: float = math.pi / 4,
    body: BodyModel | None = None,
) -> SafetyResult:
    """Clearance, collisions and safe-distance shortfall of a sampled flight.

    ``body`` (e.g. :func:`sprayavoid.vehicle.body.body_model`) is the vehicle's whole body for
    contact and body clearance; without it the body is the arms (l_DA, α) alone. The arms are
    always tested exactly as well, so a body never counts fewer collisions than its arms.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    p = np.asarray(pos, dtype=float).reshape(-1, 3)
    e = np.asarray(euler, dtype=float).reshape(-1, 3)
    if not (len(t) == len(p) == len(e)):
        raise ValueError("t, pos and euler must have the same number of samples")
    if not obstacles or len(t) == 0:
        return SafetyResult(math.inf, math.nan, -1, 0, None, (), safe_distance_m, 0.0, 0.0)

    best, best_i, best_j = math.inf, -1, -1
    z_max = float(np.max(p[:, 2]))
    violation = np.zeros(len(p), dtype=bool)
    touching = np.zeros((len(p), len(obstacles)), dtype=bool)
    tol = 1e-12
    for j, (poly, h) in enumerate(obstacles):
        cx, cy, R = _bounding_circle(poly)
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        d2 = dx * dx + dy * dy  # squared distance to a point inside the footprint
        # contact is only possible within arm reach of the bounding circle
        near = np.flatnonzero(d2 <= (arm_length_m * (1.0 + 1e-9) + R) ** 2)
        touching[near, j] = _touching(poly, h, p, e, near, arm_length_m, arm_angle_rad)
        # clearance: bounding-circle bounds pick the samples that can be nearest or inside d_s
        if z_max <= h:  # the usual case: the whole flight below the obstacle's top
            limit = max(math.sqrt(float(np.min(d2))), safe_distance_m)
            cand = np.flatnonzero(d2 <= (limit * (1.0 + tol) + tol + R) ** 2)
            if len(cand) > 512:  # tighten the bound with exact distances of every 16th candidate
                limit = max(float(np.min(prism_distance(poly, h, p[cand[::16]]))), safe_distance_m)
                cand = cand[d2[cand] <= (limit * (1.0 + tol) + tol + R) ** 2]
        else:
            dc = np.sqrt(d2)
            dz = np.maximum(0.0, p[:, 2] - h)
            lower = np.hypot(np.maximum(0.0, dc - R), dz)
            limit = max(float(np.min(np.hypot(dc, dz))), safe_distance_m)
            cand = np.flatnonzero(lower <= limit * (1.0 + tol) + tol)
            if len(cand) > 512:
                limit = max(float(np.min(prism_distance(poly, h, p[cand[::16]]))), safe_distance_m)
                cand = cand[lower[cand] <= limit * (1.0 + tol) + tol]
        d = prism_distance(poly, h, p[cand])
        k = int(np.argmin(d))
        if d[k] < best:
            best, best_i, best_j = float(d[k]), int(cand[k]), j
        violation[cand[d < safe_distance_m]] = True

    # whole body: part bit masks per sample and obstacle, with the exact arm test folded in
    if body is None:
        body = arms_body(arm_length_m, arm_angle_rad)
    obs, edges, owner = pack_footprints(obstacles)
    masks = np.zeros((len(p), len(obstacles)), dtype=np.int64)
    piece_masks = body_contact_kernel(p, e, body.points, body.prims, body.reach_m, obs, edges)
    for q, j in enumerate(owner):
        masks[:, j] |= piece_masks[:, q]
    masks[touching] |= 1 << PART_ARM
    touching = masks != 0

    anyc = touching.any(axis=1)
    starts, _ = _runs(anyc)
    hit_obstacles = tuple(int(j) for j in np.flatnonzero(touching.any(axis=0)))
    first = float(t[starts[0]]) if starts.size else None
    by_part = dict.fromkeys(PART_NAMES, 0)
    if starts.size:  # (no contact at all: every part's count is 0)
        for code, name in enumerate(PART_NAMES):
            part_starts, _ = _runs(np.any(masks & (1 << code), axis=1))
            by_part[name] = int(part_starts.size)
    first_part, first_obstacle = None, -1
    if starts.size:
        row = masks[starts[0]]
        code = min(c for c in range(len(PART_NAMES)) if np.any(row & (1 << c)))
        first_part = PART_NAMES[code]
        first_obstacle = int(np.flatnonzero(row & (1 << code))[0])
    if starts.size:  # in contact: clearance 0, reported at the first contact
        bd, bi, bk, bp = 0.0, int(starts[0]), first_obstacle, PART_NAMES.index(first_part)
    else:
        bd, bi, bk, bp = body_clearance_kernel(p, e, body.points, body.prims, body.reach_m, obs, edges)
        bk = int(owner[bk]) if bk >= 0 else -1
    w = sample_weights(t, violation)
    return SafetyResult(
        min_clearance_m=best,
        min_clearance_t_s=float(t[best_i]),
        min_clearance_obstacle=best_j,
        collisions=int(starts.size),
        first_collision_t_s=first,
        collision_obstacles=hit_obstacles,
        safe_distance_m=float(safe_distance_m),
        safe_distance_shortfall_m=max(0.0, float(safe_distance_m) - best),
        safe_distance_violation_s=float(np.sum(w)),
        collisions_by_part=by_part,
        first_collision_part=first_part,
        first_collision_obstacle=first_obstacle,
        min_body_clearance_m=float(bd),
        min_body_clearance_t_s=float(t[bi]) if bi >= 0 else math.nan,
        min_body_clearance_obstacle=bk,
        min_body_clearance_part=PART_NAMES[bp] if bp >= 0 else None,
    )


# --- avoidance events ----------------------------------------------------------------------
def _state_number(state: object) -> int:
    if isinstance(state, (int, np.integer)):
        return int(state)
    m = _STATE_RE.match(str(state))
    if not m:
        raise ValueError(f"unrecognised avoidance state {state!r} (expected 'q0' … 'q10')")
    return int(m.group(1))


def avoidance_events(states: Iterable[object]) -> tuple[int, list[str]]:
    """Count avoidances and their sides from a sequence of machine states (one per log row).

    States are names ``"q0"`` … ``"q10"`` (anything starting with them, e.g. ``"q3_fly_right"``)
    or their numbers. An avoidance starts at its first sidestep — entering q3 (``"right"``) or
    q4 (``"left"``) while not already avoiding; q2 is instantaneous and may never appear in a
    log — and ends on the return to q0. Re-decisions inside one avoidance (the safety layer's
    stop and re-enter q2) do not count again; the side is that of the first sidestep. A slow
    down (q1) that returns to q0 without a sidestep is not an avoidance.
    """
    count = 0
    sides: list[str] = []
    avoiding = False
    for s in states:
        q = _state_number(s)
        if q == 0:
            avoiding = False
        elif q in (3, 4) and not avoiding:
            avoiding = True
            count += 1
            sides.append("right" if q == 3 else "left")
    return count, sides
