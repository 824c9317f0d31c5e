"""Obstacle memory (avoidance/memory.py): M-of-N radar confirmation, world placement, merging,
expiry, the 3-D threat rule with hysteresis, and what the machine and the shield see."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.avoidance.memory import PROVISIONAL_KEY, MemoryConfig, ObstacleMemory
from sprayavoid.avoidance.memory_kernels import PRIOR
from sprayavoid.avoidance.memory_outline import LASER_CARVE_MARGIN_M, LASER_CARVE_RADIUS_M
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


def test_an_obstacle_is_flown_over_only_d_s_below_the_centre():
    """With ``keep_above_m`` = d_s the threshold is the lower of the body bottom and the centre
    less d_s (minus the margin): a 2 m tree under a 3 m flight with a 0.6 m deep body is flown
    over on the body's rule alone (threshold 2.15 m) but is a threat when d_s = 1 m is kept from
    the centre (threshold 1.75 m); a 1.5 m one is flown over either way."""
    tops = [target(6.0, 0.0, tid=0, top=2.0), target(6.0, 3.0, tid=1, top=1.5)]
    body_only = ObstacleMemory(MemoryConfig(body_bottom_m=0.6, vertical_margin_m=0.25))
    keep = ObstacleMemory(MemoryConfig(body_bottom_m=0.6, vertical_margin_m=0.25, keep_above_m=1.0))
    for i in range(2):
        scan(body_only, 0.1 * i, tops)
        scan(keep, 0.1 * i, tops)
    assert body_only.threat_keys() == set()
    assert keep.threat_keys() == {0} and [tr.key for tr in keep.flown_over()] == [1]
    # a body deeper than d_s below the centre decides again
    deep = ObstacleMemory(MemoryConfig(body_bottom_m=1.4, vertical_margin_m=0.25, keep_above_m=1.0))
    for i in range(2):
        scan(deep, 0.1 * i, tops)
    assert deep.threat_keys() == {0, 1}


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
    # the shield's own rows are the seen returns, the chords between them and the shadow of the
    # unseen depth (a footprint as deep as the tree is seen wide): never in the free space the
    # radar looked through — not before the near face, not beside the silhouette — and the far
    # side is covered
    pts, _ = mem.shield_obstacles(p, 25.0, 1.0)
    assert np.all(pts[:, 0] >= -1.0 - 0.02) and np.all(np.abs(pts[:, 1]) <= 1.0 + 0.05)
    assert np.all(pts[:, 0] <= 1.0 + 0.05) and pts[:, 0].max() > 0.6


def test_shadow_points_lie_behind_the_returns_along_the_ray():
    mem = ObstacleMemory(MemoryConfig(shadow_depth_m=0.5))
    for i in range(2):
        scan(mem, 0.1 * i, [target(4.0, 0.0)])
    assert sorted(np.round(mem.x[: mem.n], 6)) == [4.0, 4.5] and np.allclose(mem.y[: mem.n], 0.0)


def face(fwd: float, left: float, right: float, tid: int = 0) -> RadarTarget:
    """A flat face across the view at ``fwd``, from lateral ``right`` to ``left`` (outline:
    nearest, leftmost, rightmost, farthest forward)."""
    near = (fwd, 0.0) if right < 0.0 < left else (fwd, min((left, right), key=abs))
    outline = (near, (fwd, left), (fwd, right), (fwd, left))
    rng = math.hypot(*near)
    return RadarTarget(rng, math.atan2(near[1], near[0]), near[1], near[0], abs(near[1]), tid, outline, math.inf, fwd)


def test_a_face_is_remembered_as_deep_as_it_is_wide():
    """A 1.6 m box face seen head-on: the shadow of its unseen depth fills a 1.6 m deep
    footprint behind it (a square prior), so its far corners — met later from a side not seen —
    are covered by the shield's rows; nothing lies before the face or beside the silhouette."""
    mem = ObstacleMemory()
    for i in range(2):
        scan(mem, 0.1 * i, [face(5.0, 0.8, -0.8)])
    rows, _ = mem.shield_obstacles(np.zeros(3), 25.0, 0.0)
    assert rows[:, 0].min() >= 5.0 - 1e-9 and np.abs(rows[:, 1]).max() <= 0.8 + 1e-9
    assert rows[:, 0].max() == pytest.approx(6.6, abs=1e-6)
    for corner in ((6.6, 0.8), (6.6, -0.8), (5.8, 0.8), (6.6, 0.0)):  # far corners, side, back
        assert np.hypot(rows[:, 0] - corner[0], rows[:, 1] - corner[1]).min() <= 0.3
    # a narrow pole keeps at most the single shadow point shadow_depth_m behind its nearest return
    thin = ObstacleMemory()
    for i in range(2):
        scan(thin, 0.1 * i, [face(5.0, 0.1, -0.1)])
    assert thin.x[: thin.n].max() <= 5.3 + 1e-9
    # and the prior can be turned off (prior_depth_max_m ≤ shadow_depth_m)
    off = ObstacleMemory(MemoryConfig(prior_depth_max_m=0.0))
    for i in range(2):
        scan(off, 0.1 * i, [face(5.0, 0.8, -0.8)])
    assert off.x[: off.n].max() <= 5.3 + 1e-9


