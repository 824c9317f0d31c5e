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

The geometry (rotations, arm tips, exact prism distances, arm contact, the packing of
footprints for the compiled kernels) is in :mod:`sprayavoid.metrics.safety_geometry`; this
module re-exports it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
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
from .safety_geometry import (  # noqa: F401 (re-exported: the geometry of the safety metrics)
    ObstacleGeometry,
    _arms_touch,
    _bounding_circle,
    _convex_pieces,
    _touching,
    arm_tips,
    clearance,
    contact,
    footprint_distance,
    pack_footprints,
    prism_distance,
    rotation_matrices,
)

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


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


# --- the steps of safety_metrics ------------------------------------------------------------
def _candidate_clearance(
    poly: Polygon, h: float, p: np.ndarray, d2: np.ndarray, R: float, z_max: float, safe_distance_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Centre clearance to one obstacle of the samples that can be nearest to it or inside d_s:
    their indices ``cand`` and exact distances ``d``. Bounding-circle bounds (``d2``: squared
    horizontal distance to a point inside the footprint, ``R``: the circle's radius) pick them."""
    tol = 1e-12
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
    return cand, prism_distance(poly, h, p[cand])


def _clearance_and_arm_contact(
    p: np.ndarray, e: np.ndarray, obstacles: Sequence[ObstacleGeometry], arm_length_m: float,
    arm_angle_rad: float, safe_distance_m: float,
) -> tuple[float, int, int, np.ndarray, np.ndarray]:
    """Per obstacle, the centre clearance and the exact arm contact: the smallest clearance, its
    sample and obstacle, the samples with clearance < d_s (N,) and the arm contacts (N, M)."""
    best, best_i, best_j = math.inf, -1, -1
    z_max = float(np.max(p[:, 2]))
    violation = np.zeros(len(p), dtype=bool)
    touching = np.zeros((len(p), len(obstacles)), dtype=bool)
    for j, (poly, h) in enumerate(obstacles):
        cx, cy, R = _bounding_circle(poly)
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        d2 = dx * dx + dy * dy  # squared distance to a point inside the footprint
        # contact is only possible within arm reach of the bounding circle
        near = np.flatnonzero(d2 <= (arm_length_m * (1.0 + 1e-9) + R) ** 2)
        touching[near, j] = _touching(poly, h, p, e, near, arm_length_m, arm_angle_rad)
        cand, d = _candidate_clearance(poly, h, p, d2, R, z_max, safe_distance_m)
        k = int(np.argmin(d))
        if d[k] < best:
            best, best_i, best_j = float(d[k]), int(cand[k]), j
        violation[cand[d < safe_distance_m]] = True
    return best, best_i, best_j, violation, touching


def _contact_masks(
    p: np.ndarray, e: np.ndarray, body: BodyModel, packed: tuple[np.ndarray, np.ndarray, np.ndarray],
    touching: np.ndarray,
) -> np.ndarray:
    """Whole-body contact: part bit masks (N, M) per sample and obstacle, over the obstacles'
    convex pieces (``packed``: :func:`pack_footprints`), with the exact arm test (``touching``)
    folded in."""
    obs, edges, owner = packed
    masks = np.zeros(touching.shape, dtype=np.int64)
    piece_masks = body_contact_kernel(p, e, body.points, body.prims, body.reach_m, obs, edges)
    for q, j in enumerate(owner):
        masks[:, j] |= piece_masks[:, q]
    masks[touching] |= 1 << PART_ARM
    return masks


class _Collisions(NamedTuple):
    """Contact episodes of one flight (see :class:`SafetyResult`)."""

    starts: np.ndarray  # first sample of each episode
    obstacles: tuple[int, ...]
    first_t_s: float | None
    by_part: dict[str, int]
    first_part: str | None
    first_obstacle: int


def _collision_runs(t: np.ndarray, masks: np.ndarray) -> _Collisions:
    """Contact episodes (maximal runs of samples in contact), in all and by part, from the masks."""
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
    return _Collisions(starts, hit_obstacles, first, by_part, first_part, first_obstacle)


def _body_clearance(
    p: np.ndarray, e: np.ndarray, body: BodyModel, packed: tuple[np.ndarray, np.ndarray, np.ndarray],
    hits: _Collisions,
) -> tuple[float, int, int, int]:
    """(distance, sample, obstacle, part code) of the smallest body clearance; in contact 0 at
    the first contact."""
    if hits.starts.size:  # in contact: clearance 0, reported at the first contact
        return 0.0, int(hits.starts[0]), hits.first_obstacle, PART_NAMES.index(hits.first_part)
    obs, edges, owner = packed
    bd, bi, bk, bp = body_clearance_kernel(p, e, body.points, body.prims, body.reach_m, obs, edges)
    bk = int(owner[bk]) if bk >= 0 else -1
    return bd, bi, bk, bp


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

    best, best_i, best_j, violation, touching = _clearance_and_arm_contact(
        p, e, obstacles, arm_length_m, arm_angle_rad, safe_distance_m
    )
    if body is None:
        body = arms_body(arm_length_m, arm_angle_rad)
    packed = pack_footprints(obstacles)
    hits = _collision_runs(t, _contact_masks(p, e, body, packed, touching))
    bd, bi, bk, bp = _body_clearance(p, e, body, packed, hits)
    w = sample_weights(t, violation)
    return SafetyResult(
        min_clearance_m=best,
        min_clearance_t_s=float(t[best_i]),
        min_clearance_obstacle=best_j,
        collisions=int(hits.starts.size),
        first_collision_t_s=hits.first_t_s,
        collision_obstacles=hits.obstacles,
        safe_distance_m=float(safe_distance_m),
        safe_distance_shortfall_m=max(0.0, float(safe_distance_m) - best),
        safe_distance_violation_s=float(np.sum(w)),
        collisions_by_part=hits.by_part,
        first_collision_part=hits.first_part,
        first_collision_obstacle=hits.first_obstacle,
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
    if isinstance(states, np.ndarray) and states.ndim == 1 and len(states):
        # a run of one state acts as its first row: only the rows where the state changes matter
        keep = np.ones(len(states), dtype=bool)
        keep[1:] = states[1:] != states[:-1]
        states = states[keep].tolist()
    for s in states:
        q = _state_number(s)
        if q == 0:
            avoiding = False
        elif q in (3, 4) and not avoiding:
            avoiding = True
            count += 1
            sides.append("right" if q == 3 else "left")
    return count, sides
