"""The obstacle memory's tracks as arrays, and its radar update and 3-D threat rule compiled (numba).

One row per track (index 0 .. number of tracks − 1, in the order the memory filed them) in the
columns of :class:`TrackColumns`: its key (radar track id, or a negative key), confirmation, the
scans it was seen in (a short ring, ascending), its last nearest return, the bound on its top, the
threat rule's answer and the combined threat flag the views read. :func:`radar_update` takes one
scan's targets as rows — either the radar kernel's own rows
(:func:`~sprayavoid.sensors.kernels.radar_kernel`, ``from_scan``) or :func:`target_rows` of a frame
(noise and faults change targets after the kernel) — and does what
:meth:`~sprayavoid.avoidance.memory.ObstacleMemory.update_radar` documents, target by target in the
frame's order; :func:`classify_tracks` is the threat rule of
:meth:`~sprayavoid.avoidance.memory.ObstacleMemory.classify`. The memory keeps the same answers as
when its tracks were Python objects (checked against a reference in ``tests/test_memory_tracks.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .memory_outline import insert_outline

#: columns of a target row (:func:`target_rows`): radar track id (−1: none), range of the nearest
#: return d0 (m), 1.0 when range and position are finite, the top bound (m, inf: unknown), the
#: number of outline returns (0–4), then the outline's (forward, lateral) pairs, m
TR_ID, TR_RANGE, TR_OK, TR_TOP, TR_NOUT, TR_OUT = 0, 1, 2, 3, 4, 5
N_TARGET_COLUMNS = TR_OUT + 8
#: columns of the radar kernel's rows that the update reads (sensors.kernels.radar_kernel)
_RK_ID, _RK_RANGE, _RK_AZ, _RK_OUT, _RK_TOP = 0, 1, 2, 4, 12
#: a target skipped by the update (not finite) has this key in the update's per-target keys
NO_KEY = np.iinfo(np.int64).min
#: return code of :func:`radar_update` when the track table is full
TABLE_FULL = -1


def target_rows(frame) -> np.ndarray:
    """The targets of a radar frame as rows (K, ``N_TARGET_COLUMNS``) for :func:`radar_update`
    (a target without an outline stands for its nearest return alone)."""
    rows = np.zeros((len(frame.targets), N_TARGET_COLUMNS))
    for k, tg in enumerate(frame.targets):
        outline = tg.outline_m or ((tg.forward_m, tg.lateral_m),)
        if len(outline) > 4:
            raise ValueError(f"a radar target's outline has at most 4 returns, got {len(outline)}")
        ok = math.isfinite(tg.range_m) and math.isfinite(tg.forward_m) and math.isfinite(tg.lateral_m)
        row = rows[k]
        row[TR_ID], row[TR_RANGE], row[TR_OK], row[TR_TOP], row[TR_NOUT] = tg.track_id, tg.range_m, ok, tg.top_m, len(outline)
        for j, (f, lat) in enumerate(outline):
            row[TR_OUT + 2 * j], row[TR_OUT + 2 * j + 1] = f, lat
    return rows


class TrackColumns(NamedTuple):
    """The per-track arrays (length ``capacity``; rows past the number of tracks are unused)."""

    keys: np.ndarray  #: int64: radar track id (≥ 0) or a negative key
    confirmed: np.ndarray  #: bool: passed the M-of-N test (stays confirmed)
    threat_rule: np.ndarray  #: bool: the 3-D threat rule's current answer (with hysteresis; True until classified)
    threat: np.ndarray  #: bool: confirmed and a threat (what the views read)
    laser_seen: np.ndarray  #: bool: a laser in the rotor plane has returned from it
    classified: np.ndarray  #: bool: the rule has had a finite bound on its top
    top_hi: np.ndarray  #: float: tightest upper bound on its top height, m (inf: unknown)
    last_xy: np.ndarray  #: (capacity, 2) float: world position of its last nearest return, m
    seen: np.ndarray  #: (capacity, W) int64: the scans it was seen in, ascending (the first ``seen_n``)
    seen_n: np.ndarray  #: int64: how many of ``seen`` hold scans

    @staticmethod
    def empty(capacity: int, window: int) -> TrackColumns:
        """No track yet; ``window``: the most scans a track's ring holds (max(N, M + 1))."""
        return TrackColumns(
            np.zeros(capacity, dtype=np.int64), np.zeros(capacity, dtype=np.bool_), np.ones(capacity, dtype=np.bool_),
            np.zeros(capacity, dtype=np.bool_), np.zeros(capacity, dtype=np.bool_), np.zeros(capacity, dtype=np.bool_),
            np.full(capacity, np.inf), np.full((capacity, 2), np.nan), np.zeros((capacity, window), dtype=np.int64),
            np.zeros(capacity, dtype=np.int64),
        )