@pytest.mark.parametrize(("state", "engaged", "with_prior"), [
    ("q0", False, True), ("q3", True, False), ("q6", True, False), ("q8", True, False), ("q9", True, True),
    ("q10", True, True),
])
def test_the_shield_reads_the_depth_prior_except_while_sidestepping_and_passing(state, engaged, with_prior):
    """The shield's rows (sim.shield_input) hold the depth prior outside manoeuvres and on the
    return to the line behind the obstacle passed (q9, q10: its unseen side), not in q3–q8."""
    from types import SimpleNamespace

    from sprayavoid.sim.shield_input import shield_input

    mem = ObstacleMemory()
    for i in range(2):
        scan(mem, 0.1 * i, [face(5.0, 0.8, -0.8)])
    policy = SimpleNamespace(engaged=engaged, state=state, avoided=lambda: None)
    rows, _, _ = shield_input(mem, np.array([0.0, 0.0, 3.0]), 1.0, 1.0, policy, None)
    seen = mem.shield_obstacles(np.zeros(3), 25.0, 1.0, prior=False)[0]
    assert (len(rows) > len(seen)) == with_prior
    assert (rows[:, 0].max() == pytest.approx(6.6, abs=1e-6)) == with_prior  # the prior's far side


def test_the_heading_is_held_while_an_obstacle_is_within_the_body_reach():
    """sim.shield_input.hold_yaw: a remembered pole closer to the centre than the body's reach
    plus the margin holds the heading reference at the yaw the hold began with (a turn in place
    would sweep an arm into it); once it is farther, the hold ends."""
    from sprayavoid.control.guidance import GS_YAW_HOLD, GS_YAW_HOLD_ON, new_guidance_state
    from sprayavoid.sim.shield_input import YAW_HOLD_MARGIN_M, hold_yaw

    mem = ObstacleMemory(MemoryConfig(body_radius_m=0.69))
    for i in range(2):
        scan(mem, 0.1 * i, [target(0.7, 0.0, tid=0)])
    gs = new_guidance_state()
    yaw = math.radians(30.0)
    nav = np.zeros(13)
    nav[2], nav[6], nav[9] = 3.0, math.cos(yaw / 2.0), math.sin(yaw / 2.0)  # heading 30°
    assert hold_yaw(gs, mem, nav) and gs[GS_YAW_HOLD_ON] == 1.0
    assert gs[GS_YAW_HOLD] == pytest.approx(yaw)
    nav[9] = 0.0  # the yaw moved a little: the heading held stays the first one
    nav[6] = 1.0
    assert hold_yaw(gs, mem, nav) and gs[GS_YAW_HOLD] == pytest.approx(yaw)
    nav[0] = -(0.69 + YAW_HOLD_MARGIN_M + 0.05)  # backed away: the pole is out of reach
    assert not hold_yaw(gs, mem, nav) and gs[GS_YAW_HOLD_ON] == 0.0
    # with the tick's shield rows (a superset grown by a clearance) the answers are the same:
    # rows within reach ask the memory, rows all beyond it settle "no hold" without asking
    grown = mem.shield_obstacles(nav[:3], 25.0, 1.0, prior=True)[0]
    nav[0] = 0.0
    assert hold_yaw(gs, mem, nav, grown) and gs[GS_YAW_HOLD_ON] == 1.0
    nav[0] = -(0.69 + YAW_HOLD_MARGIN_M + 0.05)
    assert not hold_yaw(gs, mem, nav, grown) and gs[GS_YAW_HOLD_ON] == 0.0
    far = np.array([[10.0, 10.0, 1.0]])  # rows that put nothing near: the memory is not asked
    nav[0] = 0.0
    assert not hold_yaw(gs, mem, nav, far) and gs[GS_YAW_HOLD_ON] == 0.0


