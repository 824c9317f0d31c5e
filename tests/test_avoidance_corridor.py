"""Threat corridor (docs/method.md §6.2)."""

from __future__ import annotations

import math

from sprayavoid.avoidance.corridor import is_threat, is_usable, nearest_threat, threats
from sprayavoid.messages import RadarFrame, RadarTarget


def tg(rng, lat, fwd, min_abs, tid=1):
    return RadarTarget(rng, math.atan2(lat, fwd), lat, fwd, min_abs, tid)


def test_threat_iff_ahead_and_reaching_into_the_corridor():
    assert is_threat(tg(2.0, 0.5, 1.9, 0.5), 1.0)
    assert not is_threat(tg(2.0, 1.0, 1.7, 1.0), 1.0)  # exactly at the edge: not below d_s
    assert not is_threat(tg(2.0, 0.0, -2.0, 0.0), 1.0)  # behind
    assert not is_threat(tg(2.0, 0.0, 0.0, 0.0), 1.0)  # abeam (d_c = 0) counts as behind


def test_tilted_box_corner_counts_not_the_nearest_return():
    box = tg(2.0, 1.3, 1.5, 0.4)  # near face outside, corner inside
    assert is_threat(box, 1.0)
    assert not is_threat(tg(2.0, 0.4, 1.9, 1.3), 1.0)  # near return inside but nothing reaches in: not a threat


def test_corridor_width_is_configurable():
    t = tg(3.0, 1.5, 2.6, 1.5)
    assert not is_threat(t, 1.0) and is_threat(t, 2.0)


def test_nan_targets_are_no_data():
    assert not is_usable(tg(math.nan, 0.0, 1.0, 0.0))
    assert not is_threat(tg(2.0, 0.0, 2.0, math.nan), 1.0)
    assert not is_threat(tg(2.0, math.inf, 2.0, 0.0), 1.0)


def test_nearest_threat_and_invalid_frames():
    a, b, c = tg(3.0, 0.2, 3.0, 0.2, 1), tg(2.0, 0.5, 1.9, 0.5, 2), tg(1.0, 1.5, 0.5, 1.5, 3)
    frame = RadarFrame(0.0, (a, b, c))
    assert nearest_threat(frame, 1.0) is b  # c is nearer but outside the corridor
    assert threats(frame, 1.0) == (a, b)
    assert nearest_threat(RadarFrame(0.0, (a, b), valid=False), 1.0) is None
    assert threats(RadarFrame(0.0, (a,), valid=False), 1.0) == ()
    assert nearest_threat(RadarFrame(0.0, ()), 1.0) is None
