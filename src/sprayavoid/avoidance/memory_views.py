"""Read side of the obstacle memory (:mod:`sprayavoid.avoidance.memory`): what its consumers see.

:class:`MemoryViews` is a mixin of :class:`~sprayavoid.avoidance.memory.ObstacleMemory`: the
threat tracks, the radar frame the avoidance machine sees (:meth:`~MemoryViews.machine_frame`),
the remembered extents (:meth:`~MemoryViews.extents`) and the shield's discs
(:meth:`~MemoryViews.shield_obstacles`: remembered points, round-obstacle circles, planning blobs,
the last scan's unconfirmed returns), with their caches. It only reads the memory's arrays and
tracks; every update is :class:`~sprayavoid.avoidance.memory.ObstacleMemory`'s.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.shield import rows_within
from ..messages import RadarFrame, RadarTarget, RememberedObstacle
from .memory_config import (
    BLOB_FIT_MAX_RADIUS_PER_SPREAD,
    BLOB_REFRESH_SCANS,
    NEARER_M,
    PROVISIONAL_KEY,
    REFILTER_M,
    ROUND_MAX_RMS_M,
    ROUND_MIN_POINTS,
    WALL_RADIUS_M,
    Track,
)
from .memory_discs import disc_rows
from .memory_kernels import shield_rows, tick_rows, track_views
from .memory_tracks import NO_KEY


def laser_hits(frame, confirmed, origins_w: np.ndarray, directions_w: np.ndarray, lasers=(0, 1, 2, 3)):
    """(laser index, hit x, hit y) of each confirmed return of ``lasers`` (0..3: S1..S4) within
    range: origin + reading · direction (world), m; nothing for a missing or invalid frame."""
    if frame is None or not frame.valid:
        return
    readings = (frame.d1_m, frame.d2_m, frame.d3_m, frame.d4_m)
    for i in lasers:
        d = readings[i]
        if confirmed[i] and math.isfinite(d) and 0.0 <= d < frame.max_range_m:
            yield i, float(origins_w[i, 0] + d * directions_w[i, 0]), float(origins_w[i, 1] + d * directions_w[i, 1])


#: the rows and keys of no disc (read-only: shared by every call that finds none)
_NO_ROWS = np.zeros((0, 3))
_NO_KEYS = np.zeros(0, dtype=np.int64)
_NO_ROWS.flags.writeable = _NO_KEYS.flags.writeable = False
#: the same for the compiled kernels, to which a read-only array is another type (they never write them)
_KERNEL_NO_ROWS, _KERNEL_NO_KEYS = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)


class MemoryViews:
    """The views of :class:`~sprayavoid.avoidance.memory.ObstacleMemory` (see the module docstring).

    Reads the memory's point arrays (``x``, ``y``, ``r``, ``tix``, ``surf``, ``n``), its tracks
    (``cols``: :class:`~.memory_tracks.TrackColumns`, ``_index``; ``track``, a snapshot of one), its
    counters (``version``, ``_threat_version``, ``_touched``, ``_scan``), the last scan
    (``provisional``, an array of unconfirmed returns, and ``_scan_frame`` with ``_scan_keys``, the
    key each of its targets was filed under), ``round_discs``, and the caches it keeps
    (``_rows_cache``, ``_combined``, ``_blob_cache``, ``_discs``, ``_threat_cache``,
    ``_radar_threat_cache``, and the fits' memo ``_memo_start``, ``_memo_len``, ``_memo_pts``,
    ``_memo_out`` of :func:`~.memory_discs.disc_rows`, ``view_hints``, ``_views_memo`` and the kernel's
    output ``_views_out`` of :meth:`_views`; set up by the memory's ``__init__``).
    """

    def threat_keys(self) -> set[int]:
        """Keys of the confirmed threat tracks (cached per memory version)."""
        cache = self._threat_cache
        if cache is None or cache[0] != self._threat_version:
            keys = {int(self.cols.keys[i]) for i in np.flatnonzero(self.cols.threat[: len(self._index)])}
            self._threat_cache = cache = (self._threat_version, keys)
        return cache[1]

    def _radar_threats(self) -> list[tuple[int, int]]:
        """(key, track index) of the confirmed threat tracks with a radar id, by key (cached per
        threat version)."""
        cache = self._radar_threat_cache
        if cache is None or cache[0] != self._threat_version:
            index = self._index
            cache = self._radar_threat_cache = (
                self._threat_version, [(k, index[k]) for k in sorted(self.threat_keys()) if k >= 0]
            )
        return cache[1]

    def flown_over(self) -> list[Track]:
        """Confirmed tracks judged lower than the body (flown over on purpose)."""
        c = self.cols
        return [self.track(int(c.keys[i])) for i in range(len(self._index)) if c.confirmed[i] and not c.threat_rule[i]]

    def shield_obstacles(
        self, position_m, reach_m: float, clearance_m: float, blobs: bool = False, prior: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """The discs the shield must keep ``clearance_m`` from: (K, 3) rows (x, y, radius +
        clearance) within ``reach_m`` of the vehicle, threats only — every remembered point; the
        circle of each round obstacle (unless ``round_discs`` is off): a pole or tree seen from one
        side, whose radar returns lie on one (:func:`~.memory_discs.round_of`), stands for
        the whole obstacle, its unseen side included; with ``blobs`` also one disc per obstacle
        over its points (:func:`~.memory_discs.blob_of`: centred on their centroid, reaching
        the farthest of them, or the circle fitted to them when they lie on an arc — for a round
        or squat obstacle it covers the side not yet seen, a tree seen from one line and passed on
        the next; the join planner keeps off those); and the last scan's unconfirmed returns. And
        their track keys (K,) (``PROVISIONAL_KEY`` for unconfirmed ones). Circles and blobs are
        recomputed when the memory changed, at most every ``BLOB_REFRESH_SCANS`` radar scans.
        ``prior``: with the depth-prior points (False while the machine manoeuvres: it passes by
        what was seen, as the paper's machine does).

        The rows are kept between calls while the memory is unchanged and the vehicle within
        ``REFILTER_M`` of where they were selected: they are selected within reach +
        ``REFILTER_M``, so the rows returned may reach a little farther than ``reach_m`` (callers
        that need an exact reach filter them, :func:`~sprayavoid.control.shield.rows_within`)."""
        px, py = float(position_m[0]), float(position_m[1])
        cache = self._rows_cache.get((reach_m, clearance_m, prior))
        if cache is None or cache[0] != self.version or math.hypot(px - cache[1], py - cache[2]) > REFILTER_M:
            rows, idx = shield_rows(self.x, self.y, self.r, self.tix, self.surf, self.n, self.cols.threat, px, py,
                                    reach_m + REFILTER_M, clearance_m, prior)
            cache = self._rows_cache[(reach_m, clearance_m, prior)] = (self.version, px, py, rows, self.cols.keys[idx])
        rows, keys = cache[3], cache[4]
        # the points, the round circles (and with ``blobs`` the blobs), all selected around where
        # the point rows were (reach + REFILTER_M), kept while none of them changes
        discs = self._track_discs(self.threat_keys()) if (self.round_discs or blobs) else None
        both = self._combined.get(blobs)
        if both is None or both[0] is not cache or both[1] is not discs:
            extra = [(discs[2], discs[3])] if self.round_discs else []
            if blobs:
                extra.append((discs[0], discs[1]))
            for e_rows, e_keys in extra:
                e_rows, e_keys = rows_within(e_rows, e_keys, cache[1], cache[2], reach_m + REFILTER_M)
                if len(e_rows):
                    rows = np.vstack((rows, e_rows + np.array([0.0, 0.0, clearance_m])))
                    keys = np.concatenate((keys, e_keys))
            both = self._combined[blobs] = (cache, discs, np.ascontiguousarray(rows, dtype=np.float64), keys)
        rows, keys = both[2], both[3]
        if len(self.provisional):
            prov = self.provisional + np.array([0.0, 0.0, clearance_m])
            rows = np.ascontiguousarray(np.vstack((rows, prov)))
            keys = np.concatenate((keys, np.full(len(prov), PROVISIONAL_KEY, dtype=np.int64)))
        return rows, keys

    def tick_rows(
        self, position_m, clearance_m: float, prior: bool, walls: np.ndarray | None, wall_keys: np.ndarray | None,
        relax_key: int, relax_by_m: float, reach_m: float, near_m: float,
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """The rows of :meth:`shield_obstacles` (no blobs, unbounded reach), then ``walls`` (K, 3)
        with ``wall_keys``, those of track ``relax_key`` keeping ``relax_by_m`` less, of which only
        those whose edge lies within ``reach_m`` of ``position_m`` — computed afresh in one compiled
        pass (:func:`~.memory_kernels.tick_rows`) — and whether a threat at no clearance (a
        point, not of the depth prior; a round circle; an unconfirmed return) comes closer than
        ``near_m``: the shield's input and the heading hold of one tick. ``walls`` None: none."""
        discs = self._track_discs(self.threat_keys()) if self.round_discs else None
        rounds, round_keys = (discs[2], discs[3]) if discs is not None else (_KERNEL_NO_ROWS, _KERNEL_NO_KEYS)
        if walls is None or not len(walls):
            walls, wall_keys = _KERNEL_NO_ROWS, _KERNEL_NO_KEYS
        prov = self.provisional if len(self.provisional) else _KERNEL_NO_ROWS
        return tick_rows(
            self.x, self.y, self.r, self.tix, self.surf, self.n, self.cols.threat, self.cols.keys, rounds, round_keys, prov,
            PROVISIONAL_KEY, walls, wall_keys, float(position_m[0]), float(position_m[1]), float(clearance_m), bool(prior),
            int(relax_key), float(relax_by_m), float(reach_m), float(near_m),
        )

    def side_walls(self, frame, confirmed, origins_w: np.ndarray, directions_w: np.ndarray, clearance_m: float,
                   lasers=(1, 3)) -> tuple[np.ndarray, np.ndarray]:
        """A wall for each confirmed return of the side lasers (S2, S4): the surface a single-point
        laser sees is assumed to go on beside the point it hits, as a face does — a flat wall
        through the hit, across the beam. Each is a disc row (x, y, R) of radius ``WALL_RADIUS_M``
        + ``clearance_m`` whose edge passes through the hit, on the beam's far side (a half-plane
        to the shield, within ``WALL_RADIUS_M`` of the hit to a few mm), and its track key (the
        track of the hit's point; ``LASER_KEY`` when none is within 0.5 m). Sideways motion toward
        a face the side laser sees closer than the clearance is then removed, where the face goes
        on past the point the laser sees (measured: a sidestep crept along a box face the laser
        had seen only behind the vehicle, into its corner)."""
        if not any(confirmed[i] for i in lasers):
            return _NO_ROWS, _NO_KEYS
        walls = []
        for i, hx, hy in laser_hits(frame, confirmed, origins_w, directions_w, lasers):
            ux, uy = float(directions_w[i, 0]), float(directions_w[i, 1])
            n = math.hypot(ux, uy)
            if n >= 1e-6:
                walls.append((hx, hy, ux / n, uy / n))
        return self.walls_through(walls, clearance_m)

    def walls_through(self, walls, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Disc rows (x, y, R) of the flat walls through the points (x, y) with the unit normals
        (nx, ny) pointing away from the vehicle — ``walls``: (x, y, nx, ny) each — radius
        ``WALL_RADIUS_M`` + ``clearance_m``, the edge through the point; and their track keys (the
        track of the point's nearest remembered point; ``LASER_KEY`` when none is within 0.5 m)."""
        rows = [(x + WALL_RADIUS_M * nx, y + WALL_RADIUS_M * ny, WALL_RADIUS_M + clearance_m) for x, y, nx, ny in walls]
        keys = [self._nearest_key(x, y, 0.5) for x, y, _, _ in walls]
        return np.array(rows, dtype=np.float64).reshape(-1, 3), np.array(keys, dtype=np.int64)

    def _track_discs(self, keys: set[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Planning blobs and round circles of the threat tracks with a radar id (cached)."""
        cache = self._blob_cache
        touched = self.version + self._touched
        if cache is not None and cache[0] != touched and self._scan - cache[5] >= BLOB_REFRESH_SCANS \
                and cache[6] == self.version:
            # due, but only times changed since the last fit: the same discs (geometry and threat
            # flags bump ``version``), so only the schedule moves on
            self._blob_cache = cache = (touched, *cache[1:5], self._scan, cache[6])
        elif cache is None or (cache[0] != touched and self._scan - cache[5] >= BLOB_REFRESH_SCANS):
            ids = np.array(sorted(k for k in keys if k >= 0), dtype=np.int64)
            tix = np.array([self._index[int(k)] for k in ids], dtype=np.int64)
            # memoised per track: only a track whose surface points changed is fitted again
            blobs, rounds, self._memo_start, self._memo_len, self._memo_pts = disc_rows(
                self.x, self.y, self.r, self.tix, self.surf, self.n, tix, BLOB_FIT_MAX_RADIUS_PER_SPREAD, ROUND_MAX_RMS_M,
                ROUND_MIN_POINTS, self._memo_start, self._memo_len, self._memo_pts, self._memo_out,
            )
            ok = np.isfinite(blobs[:, 2])
            fit = np.isfinite(rounds[:, 2])
            self._blob_cache = cache = (touched, blobs[ok], ids[ok], rounds[fit], ids[fit], self._scan, self.version)
            self._discs = (cache[1], cache[2], cache[3], cache[4])
        return self._discs

    def _views(self, position_m, heading_rad: float, fov: tuple[float, float, float] | None = None,
               extent: tuple[float, float] | None = None) -> list:
        """Rows of :func:`~.memory_kernels.track_views` as lists of floats (per-element reads of a
        small array cost more than the list): the field-of-view columns for ``fov`` = (mount
        forward, half field of view, range) and the extent columns for ``extent`` = (behind,
        reach). Each set depends only on its own parameters, so one pass serves both consumers of a
        tick: a set not given is computed with :attr:`view_hints` (what the other consumer will
        ask for), and the rows are kept while the memory, the position and the heading are the same."""
        hint_fov, hint_extent = self.view_hints
        fov = fov if fov is not None else hint_fov
        extent = extent if extent is not None else hint_extent
        key = (self.version, self._touched, self.n, float(position_m[0]), float(position_m[1]), heading_rad)
        memo = self._views_memo
        if memo is not None and memo[0] == key and memo[1] == fov and memo[2] == extent:
            return memo[3]
        nt, out = len(self._index), self._views_out
        track_views(
            self.x, self.y, self.tix, self.surf, self.n, nt, key[3], key[4],
            math.cos(heading_rad), math.sin(heading_rad), *fov, *extent, out,
        )
        rows = out[:nt].tolist()
        self._views_memo = (key, fov, extent, rows)
        return rows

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
        views = self._views(position_m, heading_rad, fov=(mount_forward_m, half_fov_rad, range_m))
        out: list[RadarTarget] = []
        seen: set[int] = set()
        for tg, key in zip(frame.targets, self._keys_of(frame), strict=True):
            if key not in threat:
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
                d0, phi = v[5], v[6]
                lat, f, lat_min = d0 * math.sin(phi), d0 * math.cos(phi), min(lat_min, v[7])
            out.append(RadarTarget(d0, phi, lat, f, lat_min, tg.track_id, tg.outline_m, tg.top_m, ff))
        for key in threat - seen:
            v = views[self._index[key]]
            if not math.isfinite(v[5]):
                continue
            d0, phi = v[5], v[6]
            out.append(RadarTarget(
                d0, phi, d0 * math.sin(phi), d0 * math.cos(phi), v[7],
                key if key >= 0 else -1, (), float(self.cols.top_hi[self._index[key]]), v[0],
            ))  # fmt: skip
        out.sort(key=lambda tg: tg.range_m)
        return RadarFrame(frame.t_s, tuple(out), frame.valid)

    def extents(self, position_m, heading_rad: float, behind_m: float, reach_m: float) -> tuple[RememberedObstacle, ...]:
        """Heading-frame extents of the remembered threat tracks with a radar id, over their
        points from ``behind_m`` behind the drone centre to ``reach_m`` ahead (and within
        ``reach_m`` sideways); the points lie on the surface, so their centres are the extent."""
        if self.n == 0:
            return ()
        views = self._views(position_m, heading_rad, extent=(behind_m, reach_m))
        out = []
        for key, i in self._radar_threats():
            v = views[i]
            if math.isfinite(v[1]):
                out.append(RememberedObstacle(key, v[1], v[2], v[3], v[4]))
        return tuple(out)

    def _keys_of(self, frame: RadarFrame) -> list:
        """The track key each target of ``frame`` was filed under at the last scan (``NO_KEY``: not
        filed — skipped, or not a target of that scan)."""
        if frame is self._scan_frame:
            return self._scan_keys
        filed = dict(zip(map(id, self._scan_frame.targets), self._scan_keys, strict=True)) if self._scan_frame is not None else {}
        return [filed.get(id(tg), NO_KEY) for tg in frame.targets]