def test_a_later_look_through_the_shadow_drops_it():
    """A thin board seen face-on is guessed as deep as it is wide; seen later from the other side,
    the shadow points in front of the new nearest return (inside its azimuth span) are dropped."""
    mem = ObstacleMemory()
    for i in range(2):
        scan(mem, 0.1 * i, [face(5.0, 1.0, -1.0)])  # from the origin, heading east: x = 5, |y| ≤ 1
    assert mem.x[: mem.n].max() == pytest.approx(7.0)
    # from (12, 0) heading west the board's back face (x = 5.1) is 6.9 m ahead, across |y| ≤ 1
    for i in range(2, 4):
        scan(mem, 0.1 * i, [face(6.9, 1.0, -1.0)], pos=(12.0, 0.0, 3.0), heading=math.pi)
    mem.expire(0.4)
    x, y = mem.x[: mem.n], mem.y[: mem.n]
    # nothing remembered in the free space seen through: inside the wedge of the new look's rays
    # (from (12, 0) to the face, |azimuth| ≤ atan(1 / 6.9)) and nearer than the face; the shadow's
    # sides outside that wedge stay
    f, lat = 12.0 - x, -y
    seen_through = (np.abs(np.arctan2(lat, f)) <= math.atan2(1.0, 6.9) - 1e-9) & (f < 6.9 - 0.1)
    assert not np.any(seen_through)
    assert np.any(x > 5.5) and np.any(x <= 5.0 + 1e-6)


def test_the_prior_gives_way_where_the_vehicle_flies():
    """Depth-prior points within the body radius of the vehicle lie in free space: dropped."""
    mem = ObstacleMemory(MemoryConfig(body_radius_m=0.7))
    for i in range(2):
        scan(mem, 0.1 * i, [face(5.0, 0.8, -0.8)])
    prior = mem.surf[: mem.n] == PRIOR
    assert np.any(prior & (mem.x[: mem.n] > 6.0))
    mem.expire(0.2, np.array([6.6, 0.0, 3.0]))  # the vehicle behind the face (it flew round)
    x, y, kind = mem.x[: mem.n], mem.y[: mem.n], mem.surf[: mem.n]
    near = np.hypot(x - 6.6, y) < 0.7
    assert not np.any(near & (kind == PRIOR)) and np.any(kind == PRIOR)
    assert np.all(x[kind != PRIOR] <= 5.3 + 1e-9)  # what was seen stays


