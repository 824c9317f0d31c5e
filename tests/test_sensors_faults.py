"""Sensor noise and faults: seeded, reproducible, off by default (docs/method.md §4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.messages import LaserFrame
from sprayavoid.sensors.faults import SensorFaults
from sprayavoid.sensors.laser import Lasers
from sprayavoid.sensors.noise import SensorNoise
from sprayavoid.sensors.radar import Radar
from sprayavoid.world.obstacles import Box, Cylinder
from sprayavoid.world.world import World

HALF_FOV = math.radians(25.0)
R_LEVEL = np.eye(3)

NOISY = SensorNoise(
    radar_range_sigma_m=0.05,
    radar_azimuth_sigma_deg=0.5,
    laser_range_sigma_m=0.02,
    dropout_prob=0.1,
    false_return_prob=0.1,
    stuck_prob=0.05,
    stuck_duration_s=0.3,
)


def world() -> World:
    return World([Cylinder((8.0, 0.5), 0.4, 6.0), Box((12.0, -2.0), 1.0, 0.4, 6.0, -math.pi / 4), Box((1.0, 2.0), 3.0, 0.5, 6.0)])


def run(noise: SensorNoise | None, seed: int | None, n: int = 60):
    """Fly east past the obstacles and record both sensors' frames at 10 Hz."""
    radar = Radar()
    lasers = Lasers(None, 0.5, math.pi / 4)
    w = world()
    rng = None if seed is None else np.random.default_rng(seed)
    frames = []
    for i in range(n):
        t = 0.1 * i
        p = np.array([-2.0 + 0.15 * i, 0.0, 3.0])
        frames.append((radar.scan(w, p, R_LEVEL, t, rng=rng, noise=noise), lasers.read(w, p, R_LEVEL, t, rng=rng, noise=noise)))
    return frames


def test_noise_off_is_identical_to_noiseless_and_draws_nothing():
    clean = run(None, None)
    rng = np.random.default_rng(3)
    state = rng.bit_generator.state
    radar, lasers, w = Radar(), Lasers(None, 0.5, math.pi / 4), world()
    off = SensorNoise()
    assert not off.enabled
    for i, (r_clean, l_clean) in enumerate(clean):
        p = np.array([-2.0 + 0.15 * i, 0.0, 3.0])
        assert radar.scan(w, p, R_LEVEL, 0.1 * i, rng=rng, noise=off) == r_clean
        assert lasers.read(w, p, R_LEVEL, 0.1 * i, rng=rng, noise=off) == l_clean
    assert rng.bit_generator.state == state
    # the clean run does see things, so the comparison is not vacuous
    assert sum(len(r.targets) for r, _ in clean) > 20 and any(not lf.is_max(2) for _, lf in clean)


def test_enabled_noise_needs_a_generator():
    with pytest.raises(ValueError, match="Generator"):
        Radar().scan(world(), np.zeros(3), R_LEVEL, 0.0, rng=None, noise=NOISY)


def test_same_seed_same_readings_different_seed_different():
    a = run(NOISY, 11)
    b = run(NOISY, 11)
    c = run(NOISY, 12)
    assert a == b
    assert a != c
    assert a != run(None, None)


def test_dropout_gives_invalid_empty_frames():
    drop = SensorNoise(dropout_prob=1.0)
    for r, lf in run(drop, 0, n=10):
        assert not r.valid and r.nothing_seen
        assert not lf.valid and all(lf.is_max(i) for i in (1, 2, 3, 4))


def test_dropout_rate_is_respected():
    frames = run(SensorNoise(dropout_prob=0.3), 5, n=400)
    rate = np.mean([not r.valid for r, _ in frames])
    assert 0.22 < rate < 0.38


def test_stuck_sensor_repeats_its_last_frame_with_new_time_stamps():
    stuck = SensorNoise(stuck_prob=1.0, stuck_duration_s=1.0)
    frames = run(stuck, 0, n=30)
    clean = run(None, None, n=30)
    first_r, first_l = frames[0]
    assert first_r == clean[0][0] and first_l == clean[0][1]
    for i, (r, lf) in enumerate(frames):
        assert r.targets == first_r.targets and r.t_s == pytest.approx(0.1 * i)
        assert (lf.d1_m, lf.d2_m, lf.d3_m, lf.d4_m) == (first_l.d1_m, first_l.d2_m, first_l.d3_m, first_l.d4_m)
    # the truth changed meanwhile
    assert clean[-1][0].targets != first_r.targets


