"""Obstacle memory (avoidance/memory.py): M-of-N radar confirmation, world placement, merging,
expiry, the 3-D threat rule with hysteresis, and what the machine and the shield see."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.avoidance.memory import PROVISIONAL_KEY, MemoryConfig, ObstacleMemory
from sprayavoid.messages import LaserFrame, RadarFrame, RadarTarget
from sprayavoid.mission.scenario import load_scenario
from sprayavoid.sensors.radar import Radar
from sprayavoid.world.world import World

FOV = math.radians(25.0)


def target(fwd: float, lat: float, tid: int = 0, top: float = math.inf) -> RadarTarget:
    """A point-like target at (fwd, lat) from the drone centre (radar mount at the centre)."""
    rng = math.hypot(fwd, lat)
    return RadarTarget(rng, math.atan2(lat, fwd), lat, fwd, abs(lat), tid, ((fwd, lat),) * 4, top, fwd)


def scan(mem: ObstacleMemory, t: float, targets, pos=(0.0, 0.0, 3.0), heading=0.0, valid=True) -> RadarFrame:
    frame = RadarFrame(t, tuple(targets), valid)
    mem.update_radar(frame, np.array(pos), heading, t)
    mem.classify(pos[2])
    return frame


def test_a_single_return_is_not_confirmed_two_of_three_are():
    mem = ObstacleMemory(MemoryConfig(confirm_m=2, confirm_n=3))
    f = scan(mem, 0.0, [target(8.0, 0.0)])
    assert mem.threat_keys() == set() and mem.n == 0
    assert len(mem.provisional) == 1  # the shield may brake for it this scan, nothing else
    assert mem.machine_frame(f, np.zeros(3), 0.0, 0.0, FOV, 30.0).targets == ()
    rows, keys = mem.shield_obstacles(np.zeros(3), 25.0, 1.0)
    assert list(keys) == [PROVISIONAL_KEY]
    scan(mem, 0.1, [])  # a miss in between: still 2 of 3
    f = scan(mem, 0.2, [target(7.8, 0.0)])
    assert mem.threat_keys() == {0} and mem.n > 0
    assert [tg.track_id for tg in mem.machine_frame(f, np.zeros(3), 0.0, 0.0, FOV, 30.0).targets] == [0]


def test_spurious_returns_at_random_places_never_confirm():
    rng = np.random.default_rng(3)
    mem = ObstacleMemory()
    for i in range(200):
        r, az = rng.uniform(0.5, 30.0), rng.uniform(-FOV, FOV)
        f = scan(mem, 0.1 * i, [target(r * math.cos(az), r * math.sin(az), tid=-1)])
        assert mem.machine_frame(f, np.zeros(3), 0.0, 0.0, FOV, 30.0).targets == ()
    assert mem.threat_keys() == set() and mem.n == 0


def test_points_are_placed_in_the_world_with_the_navigation_estimate():
    mem = ObstacleMemory(MemoryConfig(shadow_depth_m=0.0))
    # heading north (90°) from (10, 5): 4 m ahead, 1 m to the left is (9, 9)
    for i in range(2):
        scan(mem, 0.1 * i, [target(4.0, 1.0)], pos=(10.0, 5.0, 3.0), heading=math.pi / 2)
    assert mem.n == 1
    assert (mem.x[0], mem.y[0]) == pytest.approx((9.0, 9.0))


def test_an_obstacle_out_of_view_stays_known_and_expires():
    mem = ObstacleMemory(MemoryConfig(expiry_s=5.0))
    for i in range(3):
        scan(mem, 0.1 * i, [target(5.0, 0.0)])
    f = scan(mem, 0.3, [])  # not seen any more (below the vertical field of view, say)
    seen = mem.machine_frame(f, np.zeros(3), 0.0, 0.0, FOV, 30.0).targets
    assert [tg.track_id for tg in seen] == [0] and seen[0].range_m == pytest.approx(5.0)
    mem.expire(4.0)
    assert mem.n == 1
    mem.expire(6.0)
    assert mem.n == 0


def test_points_of_one_track_merge():
    mem = ObstacleMemory(MemoryConfig(merge_m=0.3, shadow_depth_m=0.0))
    for i in range(5):
        scan(mem, 0.1 * i, [target(5.0 + 0.05 * i, 0.0)])
    assert mem.n == 1


def test_threat_rule_in_3d_with_hysteresis():
    cfg = MemoryConfig(body_bottom_m=0.6, vertical_margin_m=0.3, hysteresis_m=0.1)
    mem = ObstacleMemory(cfg)
    # threshold at 3 m altitude: 3 − 0.6 − 0.3 = 2.1 m
    for i in range(2):
        scan(mem, 0.1 * i, [target(6.0, 0.0, tid=0, top=1.9), target(6.0, 3.0, tid=1, top=2.2)])
    # a track starts as a threat (its top unknown) and stops being one only clearly below 2.1 m
    assert mem.threat_keys() == {1}
    assert [tr.key for tr in mem.flown_over()] == [0]
    # the vehicle sinks 15 cm: the threshold moves to 1.95 m, but the flown-over one stays so
    mem.classify(2.85)
    assert mem.threat_keys() == {1}
    mem.classify(3.15)  # threshold 2.25: 2.2 is within the hysteresis of a threat: still one
    assert mem.threat_keys() == {1}
    mem.classify(3.3)  # threshold 2.4: clearly below now
    assert mem.threat_keys() == set()


def test_a_flown_over_obstacle_is_a_threat_as_soon_as_it_reaches_the_threshold():
    """The hysteresis is on the safe side only: a non-threat whose top bound reaches the threshold
    (the vehicle sank) is a threat at once, so the vertical margin is never eaten into."""
    cfg = MemoryConfig(body_bottom_m=0.6, vertical_margin_m=0.3, hysteresis_m=0.1)
    mem = ObstacleMemory(cfg)
    for i in range(2):
        scan(mem, 0.1 * i, [target(6.0, 0.0, tid=0, top=1.9)])  # threshold at 3 m: 2.1 m
    assert mem.threat_keys() == set()
    mem.classify(2.95)  # threshold 2.05: still above the bound
    assert mem.threat_keys() == set()
    mem.classify(2.79)  # threshold 1.89: the bound 1.9 reaches it
    assert mem.threat_keys() == {0}
    mem.classify(2.88)  # back up: a threat stays one until the bound is 0.1 m below the threshold
    assert mem.threat_keys() == {0}
    mem.classify(2.91)  # threshold 2.01: 1.9 < 1.91
    assert mem.threat_keys() == set()


def test_a_laser_return_makes_its_obstacle_a_threat():
    mem = ObstacleMemory()
    for i in range(2):
        scan(mem, 0.1 * i, [target(3.0, 0.0, tid=0, top=1.0)])
    assert mem.threat_keys() == set()
    frame = LaserFrame(0.2, 2.9, 5.0, 5.0, 5.0, 5.0)
    mem.update_lasers(frame, (True, False, False, False), np.zeros((4, 3)), np.tile([1.0, 0.0, 0.0], (4, 1)), 0.2)
    mem.classify(3.0)
    assert mem.threat_keys() == {0}


def test_extents_and_blobs_of_a_seen_tree():
    """A 2 m tree seen by the real radar from one side: the extent covers the seen face, the
    planning blob (a circle fitted to the arc) covers the side not yet seen."""
    sc = load_scenario("scenarios/paper/segment1.toml")
    from sprayavoid.world.specs import CylinderSpec

    world = World.from_specs([CylinderSpec(type="cylinder", center_m=(0.0, 0.0), diameter_m=2.0, height_m=6.0)])
    radar = Radar(sc.vehicle.sensors.radar)
    mem = ObstacleMemory()
    for i in range(20):
        p = np.array([-8.0 + 0.2 * i, 0.3, 3.0])
        f = radar.scan(world, p, np.eye(3), 0.1 * i)
        mem.update_radar(f, p, 0.0, 0.1 * i)
        mem.classify(3.0)
    p = np.array([-4.0, 0.3, 3.0])
    (ext,) = mem.extents(p, 0.0, 0.5, 15.0)
    assert ext.forward_min_m == pytest.approx(3.0, abs=0.1)  # the near face, 1 m before the centre
    assert ext.lateral_min_m < -0.5 and ext.lateral_max_m > 0.5
    rows, keys = mem.shield_obstacles(p, 25.0, 1.0, blobs=True)
    blob = rows[-1]
    # the blob (radius = row − clearance) covers the whole tree, the far side included, and not
    # much more
    radius = blob[2] - 1.0
    assert math.hypot(blob[0], blob[1]) + 1.0 <= radius + 0.1 and radius < 2.0
    # the shield's own rows are the seen returns, the chords between them and the shadows 0.3 m
    # behind the nearest returns: on or inside the surface, never in free space
    pts, _ = mem.shield_obstacles(p, 25.0, 1.0)
    d = np.hypot(pts[:, 0], pts[:, 1])
    assert np.all(d <= 1.0 + 1e-6) and np.all(d > 0.5)


def test_shadow_points_lie_behind_the_returns_along_the_ray():
    mem = ObstacleMemory(MemoryConfig(shadow_depth_m=0.5))
    for i in range(2):
        scan(mem, 0.1 * i, [target(4.0, 0.0)])
    assert sorted(np.round(mem.x[: mem.n], 6)) == [4.0, 4.5] and np.allclose(mem.y[: mem.n], 0.0)
