"""The collision shield's obstacle rows for one tick (beyond the paper), from the obstacle memory.

:func:`shield_input` gathers what the shield keeps its clearance from: the remembered points,
round-obstacle circles and unconfirmed returns (:meth:`~sprayavoid.avoidance.memory_views.MemoryViews.shield_obstacles`;
the depth prior while the machine is not manoeuvring or returns to the line behind the obstacle it
passed, q9–q10 — the sidestep and the pass plan with what was seen),
and a wall through each confirmed side-laser return
(:meth:`~sprayavoid.avoidance.memory_views.MemoryViews.side_walls`). All keep ``keep_m``, except
the obstacle the machine is avoiding, whose manoeuvre is planned at d_s: its rows keep at most d_s
(:meth:`~sprayavoid.avoidance.memory_views.MemoryViews.tick_rows`).
"""

from __future__ import annotations

import math

import numpy as np

from ..avoidance.memory_views import laser_hits
from ..avoidance.table_spec import RETURN_STATES
from ..control.guidance import GS_YAW_HOLD, GS_YAW_HOLD_ON
from ..control.shield import any_row_within

#: two consecutive readings of one laser agree when they differ by at most this plus the distance
#: flown between them, m (the readings' noise is a few cm; a false return lands anywhere in range)
LASER_AGREE_M = 0.3

_NO_HITS = (False, False, False, False)


def laser_confirmation(frame, previous, moved_m: float) -> tuple[tuple[bool, ...], tuple[bool, ...]]:
    """(confirmed, agreed) for the lasers S1..S4 of ``frame``, given the ``previous`` frame (or None)
    and the distance flown between them, ``moved_m``.

    *Confirmed*: a return now and in the previous reading — what the shield's side walls use
    (one spurious echo moves nothing). *Agreed*: confirmed, and the two readings within
    ``LASER_AGREE_M`` + ``moved_m`` of each other — what the obstacle memory remembers: two false
    returns in a row rarely agree (measured: a pair of them, 0.3 m from the vehicle at takeoff,
    stayed in the memory for its 600 s expiry and held the vehicle until it was blocked)."""
    raw = frame.hits()
    if previous is None:
        return _NO_HITS, _NO_HITS
    p = previous.hits()
    confirmed = (raw[0] and p[0], raw[1] and p[1], raw[2] and p[2], raw[3] and p[3])
    if not (confirmed[0] or confirmed[1] or confirmed[2] or confirmed[3]):
        return confirmed, _NO_HITS
    gate = LASER_AGREE_M + moved_m
    now = (frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m)
    before = (previous.d1_m, previous.d2_m, previous.d3_m, previous.d4_m)
    agreed = tuple(confirmed[i] and abs(now[i] - before[i]) <= gate for i in range(4))
    return confirmed, agreed


def laser_beams(nav: np.ndarray, R: np.ndarray, lasers) -> tuple[np.ndarray, np.ndarray]:
    """The lasers' beams in the world for the navigation estimate ``nav`` and attitude ``R``:
    origins (4, 3), m, and unit directions (4, 3)."""
    return nav[:3] + lasers.positions_body_m @ R.T, lasers.directions_body @ R.T


def laser_walls(frame, confirmed: tuple[bool, ...], nav: np.ndarray, R: np.ndarray, lasers):
    """(frame, confirmed, the beams' world origins (4, 3), directions (4, 3)) of a laser frame with
    a confirmed return — what the memory and the side walls read — or None without one."""
    if not any(confirmed):
        return None
    return (frame, confirmed, *laser_beams(nav, R, lasers))