@njit(cache=True)
def _track_for(cols_keys, seen, seen_n, last_xy, n_tracks, track_id, wx, wy, scan, gate_m, provisional_key):
    """The track of a target: its radar id's (−1 when that id is new), or for a return without an
    id the anonymous track whose last sighting (before this scan) is nearest within half the gate
    (the last of equals, as the Python memory's dict order gave); −1: a new track is needed."""
    if track_id >= 0:
        for i in range(n_tracks):
            if cols_keys[i] == track_id:
                return i
        return -1
    best, best_d = -1, gate_m / 2.0
    for i in range(n_tracks):
        if cols_keys[i] < provisional_key and seen_n[i] > 0 and seen[i, seen_n[i] - 1] < scan:
            d = math.hypot(wx - last_xy[i, 0], wy - last_xy[i, 1])
            if d <= best_d:
                best, best_d = i, d
    return best


@njit(cache=True, inline="always")
def _see(seen, seen_n, i, confirmed, scan, moved, gate, window):
    """A sighting of track ``i`` in ``scan``: once confirmed only the last is kept; otherwise an
    inconsistent position (``moved`` beyond ``gate``) starts the count again, and only the scans
    within ``window`` of this one stay."""
    if confirmed:
        seen[i, 0] = scan
        seen_n[i] = 1
        return
    m = seen_n[i]
    if m > 0 and moved > gate:
        m = 0
    k = 0
    for j in range(m):
        if seen[i, j] > scan - window:
            seen[i, k] = seen[i, j]
            k += 1
    seen[i, k] = scan
    seen_n[i] = k + 1


@njit(cache=True, inline="always")
def _refresh_threat(confirmed, threat_rule, threat, i):
    """Track ``i``'s combined flag (the views read it): confirmed and a threat by the rule; 1 if it
    changed, else 0."""
    flag = confirmed[i] and threat_rule[i]
    if threat[i] != flag:
        threat[i] = flag
        return 1
    return 0