def test_a_side_laser_return_stands_for_a_wall_across_its_beam():
    """S2 (facing left, +y) reads a face 0.6 m away: the wall through the hit, across the beam,
    keeps the clearance along the whole face (a half-plane to the shield), not only at the hit."""
    from sprayavoid.avoidance.memory_config import LASER_KEY
    from sprayavoid.control.shield import SH_NONE, shield_velocity

    mem = ObstacleMemory(MemoryConfig())
    origins = np.array([[0.3, 0.3, 3.0], [-0.3, 0.3, 3.0], [0.3, -0.3, 3.0], [-0.3, -0.3, 3.0]])
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    frame = LaserFrame(0.2, 5.0, 0.6, 5.0, 5.0, 5.0)
    confirmed = (False, True, False, False)
    mem.update_lasers(frame, confirmed, origins, dirs, 0.2)
    rows, keys = mem.side_walls(frame, confirmed, origins, dirs, 1.1)
    assert rows.shape == (1, 3) and keys[0] == LASER_KEY  # no radar track there
    edge = lambda x, y: math.hypot(x - rows[0, 0], y - rows[0, 1]) - (rows[0, 2] - 1.1)  # noqa: E731
    # the face is y = 0.9 m, along x: the wall's edge lies on it to a few mm, 3 m either way of
    # the hit (S2 is on the back arm, x = -0.3 m)
    for x in (-3.3, -0.3, 0.0, 2.0, 2.7):
        assert abs(edge(x, 0.9)) < 5e-3
    # the vehicle (0, 0) is 0.9 m from the face, inside the 1.1 m clearance: flying along the
    # face is left alone, a sidestep toward it loses its component toward the face
    vx, vy, kind, *_ = shield_velocity(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, rows, 0.5, 3.0)
    assert kind == SH_NONE and (vx, vy) == (1.0, 0.0)
    vx, vy, kind, *_ = shield_velocity(0.0, 0.0, 0.5, 0.8, 0.0, 0.0, rows, 0.5, 3.0)
    assert kind != SH_NONE and vy < 0.01  # removed (to the shield's 1 mm tolerance on the path)
    assert vx == pytest.approx(0.5, abs=1e-3)  # the component along the face is kept
    # S1 and S3 (facing forward) make no wall; no confirmed return, no wall
    assert len(mem.side_walls(LaserFrame(0.3, 0.6, 5.0, 0.6, 5.0, 5.0), (True, False, True, False), origins, dirs,
                              1.1)[0]) == 0
    assert len(mem.side_walls(frame, (False, False, False, False), origins, dirs, 1.1)[0]) == 0


@pytest.mark.parametrize("seed", range(6))
def test_the_ticks_compiled_rows_are_the_views_composed(seed):
    """MemoryViews.tick_rows (one compiled pass: points, round circles, unconfirmed returns,
    walls, the relaxed track, the reach filter, the heading-hold question) gives exactly what
    its reference composition gives: shield_obstacles, the walls stacked on, the margin lifted
    from one track, rows_within, and hold_yaw's own question of the memory."""
    from sprayavoid.control.shield import rows_within
    from sprayavoid.sim.shield_input import _any_within

    rng = np.random.default_rng(seed)
    mem = ObstacleMemory(MemoryConfig(body_radius_m=0.7))
    poles = [(rng.uniform(3.0, 20.0), rng.uniform(-6.0, 6.0), tid) for tid in range(4)]
    for i in range(6):
        seen = [target(f - 0.5 * i, lat + rng.normal(0.0, 0.05), tid) for f, lat, tid in poles]
        seen.append(target(rng.uniform(1.0, 9.0), rng.uniform(-3.0, 3.0), tid=-1))  # unconfirmed
        scan(mem, 0.1 * i, seen, pos=(0.5 * i, 0.0, 3.0))
    assert len(mem.provisional) > 0 and len(mem.threat_keys()) == 4
    walls = np.array([[1003.0, 0.5, 1001.2], [-990.0, 2.0, 1001.2]])
    wall_keys = np.array([1, -1], dtype=np.int64)
    for _ in range(20):
        pos = np.array([rng.uniform(0.0, 15.0), rng.uniform(-5.0, 5.0), 3.0])
        keep, by, key = rng.uniform(0.5, 1.5), rng.uniform(0.0, 0.3), int(rng.integers(-1, 5))
        prior, reach, near_m = bool(rng.integers(2)), rng.uniform(1.0, 12.0), rng.uniform(0.2, 6.0)
        rows, keys, near = mem.tick_rows(pos, keep, prior, walls, wall_keys, key, by, reach, near_m)
        ref, ref_keys = mem.shield_obstacles(pos, 25.0, keep, prior=prior)
        ref, ref_keys = np.vstack((ref, walls)), np.concatenate((ref_keys, wall_keys))
        if key >= 0 and by > 0.0:
            ref = ref.copy()
            ref[ref_keys == key, 2] -= by
        ref, ref_keys = rows_within(ref, ref_keys, pos[0], pos[1], reach)
        assert np.array_equal(rows, ref) and np.array_equal(keys, ref_keys)
        ask = mem.shield_obstacles(pos, near_m, 0.0, prior=False)[0]
        assert near == _any_within(ask, pos, near_m)