def test_stuck_ends_after_its_duration():
    faults = SensorFaults()
    rng = np.random.default_rng(0)
    once = SensorNoise(stuck_prob=1.0, stuck_duration_s=0.25)
    mk = lambda t, d: LaserFrame(t, d, 5.0, 5.0, 5.0, 5.0)  # noqa: E731
    assert faults.lasers(mk(0.0, 1.0), once, rng).d1_m == 1.0  # freezes on its first frame
    assert faults.lasers(mk(0.1, 2.0), once, rng).d1_m == 1.0
    assert faults.lasers(mk(0.2, 3.0), once, rng).d1_m == 1.0
    # still enabled (so the fault memory is consulted) but with no further freezing
    no_more = SensorNoise(stuck_prob=0.0, false_return_prob=1e-12)
    assert faults.lasers(mk(0.3, 4.0), no_more, rng).d1_m == 4.0  # 0.3 ≥ 0 + 0.25: thawed
    faults.reset()
    assert faults.last_frame is None and faults.stuck_until_s == -math.inf


def test_false_returns():
    fr = SensorNoise(false_return_prob=1.0)
    radar, lasers = Radar(), Lasers(None, 0.5, math.pi / 4)
    rng = np.random.default_rng(9)
    for i in range(50):
        f = radar.scan(World(), np.zeros(3), R_LEVEL, 0.1 * i, rng=rng, noise=fr)
        (tg,) = f.targets
        assert tg.track_id == -1 and 0.0 < tg.range_m <= 30.0 and abs(tg.azimuth_rad) <= HALF_FOV
        assert tg.lateral_m == pytest.approx(tg.range_m * math.sin(tg.azimuth_rad))
        lf = lasers.read(World(), np.zeros(3), R_LEVEL, 0.1 * i, rng=rng, noise=fr)
        assert sum(not lf.is_max(k) for k in (1, 2, 3, 4)) == 1


def test_gaussian_radar_noise_statistics_and_eqs_20_21():
    noise = SensorNoise(radar_range_sigma_m=0.1, radar_azimuth_sigma_deg=0.5)
    radar = Radar()
    w = World([Cylinder((10.0, 0.0), 1.0, 6.0)])
    truth = radar.scan(w, np.zeros(3) + [0, 0, 3], R_LEVEL, 0.0).targets[0]
    rng = np.random.default_rng(1)
    tgs = [radar.scan(w, np.array([0.0, 0.0, 3.0]), R_LEVEL, 0.0, rng=rng, noise=noise).targets[0] for _ in range(2000)]
    dr = np.array([t.range_m - truth.range_m for t in tgs])
    da = np.degrees([t.azimuth_rad - truth.azimuth_rad for t in tgs])
    assert abs(dr.mean()) < 0.01 and 0.09 < dr.std() < 0.11
    assert abs(da.mean()) < 0.05 and 0.45 < da.std() < 0.55
    for t in tgs[:50]:
        assert t.lateral_m == pytest.approx(t.range_m * math.sin(t.azimuth_rad))
        assert t.forward_m == pytest.approx(t.range_m * math.cos(t.azimuth_rad))
        assert t.track_id == 0 and t.min_abs_lateral_m >= 0.0


def test_laser_noise_only_on_returns_and_clipped():
    noise = SensorNoise(laser_range_sigma_m=0.5)
    faults = SensorFaults()
    rng = np.random.default_rng(2)
    readings = []
    for i in range(500):
        f = faults.lasers(LaserFrame(0.1 * i, 0.2, 4.8, 5.0, 2.0, 5.0), noise, rng)
        readings.append((f.d1_m, f.d2_m, f.d3_m, f.d4_m))
    d = np.array(readings)
    assert d.min() >= 0.0 and d.max() <= 5.0
    assert (d[:, 0] == 0.0).any() and (d[:, 1] == 5.0).any()  # clipped at both ends
    assert np.all(d[:, 2] == 5.0)  # no return stays exactly max
    assert abs(d[:, 3].mean() - 2.0) < 0.08 and 0.42 < d[:, 3].std() < 0.58
