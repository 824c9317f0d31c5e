"""Obstacle memory in the world frame, with radar target confirmation and the 3-D threat rule.

Beyond the paper. The paper's machine reacts to what the radar sees in one scan; an obstacle that
leaves the field of view is forgotten, and a single spurious return can decide the side of an
avoidance. This memory sits between the sensors and both consumers — the avoidance machine and
the collision shield — and keeps, like ArduPilot's obstacle database (AP_OADatabase: a point per
return, a beam-width radius, merging of nearby points, expiry after a timeout):

- **Tracks**: one per radar track id (or, for returns without an id, per position gate). A track
  is *confirmed* once it has been seen in ``confirm_m`` of the last ``confirm_n`` valid scans at a
  consistent position (nearest return within ``gate_m`` of the previous sighting); a track of
  returns without an id needs one sighting more, within half the gate. Only confirmed
  tracks reach the machine (they may decide a side or be selected as the avoided obstacle) and
  the remembered points. An unconfirmed return is handed to the shield for the current scan only
  (it may slow or stop the vehicle if it is inside the stopping distance, never steer it).
- **Points**: each confirmed target adds its outline (nearest, leftmost, rightmost and
  farthest-forward returns, and the chords between them) placed in the world with the
  navigation estimate, plus a shadow point ``shadow_depth_m`` behind the nearest return along
  its ray (the obstacle's unseen depth); a confirmed laser return (two readings in a row that agree,
  :func:`sprayavoid.sim.shield_input.laser_confirmation`) adds its hit point. A point
  within ``merge_m`` of a point of the same track refreshes it without moving it. A point of the
  laser-only track (``LASER_KEY``) that two laser readings in a row see through is forgotten
  (free-space carving, :meth:`ObstacleMemory.carve_lasers`).
- **Depth prior** (for the shield only): a target wider than ``shadow_depth_m`` is assumed as
  deep as it is seen wide (a square footprint, at most ``prior_depth_max_m``), filled with points
  of kind ``PRIOR`` behind it, so a box met later from a side not seen is not closer than
  remembered. They are dropped where a later look sees through them (inside the target's azimuth
  span, nearer than its nearest return) or sees the surface; the shield leaves them out while the
  machine manoeuvres (``shield_obstacles(prior=False)``), and the machine's views and the
  planning blobs never read them.
  Points carry a radius (half the radar beam width at their range, at least ``min_radius_m``) and
  the time last seen; they expire ``expiry_s`` after that.
- **3-D threat rule**: the radar's elevation grid bounds each obstacle's top from above (its
  highest return plus one row spacing). An obstacle is a threat when that bound reaches above the
  lower of the vehicle body's lowest point and the centre less ``keep_above_m`` (d_s: the safe
  distance is measured from the centre, so a flight over an obstacle keeps it vertically), minus
  ``vertical_margin_m``; below, it is flown over on purpose. The first finite bound decides; after
  that a threat stops being one only ``hysteresis_m`` below the threshold (an obstacle reaching
  the threshold is a threat at once), so the machine cannot flicker between q1 and q0 near that
  height while the altitude (and so the threshold) moves a little, and the hysteresis never eats
  into the vertical margin. A laser return (the lasers sit in the rotor plane) makes its obstacle
  a threat.

Everything is deterministic; the memory holds no clock of its own (times come with the frames).

The thresholds, the track record and the keys are in :mod:`~sprayavoid.avoidance.memory_config`,
the views its consumers read (the machine's frame, the extents, the shield's rows) in the mixin
:mod:`~sprayavoid.avoidance.memory_views`, the compiled array kernels in
:mod:`~sprayavoid.avoidance.memory_kernels`, :mod:`~sprayavoid.avoidance.memory_outline` and
:mod:`~sprayavoid.avoidance.memory_discs`, and the tracks — columns of arrays, a radar scan's
confirmation and the 3-D rule compiled — in :mod:`~sprayavoid.avoidance.memory_tracks`; this
module keeps the updates and re-exports the names of the first two.
"""

from __future__ import annotations

import math

import numpy as np

