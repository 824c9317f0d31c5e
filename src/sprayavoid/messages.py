"""Per-step messages between the parts of the system (STYLE: frozen dataclasses, SI units).

Frames follow docs/method.md §1: world ENU, body FLU, heading frame = x along the heading, y to the
left. Azimuths and lateral offsets are positive to the left. These are the boundary between
parts; the compiled physics loop works on flat arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from operator import attrgetter

from .frozen import fast_init

#: a target's range (the key of :meth:`RadarFrame.nearest`)
_RANGE = attrgetter("range_m")


@fast_init
@dataclass(frozen=True)
class RadarTarget:
    """One obstacle seen by the radar S0: its nearest return (Eqs 20–21).

    Attributes
    ----------
    range_m: d0, distance of the nearest return from the radar, m
    azimuth_rad: φ of that return in the sensor frame, positive to the left, rad
    lateral_m: d_b = d0 sin φ, positive when the obstacle is on the left, m
    forward_m: d_c = d0 cos φ, m
    min_abs_lateral_m: smallest |lateral offset| over all of this obstacle's returns, measured
        from the vehicle's centre line (for the threat corridor, docs/method.md §6.2), m
    track_id: the radar's track identifier for this obstacle (mmWave radars report tracked
        targets; the simulated radar associates returns per obstacle). The avoidance machine may
        use it only to associate targets between scans, never as ground truth.
    outline_m: the target's returns that outline it, in the heading frame relative to the drone
        centre, (forward, lateral) pairs, m: nearest, leftmost, rightmost and farthest-forward
        return (empty when unknown). The obstacle memory places these in the world.
    top_m: estimated top height above ground, m: an upper bound from the highest return and the
        radar's elevation spacing (inf: the top is above the field of view or unknown)
    far_forward_m: the largest forward coordinate of the obstacle known so far (its returns, and
        what the obstacle memory remembers of it), heading frame from the drone centre, m (NaN:
        unknown; the machine then uses ``forward_m``)
    """

    range_m: float
    azimuth_rad: float
    lateral_m: float
    forward_m: float
    min_abs_lateral_m: float
    track_id: int = -1
    outline_m: tuple[tuple[float, float], ...] = ()
    top_m: float = math.inf
    far_forward_m: float = math.nan


@fast_init
@dataclass(frozen=True)
class RadarFrame:
    """One radar scan. ``valid`` is False when the sensor delivered no data (dropout/fault)."""

    t_s: float
    targets: tuple[RadarTarget, ...] = ()
    valid: bool = True

    @property
    def nothing_seen(self) -> bool:
        return len(self.targets) == 0

    def nearest(self) -> RadarTarget | None:
        t = self.targets
        return (t[0] if len(t) == 1 else min(t, key=_RANGE)) if t else None


@fast_init
@dataclass(frozen=True)
class LaserFrame:
    """Readings of the four lasers S1..S4, m. A laser with no return reads exactly ``max_range_m``.

    S1 front-left facing forward, S2 back-left facing left, S3 front-right facing forward,
    S4 back-right facing right (docs/method.md §4).
    """

    t_s: float
    d1_m: float
    d2_m: float
    d3_m: float
    d4_m: float
    max_range_m: float
    valid: bool = True

    def is_max(self, index: int) -> bool:
        """True when laser S<index> (1..4) has no return."""
        return self.reading(index) >= self.max_range_m

    def reading(self, index: int) -> float:
        return (self.d1_m, self.d2_m, self.d3_m, self.d4_m)[index - 1]

    def hits(self) -> tuple[bool, bool, bool, bool]:
        """Which of S1..S4 returned (a finite reading in [0, max)); none when the frame is invalid."""
        mx = self.max_range_m
        if not self.valid:
            return (False, False, False, False)
        d1, d2, d3, d4 = self.d1_m, self.d2_m, self.d3_m, self.d4_m  # (a NaN reading fails both comparisons)
        return (0.0 <= d1 < mx, 0.0 <= d2 < mx, 0.0 <= d3 < mx, 0.0 <= d4 < mx)


@fast_init
@dataclass(frozen=True)
class RememberedObstacle:
    """What the obstacle memory knows of one radar track, in the heading frame relative to the
    drone centre (x forward along the leg, y left), over its remembered points not yet behind
    the vehicle by more than an arm length (beyond the paper).

    Attributes
    ----------
    track_id: the radar's track id (as in :attr:`RadarTarget.track_id`)
    forward_min_m, forward_max_m: nearest and farthest remembered extent along the leg, m
    lateral_min_m, lateral_max_m: rightmost and leftmost remembered extent (positive left), m
    """

    track_id: int
    forward_min_m: float
    forward_max_m: float
    lateral_min_m: float
    lateral_max_m: float


@fast_init
@dataclass(frozen=True)
class Perception:
    """Everything the avoidance machine sees at one tick.

    Attributes
    ----------
    t_s: time of this tick, s
    radar: latest radar frame
    lasers: latest laser frame
    speed_along_mps: the vehicle's estimated speed along the leg (heading frame x), m/s
    liquid_level: P_LQ ∈ [0, 1] as the vehicle knows it
    mission_speed_mps: v_D, the current mission speed, m/s
    cross_track_m: signed cross-track error from the leg line, positive left, m
        (used by the ``position`` recovery mode)
    speed_lateral_mps: the vehicle's estimated lateral speed (heading frame y, positive left),
        m/s; NaN when unknown (used by the steady-sidestep rule)
    remembered: the obstacle memory's extents of the obstacles near the vehicle (empty without
        a memory: the strict paper machine)
    shield_held_s: how long the collision shield has been limiting the machine's command while
        the vehicle stands nearly still, s (0: not held)
    """

    t_s: float
    radar: RadarFrame
    lasers: LaserFrame
    speed_along_mps: float
    liquid_level: float
    mission_speed_mps: float
    cross_track_m: float = 0.0
    speed_lateral_mps: float = math.nan
    remembered: tuple[RememberedObstacle, ...] = ()
    shield_held_s: float = 0.0


@fast_init
@dataclass(frozen=True)
class VelocityCommand:
    """Horizontal velocity command in the heading frame: x along heading, y left, m/s."""

    forward_mps: float
    lateral_mps: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.forward_mps) and math.isfinite(self.lateral_mps)):
            raise ValueError("velocity command must be finite")


@fast_init
@dataclass(frozen=True)
class Decision:
    """Output of one avoidance step.

    ``command`` is ``None`` when the mission guidance is in charge (state q0).
    ``transition`` is the name of the transition taken at this step, if any.
    """

    state: str
    command: VelocityCommand | None
    transition: str | None = None
    events: tuple[str, ...] = field(default_factory=tuple)
