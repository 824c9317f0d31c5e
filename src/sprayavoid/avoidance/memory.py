"""Obstacle memory in the world frame, with radar target confirmation and the 3-D threat rule.

Beyond the paper. The paper's machine reacts to what the radar sees in one scan; an obstacle that
leaves the field of view is forgotten, and a single spurious return can decide the side of an
avoidance. This memory sits between the sensors and both consumers — the avoidance machine and
the collision shield — and keeps, like ArduPilot's obstacle database (AP_OADatabase: a point per
return, a beam-width radius, merging of nearby points, expiry after a timeout):

- **Tracks**: one per radar track id (or, for returns without an id, per position gate). A track
  is *confirmed* once it has been seen in ``confirm_m`` of the last ``confirm_n`` valid scans at a
  consistent position (nearest return within ``gate_m`` of the previous sighting). Only confirmed
  tracks reach the machine (they may decide a side or be selected as the avoided obstacle) and
  the remembered points. An unconfirmed return is handed to the shield for the current scan only
  (it may slow or stop the vehicle if it is inside the stopping distance, never steer it).
- **Points**: each confirmed target adds its outline (nearest, leftmost, rightmost and
  farthest-forward returns) placed in the world with the navigation estimate; a confirmed laser
  return adds its hit point. A point within ``merge_m`` of a point of the same track replaces it.
  Points carry a radius (half the radar beam width at their range, at least ``min_radius_m``) and
  the time last seen; they expire ``expiry_s`` after that.
- **3-D threat rule**: the radar's elevation grid bounds each obstacle's top from above (its
  highest return plus one row spacing). An obstacle is a threat when that bound reaches above
  the vehicle body's lowest point minus ``vertical_margin_m``; below, it is flown over on
  purpose. Hysteresis ``hysteresis_m`` keeps a threat a threat until its bound is clearly below
  the threshold, so the machine cannot flicker between q1 and q0 near that height. A laser return
  (the lasers sit in the rotor plane) makes its obstacle a threat.

Everything is deterministic; the memory holds no clock of its own (times come with the frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..messages import LaserFrame, RadarFrame, RadarTarget, RememberedObstacle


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
    hysteresis_m: a threat stops being one only below the threshold by this much, m
    capacity: most points remembered (the oldest are dropped first)
    """

    confirm_m: int = 2
    confirm_n: int = 3
    gate_m: float = 1.0
    merge_m: float = 0.25
    expiry_s: float = 30.0
    min_radius_m: float = 0.05
    beam_width_rad: float = math.radians(1.0)
    body_bottom_m: float = 0.5
    vertical_margin_m: float = 0.3
    hysteresis_m: float = 0.1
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
    """

    key: int
    seen: list[int] = field(default_factory=list)
    last_xy: tuple[float, float] = (math.nan, math.nan)
    confirmed: bool = False
    top_hi_m: float = math.inf
    threat: bool = True
    laser_seen: bool = False


#: track key of laser returns that match no radar track
LASER_KEY = -1
#: key of the shield rows that come from unconfirmed returns of the last scan
PROVISIONAL_KEY = -2
_FIRST_ANON_KEY = -3


#: a circle fitted to a track's points is used for its blob only when its radius is at most this
#: multiple of the points' spread (points on a flat face fit a huge circle: the centroid disc then)
BLOB_FIT_MAX_RADIUS_PER_SPREAD = 0.75


def _circle_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float] | None:
    """Least-squares circle through points (Kåsa's algebraic fit), or None when ill-posed
    (fewer than 5 points, or nearly collinear)."""
    if len(x) < 5:
        return None
    A = np.column_stack((x, y, np.ones_like(x)))
    b = x * x + y * y
    sol, _res, rank, sv = np.linalg.lstsq(A, b, rcond=None)
    if rank < 3 or sv[-1] < 1e-6 * sv[0]:
        return None
    cx, cy = sol[0] / 2.0, sol[1] / 2.0
    r2 = sol[2] + cx * cx + cy * cy
    if not r2 > 0.0:
        return None
    return float(cx), float(cy), float(math.sqrt(r2))


def _filled(outline: tuple[tuple[float, float], ...], spacing_m: float) -> list[tuple[float, float]]:
    """The outline returns plus points on the chords leftmost → nearest → rightmost, at most
    ``spacing_m`` apart. For a convex obstacle a chord between two of its surface points lies
    inside it, so the filled points never claim free space; they close the gaps between returns
    (a box face seen only at its corners)."""
    pts = list(outline)
    if len(outline) >= 3:
        near, left, right = outline[0], outline[1], outline[2]
        for a, b in ((left, near), (near, right)):
            d = math.hypot(b[0] - a[0], b[1] - a[1])
            k = int(d / spacing_m)
            for i in range(1, k + 1):
                u = i / (k + 1)
                pts.append((a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])))
    return pts


class ObstacleMemory:
    """World-frame memory of obstacle points (see the module docstring)."""

    def __init__(self, config: MemoryConfig | None = None):
        self.config = config if config is not None else MemoryConfig()
        cap = self.config.capacity
        self.x = np.zeros(cap)
        self.y = np.zeros(cap)
        self.r = np.zeros(cap)
        self.t = np.zeros(cap)
        self.key = np.zeros(cap, dtype=np.int64)
        self.n = 0
        self.tracks: dict[int, Track] = {}
        self._scan = 0
        self._next_anon = _FIRST_ANON_KEY
        self.provisional: list[tuple[float, float, float]] = []  # unconfirmed returns of the last scan
        self._scan_keys: dict[int, int] = {}  # id(target) → track key, for the last scan
        self._scan_frame: RadarFrame | None = None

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
            jumped = track.seen and math.hypot(wx - track.last_xy[0], wy - track.last_xy[1]) > cfg.gate_m
            if jumped and not track.confirmed:
                track.seen = []  # inconsistent position: the count starts again
            track.seen = [i for i in track.seen if i > self._scan - cfg.confirm_n] + [self._scan]
            track.last_xy = (wx, wy)
            track.top_hi_m = min(track.top_hi_m, tg.top_m)
            if not track.confirmed and len(track.seen) >= cfg.confirm_m:
                track.confirmed = True
            radius = max(cfg.min_radius_m, tg.range_m * math.tan(cfg.beam_width_rad / 2.0))
            if not track.confirmed:
                self.provisional.append((wx, wy, radius))
                continue
            for f, lat in _filled(outline, cfg.merge_m):
                self._insert(px + f * c - lat * s, py + f * s + lat * c, radius, track.key, t_s)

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
                track = self.tracks[key] = Track(key, confirmed=True)
            track.laser_seen = True
            track.threat = True
            self._insert(hx, hy, self.config.min_radius_m, key, t_s)

    def expire(self, t_s: float) -> None:
        """Forget points not seen for ``expiry_s``."""
        if self.n == 0:
            return
        keep = self.t[: self.n] >= t_s - self.config.expiry_s
        if keep.all():
            return
        m = int(keep.sum())
        for a in (self.x, self.y, self.r, self.t, self.key):
            a[:m] = a[: self.n][keep]
        self.n = m

    def classify(self, altitude_m: float) -> None:
        """Apply the 3-D threat rule for a vehicle whose centre flies at ``altitude_m``."""
        cfg = self.config
        threshold = altitude_m - cfg.body_bottom_m - cfg.vertical_margin_m
        for track in self.tracks.values():
            if track.laser_seen:
                track.threat = True
                continue
            top = track.top_hi_m
            track.threat = top >= threshold - (cfg.hysteresis_m if track.threat else 0.0)

    # --- views -----------------------------------------------------------------------------
    def threat_keys(self) -> set[int]:
        return {k for k, tr in self.tracks.items() if tr.confirmed and tr.threat}

    def flown_over(self) -> list[Track]:
        """Confirmed tracks judged lower than the body (flown over on purpose)."""
        return [tr for tr in self.tracks.values() if tr.confirmed and not tr.threat]

    def shield_obstacles(
        self, position_m, reach_m: float, clearance_m: float, blobs: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """The points the shield must keep ``clearance_m`` from: (K, 3) rows (x, y, radius +
        clearance) within ``reach_m`` of the vehicle, threats only, plus the last scan's
        unconfirmed returns; and their track keys (K,) (``PROVISIONAL_KEY`` for unconfirmed ones)"""
        n = self.n
        px, py = float(position_m[0]), float(position_m[1])
        threat = self.threat_keys()
        rows = np.empty((0, 3))
        keys = np.empty(0, dtype=np.int64)
        if n:
            near = np.hypot(self.x[:n] - px, self.y[:n] - py) <= reach_m + self.r[:n]
            if threat:
                near &= np.isin(self.key[:n], np.fromiter(threat, dtype=np.int64))
            else:
                near[:] = False
            idx = np.flatnonzero(near)
            rows = np.column_stack((self.x[idx], self.y[idx], self.r[idx] + clearance_m))
            keys = self.key[idx]
        found = self._blobs(threat, px, py, reach_m) if blobs else []
        if found:
            rows = np.vstack((rows, np.array([b[1:] for b in found]) + np.array([0.0, 0.0, clearance_m])))
            keys = np.concatenate((keys, np.array([b[0] for b in found], dtype=np.int64)))
        if self.provisional:
            prov = np.array([(x, y, r + clearance_m) for x, y, r in self.provisional])
            rows = np.vstack((rows, prov))
            keys = np.concatenate((keys, np.full(len(prov), PROVISIONAL_KEY, dtype=np.int64)))
        return np.ascontiguousarray(rows, dtype=np.float64), keys

    def _blobs(self, keys: set[int], px: float, py: float, reach_m: float) -> list[tuple[int, float, float, float]]:
        """One disc per remembered obstacle over its points: centred on their centroid, reaching
        the farthest of them (plus its radius). The sensors see an obstacle's near side only; for
        a round or squat obstacle this disc also covers the side not yet seen (a tree seen from
        one line and passed on the next)."""
        n = self.n
        out = []
        for key in keys:
            if key < 0:
                continue
            mask = self.key[:n] == key
            if mask.sum() < 2:
                continue
            x, y, r = self.x[:n][mask], self.y[:n][mask], self.r[:n][mask]
            cx, cy = float(x.mean()), float(y.mean())
            rad = float((np.hypot(x - cx, y - cy) + r).max())
            fit = _circle_fit(x, y)
            if fit is not None and fit[2] <= BLOB_FIT_MAX_RADIUS_PER_SPREAD * 2.0 * rad:
                # the points lie on an arc (a tree or pole seen from one side): the fitted circle
                # also covers the side not yet seen
                fx, fy, fr = fit
                fr = float(max(fr, (np.hypot(x - fx, y - fy) + r).max()))
                if fr > rad:
                    cx, cy, rad = fx, fy, fr
            if math.hypot(cx - px, cy - py) - rad <= reach_m:
                out.append((key, cx, cy, rad))
        return out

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
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        px, py = float(position_m[0]), float(position_m[1])
        n = self.n
        fwd = (self.x[:n] - px) * c + (self.y[:n] - py) * s
        lat = -(self.x[:n] - px) * s + (self.y[:n] - py) * c
        out: list[RadarTarget] = []
        seen: set[int] = set()
        for tg in frame.targets:
            key = self._key_of(tg)
            if key is None or key not in threat:
                continue
            seen.add(key)
            mask = self.key[:n] == key
            far = float(fwd[mask].max()) if mask.any() else math.nan
            ff = tg.far_forward_m if math.isfinite(tg.far_forward_m) else tg.forward_m
            out.append(replace(tg, far_forward_m=max(ff, far) if math.isfinite(far) else ff))
        for key in threat - seen:
            mask = self.key[:n] == key
            if not mask.any():
                continue
            f, lt = fwd[mask], lat[mask]
            fr, lr = f - mount_forward_m, lt
            rng = np.hypot(fr, lr)
            az = np.arctan2(lr, fr)
            vis = (fr > 0.0) & (np.abs(az) <= half_fov_rad) & (rng <= range_m)
            if not vis.any():
                continue
            i = int(np.flatnonzero(vis)[np.argmin(rng[vis])])
            d0, phi = float(rng[i]), float(az[i])
            out.append(RadarTarget(
                d0, phi, d0 * math.sin(phi), d0 * math.cos(phi), float(np.abs(lt[vis]).min()),
                key if key >= 0 else -1, (), self.tracks[key].top_hi_m, float(f.max()),
            ))  # fmt: skip
        out.sort(key=lambda tg: tg.range_m)
        return RadarFrame(frame.t_s, tuple(out), frame.valid)

    def extents(self, position_m, heading_rad: float, behind_m: float, reach_m: float) -> tuple[RememberedObstacle, ...]:
        """Heading-frame extents of the remembered threat tracks with a radar id, over their
        points from ``behind_m`` behind the drone centre to ``reach_m`` ahead (and within
        ``reach_m`` sideways)."""
        n = self.n
        if n == 0:
            return ()
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        px, py = float(position_m[0]), float(position_m[1])
        fwd = (self.x[:n] - px) * c + (self.y[:n] - py) * s
        lat = -(self.x[:n] - px) * s + (self.y[:n] - py) * c
        near = (fwd >= -behind_m) & (fwd <= reach_m) & (np.abs(lat) <= reach_m)
        out = []
        for key in sorted(self.threat_keys()):
            if key < 0:
                continue
            m = near & (self.key[:n] == key)
            if not m.any():
                continue
            f, lt = fwd[m], lat[m]  # the points lie on the surface: their centres are the extent
            out.append(RememberedObstacle(key, float(f.min()), float(f.max()), float(lt.min()), float(lt.max())))
        return tuple(out)

    # --- internals -------------------------------------------------------------------------
    def _key_of(self, tg: RadarTarget) -> int | None:
        """The track a target of the last scan was filed under (None: not from that scan)."""
        return self._scan_keys.get(id(tg))

    def _track_for(self, track_id: int, wx: float, wy: float) -> Track:
        if track_id >= 0:
            tr = self.tracks.get(track_id)
            if tr is None:
                tr = self.tracks[track_id] = Track(track_id)
            return tr
        best, best_d = None, self.config.gate_m
        for key, tr in self.tracks.items():
            if key < LASER_KEY and tr.seen and tr.seen[-1] < self._scan:
                d = math.hypot(wx - tr.last_xy[0], wy - tr.last_xy[1])
                if d <= best_d:
                    best, best_d = tr, d
        if best is None:
            best = self.tracks[self._next_anon] = Track(self._next_anon)
            self._next_anon -= 1
        return best

    def _nearest_key(self, x: float, y: float, within_m: float) -> int:
        n = self.n
        if n:
            d = np.hypot(self.x[:n] - x, self.y[:n] - y) - self.r[:n]
            i = int(np.argmin(d))
            if d[i] <= within_m:
                return int(self.key[i])
        return LASER_KEY

    def _insert(self, x: float, y: float, r: float, key: int, t_s: float) -> None:
        n = self.n
        if n:
            same = self.key[:n] == key
            if same.any():
                d = np.hypot(self.x[:n] - x, self.y[:n] - y)
                d[~same] = np.inf
                i = int(np.argmin(d))
                if d[i] <= self.config.merge_m:
                    self.x[i], self.y[i], self.r[i], self.t[i] = x, y, r, t_s
                    return
        if n >= self.config.capacity:
            i = int(np.argmin(self.t[:n]))  # drop the oldest
        else:
            i = n
            self.n = n + 1
        self.x[i], self.y[i], self.r[i], self.t[i], self.key[i] = x, y, r, t_s, key