def test_the_fits_memo_gives_the_fresh_answers():
    """disc_rows memoises the blob and circle fits per track (kept while the track's surface
    points are the same): along a memory that grows, merges and expires, every answer equals
    the one computed with an empty memo, and a track whose points did not change is not fitted
    again (its memo row is the one left from before)."""
    from sprayavoid.avoidance.memory_discs import disc_rows

    rng = np.random.default_rng(11)
    mem = ObstacleMemory(MemoryConfig(expiry_s=1.5))
    T = mem.MAX_TRACKS
    memo = (np.zeros(T, np.int64), np.full(T, -1, np.int64), np.zeros((0, 4)), np.zeros((T, 6)))
    poles = [(rng.uniform(4.0, 15.0), rng.uniform(-5.0, 5.0), tid) for tid in range(3)]
    reused = 0
    for i in range(40):
        seen = [target(f + rng.normal(0.0, 0.2), lat + rng.normal(0.0, 0.2), tid) for f, lat, tid in poles
                if (i + tid) % 4]  # each pole missed every fourth scan
        scan(mem, 0.1 * i, seen)
        mem.expire(0.1 * i)
        tix = np.array(sorted(mem._index[k] for k in mem.threat_keys() if k >= 0), dtype=np.int64)
        args = (mem.x, mem.y, mem.r, mem.tix, mem.surf, mem.n, tix, 0.75, 0.05, 5)
        before = memo[3].copy()
        blobs, rounds, start, length, pts = disc_rows(*args, *memo)
        fresh = disc_rows(*args, np.zeros(T, np.int64), np.full(T, -1, np.int64), np.zeros((0, 4)), np.zeros((T, 6)))
        assert np.array_equal(blobs, fresh[0], equal_nan=True) and np.array_equal(rounds, fresh[1], equal_nan=True)
        reused += sum(memo[1][t] == length[t] and np.array_equal(before[t], memo[3][t], equal_nan=True) for t in tix)
        memo = (start, length, pts, memo[3])
    assert reused > 0


# --- free-space carving of laser-only points ---------------------------------------------------
_ORIGINS = np.array([[0.3, 0.3, 3.0], [-0.3, 0.3, 3.0], [0.3, -0.3, 3.0], [-0.3, -0.3, 3.0]])
_DIRS = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
_MOUNTS = _ORIGINS - np.array([0.0, 0.0, 3.0])  # in the body frame, about the drone centre at (0, 0, 3)