@njit(cache=True)
def radar_update(rows, from_scan, level, px, py, c, s, scan, t_s, confirm_m, confirm_n, gate_m, min_radius_m,
                 tan_half_beam, merge_m, shadow_depth_m, prior_depth_max_m, provisional_key, x, y, r, t, tix, surf, n,
                 keys, confirmed, threat_rule, threat, top_hi, last_xy, seen, seen_n, n_tracks, next_anon,
                 out_keys, prov):
    """One valid scan's targets ``rows`` into the memory (see the module docstring), placed with
    the drone centre (px, py) and heading (cos, sin) = (c, s); ``scan``: this scan's number.
    ``from_scan``: the rows are the radar kernel's (``level``: its top bounds hold), else
    :func:`target_rows`'. Writes each target's track key into ``out_keys`` (``NO_KEY``: skipped)
    and the unconfirmed returns (x, y, radius) into ``prov``.

    Returns (points n, tracks n, next anonymous key, threat flags changed, geometry changed,
    points touched, reclassify, unconfirmed returns); tracks n is ``TABLE_FULL`` when a new track
    found no row."""
    cap_tracks = keys.shape[0]
    n_threat = n_changed = n_touched = n_prov = 0
    reclassify = False
    outline = np.empty((4, 2))
    for k in range(rows.shape[0]):
        row = rows[k]
        out_keys[k] = NO_KEY
        if from_scan:
            rng, track_id, top, n_out, o = row[_RK_RANGE], int(row[_RK_ID]), row[_RK_TOP] if level else math.inf, 4, _RK_OUT
            ok = math.isfinite(rng) and math.isfinite(row[_RK_AZ])
        else:
            rng, track_id, top, n_out, o = row[TR_RANGE], int(row[TR_ID]), row[TR_TOP], int(row[TR_NOUT]), TR_OUT
            ok = row[TR_OK] != 0.0
        if not ok:
            continue
        for j in range(n_out):
            outline[j, 0], outline[j, 1] = row[o + 2 * j], row[o + 2 * j + 1]
        f0, l0 = outline[0, 0], outline[0, 1]
        wx, wy = px + f0 * c - l0 * s, py + f0 * s + l0 * c
        i = _track_for(keys, seen, seen_n, last_xy, n_tracks, track_id, wx, wy, scan, gate_m, provisional_key)
        if i < 0:  # a new track, with the defaults of TrackColumns.empty
            if n_tracks >= cap_tracks:
                return n, TABLE_FULL, next_anon, n_threat, n_changed, n_touched, reclassify, n_prov
            i = n_tracks
            n_tracks += 1
            if track_id >= 0:
                keys[i] = track_id
            else:
                keys[i] = next_anon
                next_anon -= 1
            reclassify = True
        key = keys[i]
        out_keys[k] = key
        # a return without a radar track id confirms only with one more sighting in a gate half
        # as wide (anything spurious, a false echo, is far less likely to repeat in place)
        anon = key < provisional_key
        need = confirm_m + 1 if anon else confirm_m
        moved = math.hypot(wx - last_xy[i, 0], wy - last_xy[i, 1]) if seen_n[i] > 0 and not confirmed[i] else 0.0
        _see(seen, seen_n, i, confirmed[i], scan, moved, gate_m / 2.0 if anon else gate_m, max(confirm_n, need))
        last_xy[i, 0], last_xy[i, 1] = wx, wy
        if top < top_hi[i]:
            top_hi[i] = top
            reclassify = True
        if not confirmed[i] and seen_n[i] >= need:
            confirmed[i] = True
            reclassify = True
        radius = max(min_radius_m, rng * tan_half_beam)
        if not confirmed[i]:
            prov[n_prov, 0], prov[n_prov, 1], prov[n_prov, 2] = wx, wy, radius
            n_prov += 1
            continue
        # the outline, the chords between its returns and the shadow of its unseen depth
        n_threat += _refresh_threat(confirmed, threat_rule, threat, i)
        n, changed = insert_outline(x, y, r, t, tix, surf, n, outline[:n_out], px, py, c, s, radius, i, t_s, merge_m,
                                    shadow_depth_m, prior_depth_max_m)
        n_changed += changed
        n_touched += 1
    return n, n_tracks, next_anon, n_threat, n_changed, n_touched, reclassify, n_prov


@njit(cache=True)
def classify_tracks(n_tracks, altitude_m, depth_m, hysteresis_m, confirmed, threat_rule, laser_seen, classified, top_hi,
                    threat):
    """The 3-D threat rule over the tracks for a centre at ``altitude_m`` (``depth_m``: how far below
    it an obstacle's top must stay: the larger of the body bottom and ``keep_above_m``, plus the
    vertical margin). Returns the altitude band (lo, hi) within which no answer can change and how
    many combined threat flags changed."""
    threshold = altitude_m - depth_m
    lo, hi = -math.inf, math.inf
    changed = 0
    for i in range(n_tracks):
        if not laser_seen[i]:
            top = top_hi[i]
            if not classified[i]:
                # the first bound on the top decides alone; the hysteresis then keeps the answer
                # while the vehicle's altitude (and so the threshold) moves a little
                if math.isfinite(top):
                    threat_rule[i] = top >= threshold
                    classified[i] = True
            else:
                # a threat stops being one only clearly below the threshold; anything reaching
                # it is one at once (the hysteresis never eats into the vertical margin)
                threat_rule[i] = top >= threshold - (hysteresis_m if threat_rule[i] else 0.0)
            if classified[i]:
                # the answer holds while the altitude stays on its side of the hysteresis edge
                if threat_rule[i]:
                    hi = min(hi, top + depth_m + hysteresis_m)
                else:
                    lo = max(lo, top + depth_m)
        changed += _refresh_threat(confirmed, threat_rule, threat, i)
    return lo + 1e-9, hi - 1e-9, changed