from ..messages import LaserFrame, RadarFrame
from .memory_config import (  # noqa: F401 (re-exported: the memory's public names)
    _FIRST_ANON_KEY,
    _RECLASSIFY,
    BLOB_FIT_MAX_RADIUS_PER_SPREAD,
    BLOB_REFRESH_SCANS,
    LASER_KEY,
    NEARER_M,
    PROVISIONAL_KEY,
    REFILTER_M,
    ROUND_MAX_RMS_M,
    ROUND_MIN_POINTS,
    MemoryConfig,
    Track,
)
from .memory_kernels import RETURN, insert_points, nearest_row
from .memory_outline import (
    LASER_CARVE_MARGIN_M,
    LASER_CARVE_MAX_SLOPE,
    LASER_CARVE_RADIUS_M,
    carve_beams,
    expire_tick,
)
from .memory_tracks import TABLE_FULL, TrackColumns, classify_tracks, radar_update, target_rows
from .memory_views import MemoryViews, laser_hits


class ObstacleMemory(MemoryViews):
    """World-frame memory of obstacle points (see the module docstring)."""

    #: most tracks remembered (radar ids, anonymous returns, laser returns)
    MAX_TRACKS = 4096

    def __init__(self, config: MemoryConfig | None = None, round_discs: bool = True):
        self.config = config if config is not None else MemoryConfig()
        self.round_discs = round_discs  # the shield also keeps off the circle of round obstacles
        cap = self.config.capacity
        self._tan_half_beam = math.tan(self.config.beam_width_rad / 2.0)  # a point's radius per metre of range
        self.x = np.zeros(cap)
        self.y = np.zeros(cap)
        self.r = np.zeros(cap)
        self.t = np.zeros(cap)
        self.tix = np.zeros(cap, dtype=np.int64)  # track index of each point
        self.surf = np.zeros(cap, dtype=np.int8)  # each point's kind: SHADOW, CHORD or RETURN
        self.n = 0
        # the tracks as arrays (memory_tracks.TrackColumns: index → key, confirmed threat, …), their key → index map
        self.cols = TrackColumns.empty(self.MAX_TRACKS, max(self.config.confirm_n, self.config.confirm_m + 1))
        self._index: dict[int, int] = {}  # track key → track index
        self._scan = 0
        self._next_anon = _FIRST_ANON_KEY
        self._prov = np.zeros((16, 3))
        self.provisional = self._prov[:0]  # unconfirmed returns of the last scan, (K, 3): x, y, radius, m
        self._scan_keys: list = []  # the track key of each target of the last scan (NO_KEY: skipped)
        self._scan_frame: RadarFrame | None = None
        self.version = 0  # bumped whenever the points' geometry or the threat flags change (not their times)
        self._threat_version = 0  # bumped whenever threat flags change
        self._touched = 0  # bumped whenever points are inserted or refreshed, or anything changes
        # classify() need not run again while nothing changed and the altitude stays in this band
        self._classify_band = _RECLASSIFY
        self._rows_cache: dict[tuple[float, float], tuple] = {}  # per (reach, clearance)
        self._combined: dict[bool, tuple] = {}  # shield_obstacles' rows, without and with blobs
        self._blob_cache: tuple | None = None
        self._discs: tuple = ()  # the last (blobs, blob keys, round circles, round keys) of _track_discs
        self._threat_cache: tuple | None = None
        self._radar_threat_cache: tuple | None = None
        # the blob and circle fits per track index, kept while its surface points stay the same
        self._memo_start = np.zeros(self.MAX_TRACKS, dtype=np.int64)
        self._memo_len = np.full(self.MAX_TRACKS, -1, dtype=np.int64)
        self._memo_pts = np.zeros((0, 4))
        self._memo_out = np.zeros((self.MAX_TRACKS, 6))
        #: the machine frame's and the extents' view parameters, ((mount forward, half field of
        #: view, range), (behind, reach)): either view's pass computes the other's columns too
        #: (set by the loop; MemoryViews._views)
        self.view_hints: tuple[tuple[float, float, float], tuple[float, float]] = ((0.0, 0.0, 0.0), (0.0, 0.0))
        self._views_memo: tuple | None = None
        self._views_out = np.empty((self.MAX_TRACKS, 8))  # track_views' rows (read as lists at once)

    # --- updates ---------------------------------------------------------------------------
    def update_radar(self, frame: RadarFrame | None, position_m, heading_rad: float, t_s: float,
                     scan_rows: tuple[np.ndarray, bool] | None = None) -> None:
        """Take one radar scan, placed with the navigation estimate (drone centre, heading).
        ``scan_rows``: the radar kernel's rows of ``frame`` and whether their top bounds hold
        (:meth:`~sprayavoid.sensors.radar.Radar.kernel_rows`), when the frame is the radar's own
        unaltered scan; else its targets are read (:func:`~.memory_tracks.target_rows`)."""
        self.provisional = self._prov[:0]
        self._scan_keys = []
        self._scan_frame = frame
        if frame is None or not frame.valid:
            return
        self._scan += 1
        if not frame.targets:
            return
        cfg, cols = self.config, self.cols
        rows, level = scan_rows if scan_rows is not None else (target_rows(frame), False)
        k = rows.shape[0]
        if k > len(self._prov):
            self._prov = np.zeros((2 * k, 3))
        out_keys = np.empty(k, dtype=np.int64)
        nt0 = len(self._index)
        self.n, nt, self._next_anon, n_threat, n_changed, n_touched, reclassify, n_prov = radar_update(
            rows, scan_rows is not None, level, float(position_m[0]), float(position_m[1]), math.cos(heading_rad),
            math.sin(heading_rad), self._scan, t_s, cfg.confirm_m, cfg.confirm_n, cfg.gate_m, cfg.min_radius_m,
            self._tan_half_beam, cfg.merge_m, cfg.shadow_depth_m, cfg.prior_depth_max_m, PROVISIONAL_KEY,
            self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, *cols[:4], cols.top_hi, cols.last_xy,
            cols.seen, cols.seen_n, nt0, self._next_anon, out_keys, self._prov,
        )
        if nt == TABLE_FULL:
            raise RuntimeError(f"obstacle memory: more than {self.MAX_TRACKS} tracks")
        for i in range(nt0, nt):
            self._index[int(cols.keys[i])] = i
        self._scan_keys = out_keys.tolist()
        self.provisional = self._prov[:n_prov]
        self.version += n_threat + n_changed
        self._threat_version += n_threat
        self._touched += n_touched
        if reclassify:
            self._classify_band = _RECLASSIFY

    def update_lasers(
        self, frame: LaserFrame | None, confirmed: tuple[bool, bool, bool, bool], origins_w: np.ndarray,
        directions_w: np.ndarray, t_s: float,
    ) -> None:
        """Add the confirmed laser returns (S1..S4) as points: origin + reading · direction (world)."""
        cols = self.cols
        for _, hx, hy in laser_hits(frame, confirmed, origins_w, directions_w):
            key = self._nearest_key(hx, hy, 0.5)
            i = self._index.get(key)
            if i is None:
                i = self._new_track(key)
                cols.confirmed[i] = True
            if not cols.laser_seen[i]:
                cols.laser_seen[i] = True
                self._classify_band = _RECLASSIFY
            cols.threat_rule[i] = True
            self._insert(np.array([hx]), np.array([hy]), self.config.min_radius_m, i, t_s)

    def carves(self) -> bool:
        """Whether :meth:`carve_lasers` has anything to do: carving on and a laser-only point remembered."""
        return self.config.carve_lasers and self.n > 0 and LASER_KEY in self._index

    def carve_lasers(self, frame: LaserFrame | None, previous: LaserFrame | None, pose, previous_pose, mounts_b,
                     directions_b) -> None:
        """Free-space carving (beyond the paper; ArduPilot's proximity database likewise drops what
        a new reading contradicts): a point of the laser-only track (``LASER_KEY``: returns no radar
        track was near) that a laser's beam passes within ``LASER_CARVE_RADIUS_M`` of, reading at
        least ``LASER_CARVE_MARGIN_M`` farther (its return, or its maximum range: nothing there), in
        this reading and in the one before, is forgotten — a phantom of false returns is gone once
        the lasers look through it again, instead of holding the vehicle until it expires. Points
        of radar tracks are left to the radar; a tilted beam carves nothing (a point is a
        horizontal position). ``pose``, ``previous_pose``: (navigation estimate, rotation body →
        world) at each reading; ``mounts_b``, ``directions_b``: the lasers' (4, 3) positions and unit
        directions in the body frame. Dropped points leave at the next :meth:`expire`."""
        if not self.carves() or frame is None or previous is None or not (frame.valid and previous.valid):
            return
        carve_beams(
            self.x, self.y, self.t, self.tix, self.n, self._index[LASER_KEY], mounts_b, directions_b, pose[0], pose[1],
            np.array((frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m)), previous_pose[0], previous_pose[1],
            np.array((previous.d1_m, previous.d2_m, previous.d3_m, previous.d4_m)), LASER_CARVE_MARGIN_M,
            LASER_CARVE_MAX_SLOPE, LASER_CARVE_RADIUS_M,
        )

    def expire(self, t_s: float, position_m=None) -> None:
        """Forget points not seen for ``expiry_s`` (and, with the vehicle's ``position_m``, the
        depth prior within ``body_radius_m`` of it: where the vehicle flies is free space)."""
        if self.n == 0:
            return
        cfg = self.config
        if position_m is not None and cfg.body_radius_m > 0.0:
            px, py, radius = float(position_m[0]), float(position_m[1]), cfg.body_radius_m
        else:
            px = py = radius = 0.0  # no prior cleared
        m = expire_tick(self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, px, py, radius, t_s - cfg.expiry_s)
        if m != self.n:
            self.n = m
            self.version += 1

    def classify(self, altitude_m: float) -> None:
        """Apply the 3-D threat rule for a vehicle whose centre flies at ``altitude_m`` (the
        caller passes the lower of the current and the planned altitude, so a climb's overshoot
        cannot let an obstacle pass as low)."""
        lo, hi = self._classify_band
        if lo < altitude_m < hi:
            return  # no track's answer can change (no new bound, no new track, altitude in band)
        cfg, cols = self.config, self.cols
        depth = max(cfg.body_bottom_m, cfg.keep_above_m) + cfg.vertical_margin_m
        lo, hi, changed = classify_tracks(len(self._index), altitude_m, depth, cfg.hysteresis_m, cols.confirmed,
                                          cols.threat_rule, cols.laser_seen, cols.classified, cols.top_hi, cols.threat)
        self.version += changed
        self._threat_version += changed
        self._classify_band = (lo, hi)

    # --- internals -------------------------------------------------------------------------
    def _new_track(self, key: int) -> int:
        """File a new track of ``key`` (the defaults of :meth:`TrackColumns.empty`); its index."""
        i = len(self._index)
        if i >= self.MAX_TRACKS:
            raise RuntimeError(f"obstacle memory: more than {self.MAX_TRACKS} tracks")
        self._classify_band = _RECLASSIFY
        self._index[key] = i
        self.cols.keys[i] = key
        return i

    def _set_threat(self, i: int) -> None:
        cols = self.cols
        flag = bool(cols.confirmed[i] and cols.threat_rule[i])
        if bool(cols.threat[i]) != flag:
            cols.threat[i] = flag
            self.version += 1
            self._threat_version += 1

    def track(self, key: int) -> Track:
        """What the memory knows of the track ``key`` (a snapshot, :class:`Track`)."""
        i, c = self._index[key], self.cols
        n = int(c.seen_n[i])
        return Track(key, c.seen[i, :n].tolist(), (float(c.last_xy[i, 0]), float(c.last_xy[i, 1])), bool(c.confirmed[i]),
                     float(c.top_hi[i]), bool(c.threat_rule[i]), bool(c.laser_seen[i]), bool(c.classified[i]), i)

    def _nearest_key(self, x: float, y: float, within_m: float) -> int:
        i, d = nearest_row(self.x, self.y, self.r, self.n, x, y)
        if i >= 0 and d <= within_m:
            return int(self.cols.keys[self.tix[i]])
        return LASER_KEY

    def _insert(
        self, xs: np.ndarray, ys: np.ndarray, r: float, ti: int, t_s: float, surface: np.ndarray | None = None
    ) -> None:
        """Merge points of the track of index ``ti`` (``surface``: their kinds, ``SHADOW`` / ``CHORD``
        / ``RETURN``; all returns by default)."""
        self._set_threat(ti)
        if surface is None:
            surface = np.full(len(xs), RETURN, dtype=np.int8)
        self.n, changed = insert_points(
            self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, np.ascontiguousarray(xs, dtype=np.float64),
            np.ascontiguousarray(ys, dtype=np.float64), r, ti, t_s, self.config.merge_m, surface,
        )
        self.version += changed
        self._touched += 1