def _pose(x=0.0, y=0.0, yaw=0.0, pitch=0.0):
    """(navigation estimate, rotation body → world) of the drone centre at (x, y, 3)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    R = np.array([[cy * cp, -sy, cy * sp], [sy * cp, cy, sy * sp], [-sp, 0.0, cp]])
    nav = np.zeros(13)
    nav[:3] = (x, y, 3.0)
    return nav, R


def _phantom(config: MemoryConfig | None = None) -> ObstacleMemory:
    """A memory holding one laser-only point 1.0 m ahead of S1 (a false return remembered)."""
    mem = ObstacleMemory(config or MemoryConfig())
    mem.update_lasers(LaserFrame(0.1, 1.0, 5.0, 5.0, 5.0, 5.0), (True, False, False, False), _ORIGINS, _DIRS, 0.1)
    assert mem.n == 1 and mem.carves() == mem.config.carve_lasers
    return mem


def _carve(mem, now, before, pose=None, before_pose=None, t=0.3):
    mem.carve_lasers(now, before, pose or _pose(), before_pose or _pose(), _MOUNTS, _DIRS)
    mem.expire(t)
    return mem.n


def test_two_laser_readings_through_a_laser_only_point_forget_it():
    """Free-space carving: S1 reads past its remembered point twice in a row (its maximum range,
    or a return farther on) — the point is gone; once is not enough, nor a reading that stops at it."""
    free, far = LaserFrame(0.3, 5.0, 5.0, 5.0, 5.0, 5.0), LaserFrame(0.2, 3.0, 5.0, 5.0, 5.0, 5.0)
    assert _carve(_phantom(), free, far) == 0
    at_it = LaserFrame(0.2, 1.0 + LASER_CARVE_MARGIN_M / 2, 5.0, 5.0, 5.0, 5.0)  # the surface is there
    assert _carve(_phantom(), free, at_it) == 1
    invalid = LaserFrame(0.2, 5.0, 5.0, 5.0, 5.0, 5.0, valid=False)  # a dropout says nothing
    assert _carve(_phantom(), free, invalid) == 1
    # the previous beam pointed elsewhere (the vehicle turned): one look through it only
    assert _carve(_phantom(), free, far, before_pose=_pose(yaw=0.5 * math.pi)) == 1
    # the beams passing beside it, farther than the carving radius; nearer than it, they carve
    beside = _pose(y=LASER_CARVE_RADIUS_M + 0.01)
    assert _carve(_phantom(), free, far, pose=beside, before_pose=beside) == 1
    near = _pose(y=LASER_CARVE_RADIUS_M - 0.01)
    assert _carve(_phantom(), free, far, pose=near, before_pose=near) == 0
    # a tilted beam (pitched 10°) passes over or under what stands there
    tilted = _pose(pitch=math.radians(10.0))
    assert _carve(_phantom(), free, far, pose=tilted, before_pose=tilted) == 1


def test_carving_leaves_radar_tracks_and_can_be_turned_off():
    free = LaserFrame(0.3, 5.0, 5.0, 5.0, 5.0, 5.0)
    assert _carve(_phantom(MemoryConfig(carve_lasers=False)), free, free) == 1
    # a laser return beside a confirmed radar track's point joins that track: the radar's, not carved
    mem = ObstacleMemory()
    for i in range(2):
        scan(mem, 0.1 * i, [target(1.55, 0.3, tid=0)])
    n = mem.n
    mem.update_lasers(LaserFrame(0.2, 1.2, 5.0, 5.0, 5.0, 5.0), (True, False, False, False), _ORIGINS, _DIRS, 0.2)
    assert not mem.carves()
    assert _carve(mem, free, free) == mem.n >= n


def test_machine_frame_and_extents_share_one_pass_with_the_same_answers():
    """With ``view_hints`` the machine frame's pass computes the extents' columns too (the loop's
    two views per tick, one kernel call): the answers are those of separate passes, the second
    view reads the kept rows while nothing moved, and a change of the memory, of the position or
    of the parameters computes them afresh."""
    import sprayavoid.avoidance.memory_views as mv

    def seen(hints):
        mem = ObstacleMemory(MemoryConfig(confirm_m=1, confirm_n=1))
        mem.view_hints = hints
        frames = [scan(mem, 0.1 * i, [target(8.0 - 0.3 * i, 0.4, 0), target(6.0, -1.5 - 0.1 * i, 1)]) for i in range(4)]
        return mem, frames[-1]

    calls = []
    kernel = mv.track_views
    mv.track_views = lambda *a: calls.append(a) or kernel(*a)
    try:
        p = np.array([0.5, 0.1, 3.0])
        shared, f1 = seen(((0.2, FOV, 30.0), (0.5, 15.0)))
        alone, f2 = seen(((0.0, 0.0, 0.0), (0.0, 0.0)))
        calls.clear()
        a_frame, a_ext = shared.machine_frame(f1, p, 0.05, 0.2, FOV, 30.0), shared.extents(p, 0.05, 0.5, 15.0)
        assert len(calls) == 1  # one pass for both views
        b_frame, b_ext = alone.machine_frame(f2, p, 0.05, 0.2, FOV, 30.0), alone.extents(p, 0.05, 0.5, 15.0)
        assert len(calls) == 3  # without the hints each view is its own pass
        assert a_frame == b_frame and a_ext == b_ext and len(a_ext) == 2 and len(a_frame.targets) == 2
        shared.extents(p + 0.1, 0.05, 0.5, 15.0)  # moved: afresh
        shared.extents(p + 0.1, 0.05, 0.5, 10.0)  # other parameters: afresh
        scan(shared, 1.0, [target(5.0, 0.4, 0)])
        shared.extents(p + 0.1, 0.05, 0.5, 10.0)  # the memory changed: afresh
        assert len(calls) == 6
    finally:
        mv.track_views = kernel


def _face_run(faces, face_x, ys):
    """Fly north along x = 0 past a face ``x = face_x(y)`` on the right, S4 (back-right arm, facing
    right: +x, east, for heading north) reading it at each y of ``ys``; returns the last beams' tuple
    (frame, confirmed, origins, directions) — :func:`~sprayavoid.sim.shield_input.laser_walls`'."""
    lasers = None
    for k, y in enumerate(ys):
        origins = np.array([[-0.3, y + 0.3, 3.0], [-0.3, y - 0.3, 3.0], [0.3, y + 0.3, 3.0], [0.3, y - 0.3, 3.0]])
        dirs = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
        frame = LaserFrame(0.1 * k, 5.0, 5.0, 5.0, face_x(y - 0.3) - 0.3, 5.0)
        confirmed = (False, False, False, True)
        lasers = (frame, confirmed, origins, dirs)
        faces.update(0.1 * k, lasers, confirmed)
    return lasers


