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
  its ray (the obstacle's unseen depth); a confirmed laser return adds its hit point. A point within
  ``merge_m`` of a point of the same track refreshes it without moving it.
  Points carry a radius (half the radar beam width at their range, at least ``min_radius_m``) and
  the time last seen; they expire ``expiry_s`` after that.
- **3-D threat rule**: the radar's elevation grid bounds each obstacle's top from above (its
  highest return plus one row spacing). An obstacle is a threat when that bound reaches above
  the vehicle body's lowest point minus ``vertical_margin_m``; below, it is flown over on
  purpose. The first finite bound decides; after that a threat stops being one only
  ``hysteresis_m`` below the threshold (an obstacle reaching the threshold is a threat at once),
  so the machine cannot flicker between q1 and q0 near that height while the altitude (and so
  the threshold) moves a little, and the hysteresis never eats into the vertical margin. A
  laser return (the lasers sit in the rotor plane) makes its obstacle a threat.

Everything is deterministic; the memory holds no clock of its own (times come with the frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.shield import rows_within
from ..messages import LaserFrame, RadarFrame, RadarTarget, RememberedObstacle
from .memory_kernels import (
    RETURN,
    blob_rows,
    expire_points,
    insert_outline,
    insert_points,
    nearest_row,
    round_rows,
    shield_rows,
    track_views,
)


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
    vertical_margin_m: an obstacle is a threat when its top may reach above body bottom − this, m
    hysteresis_m: a threat stops being one only below the threshold by this much, m (a non-threat
        becomes one as soon as its bound reaches the threshold)
    shadow_depth_m: the nearest return also remembers a point this far behind it along its ray
        (the obstacle's unseen depth), m
    capacity: most points remembered (the oldest are dropped first)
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
    hysteresis_m: float = 0.1
    shadow_depth_m: float = 0.3
    capacity: int = 4096

    def __post_init__(self) -> None:
        if not (1 <= self.confirm_m <= self.confirm_n):
            raise ValueError(f"need 1 ≤ confirm_m ≤ confirm_n, got {self.confirm_m} of {self.confirm_n}")


@dataclass
class Track:
    """One remembered obstacle as the sensors know it.

    Attributes
    ----------
    key: the radar track id (≥ 0), or a negative key for returns without an id
    seen: indices of the valid scans it was seen in (the last ``confirm_n`` at most)
    last_xy: world position of its last nearest return, m
    confirmed: passed the M-of-N test (stays confirmed)
    top_hi_m: tightest upper bound on its top height seen so far, m (inf: unknown)
    threat: the 3-D threat rule's current answer (with hysteresis)
    laser_seen: a laser in the rotor plane has returned from it
    classified: the rule has had a finite bound on its top (until then it is a threat)
    """

    key: int
    seen: list[int] = field(default_factory=list)
    last_xy: tuple[float, float] = (math.nan, math.nan)
    confirmed: bool = False
    top_hi_m: float = math.inf
    threat: bool = True
    laser_seen: bool = False
    classified: bool = False


#: track key of laser returns that match no radar track
LASER_KEY = -1
#: key of the shield rows that come from unconfirmed returns of the last scan
PROVISIONAL_KEY = -2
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


class ObstacleMemory:
    """World-frame memory of obstacle points (see the module docstring)."""

    #: most tracks remembered (radar ids, anonymous returns, laser returns)
    MAX_TRACKS = 4096

    def __init__(self, config: MemoryConfig | None = None, round_discs: bool = True):
        self.config = config if config is not None else MemoryConfig()
        self.round_discs = round_discs  # the shield also keeps off the circle of round obstacles
        cap = self.config.capacity
        self.x = np.zeros(cap)
        self.y = np.zeros(cap)
        self.r = np.zeros(cap)
        self.t = np.zeros(cap)
        self.tix = np.zeros(cap, dtype=np.int64)  # track index of each point
        self.surf = np.zeros(cap, dtype=np.int8)  # each point's kind: SHADOW, CHORD or RETURN
        self.n = 0
        self.tracks: dict[int, Track] = {}
        self._index: dict[int, int] = {}  # track key → track index
        self._keys = np.zeros(self.MAX_TRACKS, dtype=np.int64)  # track index → key
        self._threat = np.zeros(self.MAX_TRACKS, dtype=np.bool_)  # track index → confirmed threat
        self._scan = 0
        self._next_anon = _FIRST_ANON_KEY
        self.provisional: list[tuple[float, float, float]] = []  # unconfirmed returns of the last scan
        self._scan_keys: dict[int, int] = {}  # id(target) → track key, for the last scan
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

    # --- updates ---------------------------------------------------------------------------
    def update_radar(self, frame: RadarFrame | None, position_m, heading_rad: float, t_s: float) -> None:
        """Take one radar scan, placed with the navigation estimate (drone centre, heading)."""
        self.provisional = []
        self._scan_keys = {}
        self._scan_frame = frame
        if frame is None or not frame.valid:
            return
        cfg = self.config
        self._scan += 1
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        px, py = float(position_m[0]), float(position_m[1])
        for tg in frame.targets:
            if not (math.isfinite(tg.range_m) and math.isfinite(tg.forward_m) and math.isfinite(tg.lateral_m)):
                continue
            outline = tg.outline_m or ((tg.forward_m, tg.lateral_m),)
            f0, l0 = outline[0]
            wx, wy = px + f0 * c - l0 * s, py + f0 * s + l0 * c
            track = self._track_for(tg.track_id, wx, wy)
            self._scan_keys[id(tg)] = track.key
            # a return without a radar track id confirms only with one more sighting in a gate half
            # as wide (anything spurious, a false echo, is far less likely to repeat in place)
            anon = track.key < PROVISIONAL_KEY
            gate = cfg.gate_m / 2.0 if anon else cfg.gate_m
            need = cfg.confirm_m + 1 if anon else cfg.confirm_m
            jumped = track.seen and math.hypot(wx - track.last_xy[0], wy - track.last_xy[1]) > gate
            if jumped and not track.confirmed:
                track.seen = []  # inconsistent position: the count starts again
            track.seen = [i for i in track.seen if i > self._scan - max(cfg.confirm_n, need)] + [self._scan]
            track.last_xy = (wx, wy)
            if tg.top_m < track.top_hi_m:
                track.top_hi_m = tg.top_m
                self._classify_band = _RECLASSIFY
            if not track.confirmed and len(track.seen) >= need:
                track.confirmed = True
                self._classify_band = _RECLASSIFY
            radius = max(cfg.min_radius_m, tg.range_m * math.tan(cfg.beam_width_rad / 2.0))
            if not track.confirmed:
                self.provisional.append((wx, wy, radius))
                continue
            # the outline, the chords between its returns and a shadow point behind the nearest one
            self._set_threat(track)
            self.n, changed = insert_outline(
                self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, np.array(outline, dtype=np.float64),
                px, py, c, s, radius, self._index[track.key], t_s, cfg.merge_m, cfg.shadow_depth_m,
            )
            self.version += changed
            self._touched += 1

    def update_lasers(
        self, frame: LaserFrame | None, confirmed: tuple[bool, bool, bool, bool], origins_w: np.ndarray,
        directions_w: np.ndarray, t_s: float,
    ) -> None:
        """Add the confirmed laser returns (S1..S4) as points: origin + reading · direction (world)."""
        if frame is None or not frame.valid:
            return
        readings = (frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m)
        for i in range(4):
            d = readings[i]
            if not confirmed[i] or not (math.isfinite(d) and 0.0 <= d < frame.max_range_m):
                continue
            hx = float(origins_w[i, 0] + d * directions_w[i, 0])
            hy = float(origins_w[i, 1] + d * directions_w[i, 1])
            key = self._nearest_key(hx, hy, 0.5)
            track = self.tracks.get(key)
            if track is None:
                track = self._new_track(key)
                track.confirmed = True
            if not track.laser_seen:
                track.laser_seen = True
                self._classify_band = _RECLASSIFY
            if not track.threat:
                track.threat = True
            self._set_threat(track)
            self._insert(np.array([hx]), np.array([hy]), self.config.min_radius_m, track, t_s)

    def expire(self, t_s: float) -> None:
        """Forget points not seen for ``expiry_s``."""
        if self.n == 0:
            return
        m = expire_points(self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, t_s - self.config.expiry_s)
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
        cfg = self.config
        depth = cfg.body_bottom_m + cfg.vertical_margin_m
        threshold = altitude_m - depth
        lo, hi = -math.inf, math.inf
        for track in self.tracks.values():
            if not track.laser_seen:
                top = track.top_hi_m
                if not track.classified:
                    # the first bound on the top decides alone; the hysteresis then keeps the answer
                    # while the vehicle's altitude (and so the threshold) moves a little
                    if math.isfinite(top):
                        track.threat = top >= threshold
                        track.classified = True
                else:
                    # a threat stops being one only clearly below the threshold; anything reaching
                    # it is one at once (the hysteresis never eats into the vertical margin)
                    track.threat = top >= threshold - (cfg.hysteresis_m if track.threat else 0.0)
                if track.classified:
                    # the answer holds while the altitude stays on its side of the hysteresis edge
                    if track.threat:
                        hi = min(hi, top + depth + cfg.hysteresis_m)
                    else:
                        lo = max(lo, top + depth)
            self._set_threat(track)
        self._classify_band = (lo + 1e-9, hi - 1e-9)

    # --- views -----------------------------------------------------------------------------
    def threat_keys(self) -> set[int]:
        """Keys of the confirmed threat tracks (cached per memory version)."""
        cache = self._threat_cache
        if cache is None or cache[0] != self._threat_version:
            keys = {int(self._keys[i]) for i in np.flatnonzero(self._threat[: len(self._index)])}
            self._threat_cache = cache = (self._threat_version, keys)
        return cache[1]

    def flown_over(self) -> list[Track]:
        """Confirmed tracks judged lower than the body (flown over on purpose)."""
        return [tr for tr in self.tracks.values() if tr.confirmed and not tr.threat]

    def shield_obstacles(
        self, position_m, reach_m: float, clearance_m: float, blobs: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """The discs the shield must keep ``clearance_m`` from: (K, 3) rows (x, y, radius +
        clearance) within ``reach_m`` of the vehicle, threats only — every remembered point; the
        circle of each round obstacle (unless ``round_discs`` is off): a pole or tree seen from one
        side, whose radar returns lie on one (:func:`~.memory_kernels.round_rows`), stands for
        the whole obstacle, its unseen side included; with ``blobs`` also one disc per obstacle
        over its points (:func:`~.memory_kernels.blob_rows`: centred on their centroid, reaching
        the farthest of them, or the circle fitted to them when they lie on an arc — for a round
        or squat obstacle it covers the side not yet seen, a tree seen from one line and passed on
        the next; the join planner keeps off those); and the last scan's unconfirmed returns. And
        their track keys (K,) (``PROVISIONAL_KEY`` for unconfirmed ones). Circles and blobs are
        recomputed when the memory changed, at most every ``BLOB_REFRESH_SCANS`` radar scans.

        The rows are kept between calls while the memory is unchanged and the vehicle within
        ``REFILTER_M`` of where they were selected: they are selected within reach +
        ``REFILTER_M``, so the rows returned may reach a little farther than ``reach_m`` (callers
        that need an exact reach filter them, :func:`~sprayavoid.control.shield.rows_within`)."""
        px, py = float(position_m[0]), float(position_m[1])
        cache = self._rows_cache.get((reach_m, clearance_m))
        if cache is None or cache[0] != self.version or math.hypot(px - cache[2], py - cache[3]) > REFILTER_M:
            rows, idx = shield_rows(
                self.x, self.y, self.r, self.tix, self.n, self._threat, px, py, reach_m + REFILTER_M, clearance_m
            )
            cache = self._rows_cache[(reach_m, clearance_m)] = (self.version, None, px, py, rows, self._keys[idx])
        rows, keys = cache[4], cache[5]
        # the points, the round circles (and with ``blobs`` the blobs), all selected around where
        # the point rows were (reach + REFILTER_M), kept while none of them changes
        discs = self._track_discs(self.threat_keys()) if (self.round_discs or blobs) else None
        both = self._combined.get(blobs)
        if both is None or both[0] is not cache or both[1] is not discs:
            extra = [(discs[2], discs[3])] if self.round_discs else []
            if blobs:
                extra.append((discs[0], discs[1]))
            for e_rows, e_keys in extra:
                e_rows, e_keys = rows_within(e_rows, e_keys, cache[2], cache[3], reach_m + REFILTER_M)
                if len(e_rows):
                    rows = np.vstack((rows, e_rows + np.array([0.0, 0.0, clearance_m])))
                    keys = np.concatenate((keys, e_keys))
            both = self._combined[blobs] = (cache, discs, np.ascontiguousarray(rows, dtype=np.float64), keys)
        rows, keys = both[2], both[3]
        if self.provisional:
            prov = np.array([(x, y, r + clearance_m) for x, y, r in self.provisional])
            rows = np.ascontiguousarray(np.vstack((rows, prov)))
            keys = np.concatenate((keys, np.full(len(prov), PROVISIONAL_KEY, dtype=np.int64)))
        return rows, keys

    def _track_discs(self, keys: set[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Planning blobs and round circles of the threat tracks with a radar id (cached)."""
        cache = self._blob_cache
        touched = self.version + self._touched
        if cache is None or (cache[0] != touched and self._scan - cache[5] >= BLOB_REFRESH_SCANS):
            ids = np.array(sorted(k for k in keys if k >= 0), dtype=np.int64)
            tix = np.array([self._index[int(k)] for k in ids], dtype=np.int64)
            blobs = blob_rows(self.x, self.y, self.r, self.tix, self.surf, self.n, tix, BLOB_FIT_MAX_RADIUS_PER_SPREAD)
            ok = np.isfinite(blobs[:, 2])
            rounds = round_rows(self.x, self.y, self.r, self.tix, self.surf, self.n, tix, ROUND_MAX_RMS_M,
                                ROUND_MIN_POINTS)
            fit = np.isfinite(rounds[:, 2])
            self._blob_cache = cache = (touched, blobs[ok], ids[ok], rounds[fit], ids[fit], self._scan)
            self._discs = (cache[1], cache[2], cache[3], cache[4])
        return self._discs

    def _views(self, position_m, heading_rad: float, mount_forward_m: float, half_fov_rad: float, range_m: float,
               behind_m: float, reach_m: float) -> np.ndarray:
        return track_views(
            self.x, self.y, self.tix, self.n, len(self._index), float(position_m[0]), float(position_m[1]),
            math.cos(heading_rad), math.sin(heading_rad), mount_forward_m, half_fov_rad, range_m, behind_m, reach_m,
        )

    def machine_frame(
        self, frame: RadarFrame | None, position_m, heading_rad: float, mount_forward_m: float,
        half_fov_rad: float, range_m: float,
    ) -> RadarFrame | None:
        """The radar frame the avoidance machine sees: this scan's confirmed threat targets (with
        the remembered extent as ``far_forward_m``), plus remembered threats this scan does not
        contain whose points lie in the radar's horizontal field of view (a low obstacle below
        the vertical field of view, a thin pole between two rays, a dropout of one target)."""
        if frame is None or not frame.valid:
            return frame
        threat = self.threat_keys()
        if not threat:
            return RadarFrame(frame.t_s, (), frame.valid)
        views = self._views(position_m, heading_rad, mount_forward_m, half_fov_rad, range_m, 0.0, 0.0)
        out: list[RadarTarget] = []
        seen: set[int] = set()
        for tg in frame.targets:
            key = self._key_of(tg)
            if key is None or key not in threat:
                continue
            seen.add(key)
            v = views[self._index[key]]
            far = v[0]
            ff = tg.far_forward_m if math.isfinite(tg.far_forward_m) else tg.forward_m
            ff = max(ff, far) if math.isfinite(far) else ff
            d0, phi, f, lat, lat_min = tg.range_m, tg.azimuth_rad, tg.forward_m, tg.lateral_m, tg.min_abs_lateral_m
            if math.isfinite(v[5]) and v[5] < d0 - NEARER_M:
                # the memory knows a nearer part than this scan's nearest return (a low canopy whose
                # near face is below the field of view while the rays still hit its top farther on)
                d0, phi = float(v[5]), float(v[6])
                lat, f, lat_min = d0 * math.sin(phi), d0 * math.cos(phi), min(lat_min, float(v[7]))
            out.append(RadarTarget(d0, phi, lat, f, lat_min, tg.track_id, tg.outline_m, tg.top_m, ff))
        for key in threat - seen:
            v = views[self._index[key]]
            if not math.isfinite(v[5]):
                continue
            d0, phi = float(v[5]), float(v[6])
            out.append(RadarTarget(
                d0, phi, d0 * math.sin(phi), d0 * math.cos(phi), float(v[7]),
                key if key >= 0 else -1, (), self.tracks[key].top_hi_m, float(v[0]),
            ))  # fmt: skip
        out.sort(key=lambda tg: tg.range_m)
        return RadarFrame(frame.t_s, tuple(out), frame.valid)

    def extents(self, position_m, heading_rad: float, behind_m: float, reach_m: float) -> tuple[RememberedObstacle, ...]:
        """Heading-frame extents of the remembered threat tracks with a radar id, over their
        points from ``behind_m`` behind the drone centre to ``reach_m`` ahead (and within
        ``reach_m`` sideways); the points lie on the surface, so their centres are the extent."""
        if self.n == 0:
            return ()
        views = self._views(position_m, heading_rad, 0.0, 0.0, 0.0, behind_m, reach_m)
        out = []
        for key in sorted(self.threat_keys()):
            if key < 0:
                continue
            v = views[self._index[key]]
            if math.isfinite(v[1]):
                out.append(RememberedObstacle(key, float(v[1]), float(v[2]), float(v[3]), float(v[4])))
        return tuple(out)

    # --- internals -------------------------------------------------------------------------
    def _key_of(self, tg: RadarTarget) -> int | None:
        """The track a target of the last scan was filed under (None: not from that scan)."""
        return self._scan_keys.get(id(tg))

    def _new_track(self, key: int) -> Track:
        if len(self._index) >= self.MAX_TRACKS:
            raise RuntimeError(f"obstacle memory: more than {self.MAX_TRACKS} tracks")
        tr = self.tracks[key] = Track(key)
        self._classify_band = _RECLASSIFY
        i = self._index[key] = len(self._index)
        self._keys[i] = key
        return tr

    def _set_threat(self, track: Track) -> None:
        i = self._index[track.key]
        flag = track.confirmed and track.threat
        if self._threat[i] != flag:
            self._threat[i] = flag
            self.version += 1
            self._threat_version += 1

    def _track_for(self, track_id: int, wx: float, wy: float) -> Track:
        if track_id >= 0:
            tr = self.tracks.get(track_id)
            return tr if tr is not None else self._new_track(track_id)
        best, best_d = None, self.config.gate_m / 2.0
        for key, tr in self.tracks.items():
            if key < PROVISIONAL_KEY and tr.seen and tr.seen[-1] < self._scan:
                d = math.hypot(wx - tr.last_xy[0], wy - tr.last_xy[1])
                if d <= best_d:
                    best, best_d = tr, d
        if best is None:
            best = self._new_track(self._next_anon)
            self._next_anon -= 1
        return best

    def _nearest_key(self, x: float, y: float, within_m: float) -> int:
        i, d = nearest_row(self.x, self.y, self.r, self.n, x, y)
        if i >= 0 and d <= within_m:
            return int(self._keys[self.tix[i]])
        return LASER_KEY

    def _insert(
        self, xs: np.ndarray, ys: np.ndarray, r: float, track: Track, t_s: float, surface: np.ndarray | None = None
    ) -> None:
        """Merge points of ``track`` (``surface``: their kinds, ``SHADOW`` / ``CHORD`` / ``RETURN``;
        all returns by default)."""
        self._set_threat(track)
        if surface is None:
            surface = np.full(len(xs), RETURN, dtype=np.int8)
        self.n, changed = insert_points(
            self.x, self.y, self.r, self.t, self.tix, self.surf, self.n, np.ascontiguousarray(xs, dtype=np.float64),
            np.ascontiguousarray(ys, dtype=np.float64), r, self._index[track.key], t_s, self.config.merge_m, surface,
        )
        self.version += changed
        self._touched += 1