def shield_input(omem, nav: np.ndarray, keep_m: float, d_s: float, policy, lasers, reach_m: float = math.inf,
                 near_m: float = 0.0, faces: FaceWalls | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """(rows (K, 3): x, y, radius + clearance, m; their track keys (K,); near) for the shield at ``nav``.

    ``lasers``: the last laser frame, its confirmed flags, the beams' world origins and
    directions — (frame, confirmed, origins (4, 3), directions (4, 3)) — or None; ``faces``: the
    faces the side lasers traced (:class:`FaceWalls`), walls too. Only the rows whose edge lies
    within ``reach_m`` of the centre are returned (all by default). ``near``: whether a
    remembered threat (not the depth prior) comes closer than ``near_m`` to the centre
    (:func:`hold_yaw`).
    """
    # the depth prior outside manoeuvres and on the way back to the line (behind the obstacle
    # passed: its unseen side), not while sidestepping and passing by what was seen
    prior = not policy.engaged or policy.state in RETURN_STATES
    walls, wall_keys = omem.side_walls(*lasers, keep_m) if lasers is not None else (None, None)
    if faces is not None:
        walls, wall_keys = faces.add_rows(walls, wall_keys, keep_m, omem)
    avoided = policy.avoided()
    relax_key = avoided[3] if avoided is not None else -1
    return omem.tick_rows(nav[:3], keep_m, prior, walls, wall_keys, relax_key, keep_m - min(d_s, keep_m), reach_m, near_m)


#: a side laser's hits are kept this long while they come in a row (each confirmed and agreeing
#: with the one before: one face), s
FACE_HISTORY_S = 1.5
#: the two hits a face's direction is taken from lie at least this far apart, m (laser noise
#: σ = 2 cm turns it by ≈ 5°)
FACE_BASE_M = 0.3
#: a traced face turned further than this from across the beam is not believed, rad
FACE_MAX_TURN_RAD = math.radians(75.0)
#: the side lasers (S2, S4), indices into a laser frame's readings
SIDE_LASERS = (1, 3)


class FaceWalls:
    """Walls along the faces the side lasers trace (beyond the paper).

    A side laser's wall (:meth:`~sprayavoid.avoidance.memory_views.MemoryViews.side_walls`) stands
    across the beam, as a face seen head-on does. A face met obliquely — a rotated box beside
    the pass — runs toward the path ahead, where neither the radar (±25°) nor the forward lasers
    look: sliding along the wall across the beam, the vehicle closes on the face (measured,
    campaign seed 20261250, cluster field 130 at full tank: the right laser reading 1.7 → 0.6 m
    along a box face converging with the pass, the centre 0.73 m from it and a rotor 6 cm). The
    hits of one side laser that come in a row (each confirmed and agreeing with the one before)
    trace the face: the line through the newest hit and the latest one at least
    ``FACE_BASE_M`` before it is the face's direction, and the half-plane beyond that line is a
    wall too (a disc of ``WALL_RADIUS_M``, like the side walls), so the slide keeps off where the
    face goes on. A fit turned further than ``FACE_MAX_TURN_RAD`` from across the beam is
    dropped."""

    def __init__(self) -> None:
        self._runs: dict[int, list[tuple[float, float, float, float, float]]] = {i: [] for i in SIDE_LASERS}

    def update(self, t_s: float, lasers, agreed: tuple[bool, ...]) -> None:
        """Take the last laser frame's beams (``laser_walls``' tuple, or None) and agreed flags."""
        for i in SIDE_LASERS:
            run = self._runs[i]
            hit = next(laser_hits(*lasers[:4], (i,)), None) if lasers is not None and agreed[i] else None
            if hit is None:
                run.clear()
                continue
            run.append((t_s, hit[1], hit[2], float(lasers[3][i, 0]), float(lasers[3][i, 1])))
            while run[0][0] < t_s - FACE_HISTORY_S:
                run.pop(0)

    def walls(self) -> list[tuple[float, float, float, float]]:
        """(x, y, nx, ny) of each traced face: its newest hit and its unit normal away from the
        vehicle (:meth:`~sprayavoid.avoidance.memory_views.MemoryViews.walls_through` makes the
        shield's rows of them)."""
        out = []
        for i in SIDE_LASERS:
            run = self._runs[i]
            if len(run) < 2:
                continue
            _, hx, hy, ux, uy = run[-1]
            base = next(((ax, ay) for _, ax, ay, _, _ in reversed(run[:-1])
                         if math.hypot(hx - ax, hy - ay) >= FACE_BASE_M), None)
            if base is None:
                continue
            fx, fy = hx - base[0], hy - base[1]
            fn = math.hypot(fx, fy)
            nx, ny = fy / fn, -fx / fn
            if nx * ux + ny * uy < 0.0:
                nx, ny = -nx, -ny  # the face's normal away from the vehicle (along the beam)
            un = math.hypot(ux, uy)
            if un < 1e-6 or (nx * ux + ny * uy) < math.cos(FACE_MAX_TURN_RAD) * un:
                continue
            out.append((hx, hy, nx, ny))
        return out

    def add_rows(self, walls, wall_keys, clearance_m: float, omem):
        """``walls``, ``wall_keys`` (or None) with the traced faces' walls appended."""
        runs = self._runs
        if len(runs[SIDE_LASERS[0]]) < 2 and len(runs[SIDE_LASERS[1]]) < 2:
            return walls, wall_keys  # no face traced (the usual tick): nothing to fit
        faces = self.walls()
        if not faces:
            return walls, wall_keys
        extra, keys = omem.walls_through(faces, clearance_m)
        if walls is None or not len(walls):
            return extra, keys
        return np.vstack((walls, extra)), np.concatenate((wall_keys, keys))


#: a remembered obstacle closer to the centre than the body's reach plus this holds the heading, m
YAW_HOLD_MARGIN_M = 0.15


def hold_yaw(gs: np.ndarray, omem, nav: np.ndarray, shield_rows: np.ndarray | None = None) -> bool:
    """Hold the heading reference (guidance ``GS_YAW_HOLD``) while a remembered threat — a point,
    a round obstacle's circle or an unconfirmed return, not the depth prior — lies within the
    body's reach (``omem.config.body_radius_m``: arm and rotor) plus ``YAW_HOLD_MARGIN_M`` of the
    centre: a turn in place there (the alignment to the next leg) would sweep an arm or a rotor
    into it (measured: a rotor hit a pole 0.63 m from the centre that the hover had stopped
    short of). The heading held is the one when the hold began; the shield's retreat moves the
    vehicle clear, and the turn then goes on. Returns whether it holds.

    ``shield_rows``: rows that are a superset of the threats grown by a clearance ≥ 0: when none
    of them comes within the reach, no threat does, and the memory is not asked. The loop gets
    the answer with its shield rows (:func:`shield_input`'s ``near``, at :func:`yaw_hold_reach_m`)
    and sets it with :func:`set_yaw_hold`."""
    reach = yaw_hold_reach_m(omem)
    near = False
    if shield_rows is None or _any_within(shield_rows, nav, reach):
        rows = omem.shield_obstacles(nav[:3], reach, 0.0, prior=False)[0]
        near = _any_within(rows, nav, reach)
    return set_yaw_hold(gs, nav, near)


def yaw_hold_reach_m(omem) -> float:
    """Distance from the centre within which a remembered threat holds the heading, m."""
    return omem.config.body_radius_m + YAW_HOLD_MARGIN_M


def set_yaw_hold(gs: np.ndarray, nav: np.ndarray, near: bool) -> bool:
    """Hold the heading at the current yaw when ``near`` begins a hold, release it otherwise; returns ``near``."""
    if near and gs[GS_YAW_HOLD_ON] == 0.0:
        qw, qx, qy, qz = nav[6], nav[7], nav[8], nav[9]
        gs[GS_YAW_HOLD] = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    gs[GS_YAW_HOLD_ON] = 1.0 if near else 0.0
    return near


def _any_within(rows: np.ndarray, nav: np.ndarray, reach_m: float) -> bool:
    """Whether a disc row (x, y, R) comes within ``reach_m`` of the centre ``nav[:2]``."""
    return bool(any_row_within(rows, float(nav[0]), float(nav[1]), float(reach_m)))
