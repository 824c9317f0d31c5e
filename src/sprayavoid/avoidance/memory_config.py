"""Thresholds, track records and keys of the obstacle memory (:mod:`sprayavoid.avoidance.memory`).

:class:`MemoryConfig` holds the memory's thresholds (confirmation, gates, merging, expiry, the 3-D
threat rule), :class:`Track` what the memory knows of one obstacle, and the module constants the
track keys and the cadence of the shield's and the join planner's rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class MemoryConfig:
    """Thresholds of the obstacle memory (SI units).

    Attributes
    ----------
    confirm_m, confirm_n: a radar track is confirmed when seen in M of the last N valid scans
    gate_m: largest jump of a track's nearest return between sightings, m
    merge_m: points of one track closer than this are merged, m
    expiry_s: a point not seen for this long is forgotten, s
    min_radius_m: smallest point radius, m
    beam_width_rad: the radar's angular resolution (point radius = range · tan(width / 2)), rad
    body_bottom_m: depth of the vehicle body's lowest point below the drone centre, m
    vertical_margin_m: an obstacle is a threat when its top may reach above body bottom − this
        (or above the centre − ``keep_above_m`` − this, whichever is lower), m
    keep_above_m: the least distance from the drone centre down to the top of an obstacle flown
        over (the safe distance d_s, which is measured from the centre: a flight over an obstacle
        keeps it vertically as a pass keeps it sideways); 0: the body bottom alone decides, m
    hysteresis_m: a threat stops being one only below the threshold by this much, m (a non-threat
        becomes one as soon as its bound reaches the threshold)
    shadow_depth_m: the nearest return also remembers a point this far behind it along its ray
        (the obstacle's unseen depth) — the least depth assumed, m
    prior_depth_max_m: a target is assumed as deep as it is seen wide, up to this depth: shadow
        points fill that footprint behind it for the shield (a box met later from its unseen side
        is not closer than remembered) until a later look sees through them; the machine's
        extents and the planning blobs keep to what was seen; ≤ ``shadow_depth_m``: the single
        shadow point only, m
    body_radius_m: horizontal reach of the vehicle body from its centre, m: depth-prior points
        within it of the vehicle are dropped (the vehicle is there: free space); 0 keeps them
    capacity: most points remembered (the oldest are dropped first)
    carve_lasers: forget a point of the laser-only track (``LASER_KEY``) that two laser readings in
        a row see through (:meth:`~sprayavoid.avoidance.memory.ObstacleMemory.carve_lasers`)
    """

    confirm_m: int = 2
    confirm_n: int = 3
    gate_m: float = 1.0
    merge_m: float = 0.3
    expiry_s: float = 600.0
    min_radius_m: float = 0.05
    beam_width_rad: float = math.radians(1.0)
    body_bottom_m: float = 0.5
    vertical_margin_m: float = 0.25
    keep_above_m: float = 0.0
    hysteresis_m: float = 0.1
    shadow_depth_m: float = 0.3
    prior_depth_max_m: float = 2.0
    body_radius_m: float = 0.0
    capacity: int = 4096
    carve_lasers: bool = True

    def __post_init__(self) -> None:
        if not (1 <= self.confirm_m <= self.confirm_n):
            raise ValueError(f"need 1 ≤ confirm_m ≤ confirm_n, got {self.confirm_m} of {self.confirm_n}")


@dataclass
class Track:
    """One remembered obstacle as the sensors know it: a snapshot of its row of the memory's track
    columns (:class:`~sprayavoid.avoidance.memory_tracks.TrackColumns`), made by
    :meth:`ObstacleMemory.track <sprayavoid.avoidance.memory.ObstacleMemory.track>` and
    :meth:`~sprayavoid.avoidance.memory_views.MemoryViews.flown_over`; the memory itself keeps the columns.

    Attributes
    ----------
    key: the radar track id (≥ 0), or a negative key for returns without an id
    seen: indices of the valid scans it was seen in (the last ``confirm_n`` at most; once
        confirmed, the last only)
    last_xy: world position of its last nearest return, m
    confirmed: passed the M-of-N test (stays confirmed)
    top_hi_m: tightest upper bound on its top height seen so far, m (inf: unknown)
    threat: the 3-D threat rule's current answer (with hysteresis)
    laser_seen: a laser in the rotor plane has returned from it
    classified: the rule has had a finite bound on its top (until then it is a threat)
    index: its row in the memory's track columns
    """

    key: int
    seen: list[int] = field(default_factory=list)
    last_xy: tuple[float, float] = (math.nan, math.nan)
    confirmed: bool = False
    top_hi_m: float = math.inf
    threat: bool = True
    laser_seen: bool = False
    classified: bool = False
    index: int = -1


#: track key of laser returns that match no radar track
LASER_KEY = -1
#: key of the shield rows that come from unconfirmed returns of the last scan
PROVISIONAL_KEY = -2
#: radius of the disc that stands for a side laser's wall (:meth:`~.memory_views.MemoryViews.side_walls`),
#: m: over ±3 m along the face its edge stays within 4.5 mm of the flat wall
WALL_RADIUS_M = 1000.0
#: the shield's rows are re-selected when the vehicle has moved this far, m
REFILTER_M = 5.0
#: the planning blobs are recomputed at most every this many radar scans
BLOB_REFRESH_SCANS = 5
#: a remembered point nearer than a scan's nearest return by this much replaces it for the machine, m
NEARER_M = 0.05
_FIRST_ANON_KEY = -3
#: an empty altitude band: the next classify() runs in full
_RECLASSIFY = (math.inf, -math.inf)


#: a circle fitted to a track's points is used for its blob only when its radius is at most this
#: multiple of the points' spread (points on a flat face fit a huge circle: the centroid disc then)
BLOB_FIT_MAX_RADIUS_PER_SPREAD = 0.75
#: a track's radar returns count as an arc of a circle (a pole, a tree) when at least this many
#: lie on it within this RMS distance, m (exact for a cylinder; noisy returns are refused)
ROUND_MIN_POINTS = 6
ROUND_MAX_RMS_M = 0.03
