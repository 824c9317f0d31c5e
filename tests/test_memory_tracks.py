"""The obstacle memory's compiled track table (avoidance/memory_tracks.py) against a plain Python
reference of its rules: M-of-N confirmation with the position gate, the anonymous returns' stricter
rule and their nearest-track matching, the top bound, the unconfirmed returns; and the radar
kernel's own rows against the rows read back from the frame's targets."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.avoidance.memory import PROVISIONAL_KEY, MemoryConfig, ObstacleMemory
from sprayavoid.avoidance.memory_config import _FIRST_ANON_KEY
from sprayavoid.avoidance.memory_tracks import N_TARGET_COLUMNS, NO_KEY, TR_ID, TR_NOUT, TR_OUT, target_rows
from sprayavoid.messages import RadarFrame, RadarTarget
from sprayavoid.mission.scenario import load_scenario
from sprayavoid.sensors.radar import Radar
from sprayavoid.world.specs import BoxSpec, CylinderSpec
from sprayavoid.world.world import World


class RefTrack:
    def __init__(self, key: int):
        self.key, self.confirmed, self.seen, self.last_xy, self.top_hi = key, False, [], (math.nan, math.nan), math.inf


class RefTracks:
    """The track rules as plain Python (the memory's tracks before they were arrays)."""

    def __init__(self, cfg: MemoryConfig):
        self.cfg, self.tracks, self.scan, self.next_anon = cfg, {}, 0, _FIRST_ANON_KEY
        self.tan_half_beam = math.tan(cfg.beam_width_rad / 2.0)

    def _track_for(self, track_id: int, wx: float, wy: float) -> RefTrack:
        if track_id >= 0:
            return self.tracks.setdefault(track_id, RefTrack(track_id))
        best, best_d = None, self.cfg.gate_m / 2.0
        for key, tr in self.tracks.items():
            if key < PROVISIONAL_KEY and tr.seen and tr.seen[-1] < self.scan:
                d = math.hypot(wx - tr.last_xy[0], wy - tr.last_xy[1])
                if d <= best_d:
                    best, best_d = tr, d
        if best is None:
            best = self.tracks.setdefault(self.next_anon, RefTrack(self.next_anon))
            self.next_anon -= 1
        return best

    def update(self, targets, px: float, py: float, heading: float):
        """One valid scan; returns (the key of each target, None: skipped; the unconfirmed returns)."""
        cfg = self.cfg
        self.scan += 1
        c, s = math.cos(heading), math.sin(heading)
        keys, provisional = [], []
        for tg in targets:
            if not (math.isfinite(tg.range_m) and math.isfinite(tg.forward_m) and math.isfinite(tg.lateral_m)):
                keys.append(None)
                continue
            f0, l0 = (tg.outline_m or ((tg.forward_m, tg.lateral_m),))[0]
            wx, wy = px + f0 * c - l0 * s, py + f0 * s + l0 * c
            tr = self._track_for(tg.track_id, wx, wy)
            keys.append(tr.key)
            anon = tr.key < PROVISIONAL_KEY
            need = cfg.confirm_m + 1 if anon else cfg.confirm_m
            if tr.confirmed:
                tr.seen = [self.scan]
            else:
                gate = cfg.gate_m / 2.0 if anon else cfg.gate_m
                if tr.seen and math.hypot(wx - tr.last_xy[0], wy - tr.last_xy[1]) > gate:
                    tr.seen = []
                tr.seen = [i for i in tr.seen if i > self.scan - max(cfg.confirm_n, need)] + [self.scan]
            tr.last_xy = (wx, wy)
            tr.top_hi = min(tr.top_hi, tg.top_m)
            if not tr.confirmed and len(tr.seen) >= need:
                tr.confirmed = True
            if not tr.confirmed:
                provisional.append((wx, wy, max(cfg.min_radius_m, tg.range_m * self.tan_half_beam)))
        return keys, provisional


def _target(fwd: float, lat: float, tid: int, top: float) -> RadarTarget:
    rng = math.hypot(fwd, lat)
    return RadarTarget(rng, math.atan2(lat, fwd), lat, fwd, abs(lat), tid, ((fwd, lat),) * 4, top, fwd)


#: a scan: targets as (spot, jitter forward, jitter lateral, radar id or −1, top or inf, drop out)
_target_st = st.tuples(
    st.integers(0, 3), st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.sampled_from([-1, -1, 0, 1, 2]),
    st.sampled_from([math.inf, math.inf, 1.0, 2.5, 4.0]), st.booleans(),
)
_scans_st = st.lists(st.lists(_target_st, max_size=5), min_size=1, max_size=12)
_SPOTS = ((6.0, 0.0), (8.0, 2.0), (10.0, -1.5), (7.0, -3.0))


@settings(max_examples=60, deadline=None)
@given(scans=_scans_st, heading=st.floats(-math.pi, math.pi))
def test_the_compiled_tracks_follow_the_reference_rules(scans, heading):
    cfg = MemoryConfig()
    mem, ref = ObstacleMemory(cfg), RefTracks(cfg)
    c, s = math.cos(heading), math.sin(heading)
    for k, scan in enumerate(scans):
        px, py = 0.2 * k * c, 0.2 * k * s  # flying along the heading
        targets = []
        for spot, jf, jl, tid, top, bad in scan:
            f, lat = _SPOTS[spot][0] - 0.2 * k + jf, _SPOTS[spot][1] + jl
            tg = _target(f, lat, tid, top)
            targets.append(replace(tg, range_m=math.nan) if bad and tid < 0 else tg)
        frame = RadarFrame(0.1 * k, tuple(targets))
        mem.update_radar(frame, np.array((px, py, 3.0)), heading, 0.1 * k)
        keys, provisional = ref.update(targets, px, py, heading)
        assert mem._scan_keys == [NO_KEY if key is None else key for key in keys]
        assert np.allclose(mem.provisional, np.array(provisional).reshape(-1, 3))
    assert sorted(mem._index) == sorted(ref.tracks)
    for key, tr in ref.tracks.items():
        i = mem._index[key]
        snap = mem.track(key)
        assert snap.confirmed == tr.confirmed and int(mem.cols.keys[i]) == key
        assert mem.cols.seen[i, : mem.cols.seen_n[i]].tolist() == tr.seen
        assert np.allclose(mem.cols.last_xy[i], tr.last_xy) and mem.cols.top_hi[i] == tr.top_hi
        assert bool(mem.cols.threat[i]) == (tr.confirmed and bool(mem.cols.threat_rule[i]))


def test_target_rows_carry_id_outline_and_skip_flag():
    tg = replace(_target(5.0, 1.0, 7, 2.0), outline_m=((5.0, 1.0), (5.1, 0.5)))
    rows = target_rows(RadarFrame(0.0, (tg, replace(_target(3.0, 0.0, -1, math.inf), outline_m=()))))
    assert rows.shape == (2, N_TARGET_COLUMNS)
    assert rows[0, TR_ID] == 7 and rows[0, TR_NOUT] == 2 and rows[0, TR_OUT + 3] == 0.5
    assert rows[1, TR_NOUT] == 1 and rows[1, TR_OUT] == 3.0  # no outline: the nearest return alone
    with pytest.raises(ValueError, match="at most 4"):
        target_rows(RadarFrame(0.0, (replace(tg, outline_m=((1.0, 0.0),) * 5),)))


@pytest.mark.parametrize("pitch", [0.0, 0.2])  # level (top bounds hold) and tilted (they do not)
def test_the_radar_kernels_rows_give_what_the_frames_targets_give(pitch):
    """The loop hands the memory the radar kernel's rows of its own scan (no Python targets read);
    flying past a pole, a tree-sized cylinder and a box, the memory ends exactly as when it reads
    the frame's targets."""
    sc = load_scenario("scenarios/paper/segment1.toml")
    world = World.from_specs([
        CylinderSpec(type="cylinder", center_m=(12.0, 0.6), diameter_m=0.2, height_m=6.0),
        CylinderSpec(type="cylinder", center_m=(22.0, -1.5), diameter_m=2.5, height_m=4.0),
        BoxSpec(type="box", center_m=(34.0, 1.0), length_m=1.0, width_m=2.0, height_m=5.0, yaw_deg=20.0),
    ])
    radar = Radar(sc.vehicle.sensors.radar)
    a, b = ObstacleMemory(), ObstacleMemory()
    cp, sp = math.cos(pitch), math.sin(pitch)
    R = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    filed = 0
    for k in range(120):
        pos = np.array((0.35 * k, 0.0, 3.0))
        frame = radar.scan(world, pos, R, 0.1 * k)
        rows = radar.kernel_rows(frame)
        assert rows is not None and rows[1] == (pitch == 0.0)
        a.update_radar(frame, pos, 0.0, 0.1 * k, scan_rows=rows)
        b.update_radar(frame, pos, 0.0, 0.1 * k)
        a.classify(3.0)
        b.classify(3.0)
        assert a._scan_keys == b._scan_keys
        filed += sum(key != NO_KEY for key in a._scan_keys)
    assert filed > 0 and a.n > 0 and a.cols.confirmed[: len(a._index)].any()  # the flight saw and confirmed obstacles
    assert a.n == b.n and a.version == b.version and a._touched == b._touched
    for name in ("x", "y", "r", "t", "tix", "surf"):
        assert np.array_equal(getattr(a, name)[: a.n], getattr(b, name)[: b.n])
    for col_a, col_b in zip(a.cols, b.cols, strict=True):
        assert np.array_equal(col_a, col_b, equal_nan=col_a.dtype.kind == "f")
    assert radar.kernel_rows(RadarFrame(0.0, ())) is None  # not its scan: the targets are read