def test_the_faces_a_side_laser_traces_are_walls_along_them():
    """sim.shield_input.FaceWalls: the hits of S4 in a row along a face met obliquely (converging
    with the path at 30°) give a wall whose edge lies on that face line — ahead of the last hit too,
    where the face goes on unseen — which stops the approach the wall across the beam
    (side_walls) lets through; a face parallel to the path gives the side wall; a run broken by a
    reading that does not agree starts again; a fit turned too far from across the beam is dropped."""
    from sprayavoid.control.shield import SH_NONE, shield_velocity
    from sprayavoid.sim.shield_input import FaceWalls

    mem = ObstacleMemory(MemoryConfig())
    slope = math.tan(math.radians(30.0))
    converging = lambda y: 1.6 - slope * y  # noqa: E731
    faces = FaceWalls()
    ys = [0.08 * k for k in range(8)]
    _face_run(faces, converging, ys)
    rows, _ = mem.walls_through(faces.walls(), 0.9)
    assert len(rows) == 1
    cx, cy, big_r = rows[0]
    edge = lambda x, y: math.hypot(x - cx, y - cy) - (big_r - 0.9)  # noqa: E731
    for y in (0.0, 0.5, 1.5, 2.5):  # on the face line, behind and ahead of the last hit (y ≈ 0.26)
        assert abs(edge(converging(y), y)) < 5e-3
    # the vehicle at the last position, asked to go on north at 0.76 m/s (0.38 m/s of it toward the
    # face): 1.1 m off the face line, within 0.9 m + its stop (full tank: 0.7 m/s²), the traced wall
    # takes that part away; the wall across the beam, square to it, does not
    walls, keys = faces.add_rows(None, None, 0.9, mem)
    vx, vy, kind, *_ = shield_velocity(0.0, ys[-1], 0.0, 0.76, 0.0, 0.76, walls, 0.5, 0.7)
    toward = vx * math.cos(math.radians(30.0)) + vy * 0.5
    assert kind != SH_NONE and toward < 0.05 and keys[0] < 0  # no radar track there: the laser's key
    square, _ = mem.side_walls(*_face_run(FaceWalls(), converging, ys), 0.9)
    assert shield_velocity(0.0, ys[-1], 0.0, 0.76, 0.0, 0.76, square, 0.5, 0.7)[2] == SH_NONE
    # parallel: the traced wall is the side wall (its normal along the beam)
    par = FaceWalls()
    _face_run(par, lambda y: 1.2, ys)
    ((hx, hy, _, _),) = par.walls()
    ((px, py, _),) = mem.walls_through(par.walls(), 0.9)[0]
    assert abs(py - hy) < 1e-9 and px > hx
    # a run broken (no agreeing reading) starts again: two hits 0.09 m apart are no base
    broken = FaceWalls()
    _face_run(broken, converging, ys[:3])
    broken.update(0.35, None, (False, False, False, False))
    _face_run(broken, converging, ys[3:5])
    assert broken.walls() == []
    # a fit turned further than FACE_MAX_TURN_RAD from across the beam (a face almost along it)
    steep = FaceWalls()
    _face_run(steep, lambda y: 0.5 + 8.0 * y, [0.02 * k for k in range(8)])
    assert steep.walls() == []
