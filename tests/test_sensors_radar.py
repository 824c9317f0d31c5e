"""Radar S0: field of view, tilt, range, occlusion, per-obstacle targets (docs/method.md §4, Eqs 20–21)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.sensors.kernels import CULL_MARGIN_RAD, radar_kernel
from sprayavoid.sensors.radar import Radar, fov_grid
from sprayavoid.sensors.ray_geometry import VIEW_ATAN2_ERROR_RAD, VIEW_MARGIN_RAD, view_atan2
from sprayavoid.vehicle.sensor_specs import RadarConfig
from sprayavoid.world.obstacles import Box, Cylinder
from sprayavoid.world.specs import BoxSpec, CylinderSpec
from sprayavoid.world.world import World

DEG = math.pi / 180.0
MOUNT_X = 0.2  # default radar mount, body x, m


def rot_z(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(theta: float) -> np.ndarray:
    """Rotation about body y (left); positive θ turns the nose (body x) down in FLU."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def pole_at_bearing(bearing_deg: float, dist_m: float, radius_m: float, origin=(MOUNT_X, 0.0)) -> Cylinder:
    """A 6 m pole whose axis is at ``dist_m`` and ``bearing_deg`` (left positive) from ``origin``."""
    b = bearing_deg * DEG
    return Cylinder((origin[0] + dist_m * math.cos(b), origin[1] + dist_m * math.sin(b)), 2.0 * radius_m, 6.0)


@pytest.fixture(scope="module")
def radar() -> Radar:
    return Radar(RadarConfig())


LEVEL = np.eye(3)
P0 = np.array([0.0, 0.0, 3.0])  # drone centre; the radar is at (0.2, 0, 3)


# --- ray grid -----------------------------------------------------------------------------
def test_grid_includes_both_fov_edges(radar):
    assert radar.azimuths_rad.size == 51 and radar.elevations_rad.size == 21
    assert radar.n_rays == 51 * 21
    np.testing.assert_array_equal(np.degrees(radar.azimuths_rad)[[0, 25, -1]], [-25.0, 0.0, 25.0])
    np.testing.assert_allclose(np.degrees(radar.elevations_rad)[[0, -1]], [-10.0, 10.0])
    np.testing.assert_allclose(np.linalg.norm(radar.ray_directions_body, axis=1), 1.0)
    # a resolution that does not divide the FoV still includes the edges, spacing ≤ resolution
    g = fov_grid(25.0, 0.7)
    assert g[0] == -25.0 and g[-1] == 25.0 and np.diff(g).max() <= 0.7 + 1e-12


# --- FoV edges ----------------------------------------------------------------------------
# With a 1° grid the edge rays are exactly at ±25°. A pole is "at 24.9°" when it reaches 0.1°
# inside the edge (its inner tangent at 24.9°); "at 25.1°" when it lies wholly beyond (inner
# tangent at 25.1°). Angular radius 0.3° at 10 m (r ≈ 5.2 cm): the 25° ray crosses the first
# with 0.1° to spare and misses the second by 0.1° — well defined, whatever rounding.
RHO_DEG = 0.3
DIST = 10.0
R_POLE = DIST * math.sin(RHO_DEG * DEG)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_fov_edge_pole_reaching_24_9_deg_is_seen_at_the_edge_ray(radar, side):
    world = World([pole_at_bearing(side * (24.9 + RHO_DEG), DIST, R_POLE)])
    frame = radar.scan(world, P0, LEVEL, 0.0)
    assert len(frame.targets) == 1
    tg = frame.targets[0]
    assert tg.azimuth_rad == pytest.approx(side * 25.0 * DEG, abs=1e-12)  # the edge ray
    assert tg.lateral_m * side > 0.0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_fov_edge_pole_beyond_25_1_deg_is_not_seen(radar, side):
    world = World([pole_at_bearing(side * (25.1 + RHO_DEG), DIST, R_POLE)])
    frame = radar.scan(world, P0, LEVEL, 0.0)
    assert frame.valid and frame.nothing_seen


@pytest.mark.parametrize(("bearing", "seen"), [(24.9, True), (-24.9, True), (25.1, False), (-25.1, False)])
def test_fov_edge_thin_pole_centred_at_bearing_fine_grid(bearing, seen):
    # at 0.1° resolution a pole of angular radius 0.03° is seen iff its centre is in the FoV
    radar = Radar(RadarConfig(resolution_deg=0.1))
    world = World([pole_at_bearing(bearing, DIST, DIST * math.sin(0.03 * DEG))])
    frame = radar.scan(world, P0, LEVEL, 0.0)
    assert (len(frame.targets) == 1) is seen
    if seen:
        assert frame.targets[0].azimuth_rad == pytest.approx(bearing * DEG, abs=1e-9)


# --- vertical FoV and tilt ----------------------------------------------------------------
def test_low_obstacle_seen_only_when_nose_tilts_down(radar):
    # 0.5 m high box 10–12 m ahead of the radar at 3 m: its top is 11.8°–14° below the horizon
    world = World([Box((MOUNT_X + 11.0, 0.0), 2.0, 4.0, 0.5)])
    assert radar.scan(world, P0, LEVEL, 0.0).nothing_seen
    assert radar.scan(world, P0, rot_y(-5.0 * DEG), 0.0).nothing_seen  # nose up: farther away
    # nose down 5°: the lowest rays reach 15° down and hit its front face and top
    R = rot_y(5.0 * DEG)
    frame = radar.scan(world, P0, R, 0.0)
    assert len(frame.targets) == 1
    mount = radar.mount_world(P0, R)
    assert frame.targets[0].range_m == pytest.approx(math.hypot(MOUNT_X + 10.0 - mount[0], mount[2] - 0.5), rel=0.05)


def test_obstacle_near_the_lower_edge_is_lost_when_nose_tilts_up(radar):
    # 1.6 m box 10–11 m ahead: its top front edge is 7.97° below the radar, inside the FoV
    world = World([Box((MOUNT_X + 10.5, 0.0), 1.0, 4.0, 1.6)])
    assert len(radar.scan(world, P0, LEVEL, 0.0).targets) == 1
    assert radar.scan(world, P0, rot_y(-5.0 * DEG), 0.0).nothing_seen


def test_ground_is_not_reported(radar):
    frame = radar.scan(World(), P0, rot_y(30.0 * DEG), 0.0)  # every ray hits the ground
    assert frame.valid and frame.nothing_seen and frame.nearest() is None


def test_rays_follow_yaw_and_roll(radar):
    pole = Cylinder((0.0, 10.0), 0.5, 6.0)  # north of the drone
    world = World([pole])
    assert radar.scan(world, P0, LEVEL, 0.0).nothing_seen  # heading east: 90° off
    north = rot_z(math.pi / 2)
    frame = radar.scan(world, P0, north, 0.0)
    (tg,) = frame.targets
    assert tg.azimuth_rad == pytest.approx(0.0) and tg.range_m == pytest.approx(10.0 - MOUNT_X - 0.25, abs=1e-9)
    # a short pole seen level is lost when rolled 90° (the vertical FoV now spans the horizontal)
    short = World([Box((10.0, 3.0), 0.5, 0.5, 6.0)])  # bearing ≈ 17° left
    assert len(radar.scan(short, P0, LEVEL, 0.0).targets) == 1
    assert radar.scan(short, P0, rot_x(90.0 * DEG), 0.0).nothing_seen


# --- range, occlusion, multiple targets -----------------------------------------------------
@pytest.mark.parametrize(("front_m", "seen"), [(29.5, True), (29.99, True), (30.01, False), (30.5, False)])
def test_range_limit(radar, front_m, seen):
    world = World([Cylinder((MOUNT_X + front_m + 0.5, 0.0), 1.0, 6.0)])
    frame = radar.scan(world, P0, LEVEL, 0.0)
    assert (not frame.nothing_seen) is seen
    if seen:
        assert frame.targets[0].range_m == pytest.approx(front_m, abs=1e-9)


def test_nearer_obstacle_hides_farther_one(radar):
    near = Cylinder((MOUNT_X + 6.0, 0.0), 2.0, 6.0)  # ±9.6° wide, taller than every ray there
    far = Cylinder((MOUNT_X + 15.0, 0.0), 0.6, 6.0)
    frame = radar.scan(World([near, far]), P0, LEVEL, 0.0)
    assert [tg.track_id for tg in frame.targets] == [0]
    assert frame.targets[0].range_m == pytest.approx(5.0)
    # without the near one the far one is there
    alone = radar.scan(World([far]), P0, LEVEL, 0.0)
    assert [round(tg.range_m, 9) for tg in alone.targets] == [14.7]


def test_two_obstacles_give_two_targets_sorted_by_range(radar):
    left = pole_at_bearing(10.0, 12.0, 0.3)
    right = pole_at_bearing(-15.0, 8.0, 0.3)
    frame = radar.scan(World([left, right]), P0, LEVEL, 0.0)
    assert [tg.track_id for tg in frame.targets] == [1, 0]  # nearest first, ids = world indices
    r_tg, l_tg = frame.targets
    assert r_tg.range_m == pytest.approx(7.7, abs=1e-9) and r_tg.azimuth_rad == pytest.approx(-15.0 * DEG)
    assert l_tg.range_m == pytest.approx(11.7, abs=1e-9) and l_tg.azimuth_rad == pytest.approx(10.0 * DEG)
    assert l_tg.lateral_m > 0.0 > r_tg.lateral_m  # positive to the left
    assert frame.nearest() is r_tg


def test_targets_obey_eqs_20_21(radar):
    world = World.from_specs(
        [
            CylinderSpec(type="cylinder", center_m=(8.0, 2.0), diameter_m=0.5, height_m=6.0),
            BoxSpec(type="box", center_m=(14.0, -3.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_deg=-45.0),
        ]
    )
    frame = radar.scan(world, P0, rot_y(3.0 * DEG), 1.5)
    assert frame.t_s == 1.5 and len(frame.targets) == 2
    for tg in frame.targets:
        assert tg.lateral_m == pytest.approx(tg.range_m * math.sin(tg.azimuth_rad), abs=1e-12)  # Eq 20
        assert tg.forward_m == pytest.approx(tg.range_m * math.cos(tg.azimuth_rad), abs=1e-12)  # Eq 21
        assert abs(tg.azimuth_rad) <= 25.0 * DEG + 1e-12


def test_min_abs_lateral_sees_a_tilted_box_corner(radar):
    # docs/method.md §6.2: a box yawed −45° whose nearest return is off the centre line but whose far
    # corner reaches it. Drone at y = −0.35: nearest face is on the left, corner inside.
    box = Box((8.0, 0.0), 1.0, 0.4, 6.0, -45.0 * DEG)
    frame = radar.scan(World([box]), np.array([0.0, -0.35, 3.0]), LEVEL, 0.0)
    (tg,) = frame.targets
    assert tg.min_abs_lateral_m < abs(tg.lateral_m)
    # the footprint spans y ∈ [−0.495, 0.495]: the centre line y = −0.35 crosses it
    assert tg.min_abs_lateral_m <= 8.0 * math.tan(1.0 * DEG)


def test_min_abs_lateral_is_measured_in_the_heading_frame_from_the_centre(radar):
    # pole 2 m to the right of the centre line, ahead; drone heading north and pitched
    world = World([Cylinder((2.0 + 0.0, 12.0), 0.4, 6.0)])  # world x = right of a north heading
    R = rot_z(math.pi / 2) @ rot_y(4.0 * DEG)
    frame = radar.scan(world, P0, R, 0.0)
    (tg,) = frame.targets
    assert 1.8 - 1e-9 <= tg.min_abs_lateral_m <= 1.8 + 12.0 * math.tan(1.0 * DEG)
    explicit = radar.scan(world, P0, R, 0.0, heading_yaw_rad=math.pi / 2)
    assert explicit.targets[0].min_abs_lateral_m == tg.min_abs_lateral_m
    # a wrong heading gives a different centre line, hence a different offset
    skew = radar.scan(world, P0, R, 0.0, heading_yaw_rad=math.pi / 2 + 0.2)
    assert skew.targets[0].min_abs_lateral_m != pytest.approx(tg.min_abs_lateral_m, abs=1e-3)


# --- compiled scan against a numpy reference -------------------------------------------------
def _reference_scan(radar: Radar, world: World, p: np.ndarray, R: np.ndarray, psi: float):
    dirs = radar.ray_directions_body @ R.T
    origin = p + R @ np.asarray(radar.config.position_m)
    dist = np.full(len(dirs), np.inf)
    idx = np.full(len(dirs), -1)
    for i, u in enumerate(dirs):
        best, who = math.inf, -1
        for k, ob in enumerate(world.obstacles):
            t = ob.ray_hit(origin, u, radar.config.range_m)
            if t < best:
                best, who = t, k
        dist[i], idx[i] = best, who
    az = np.arctan2(radar.ray_directions_body[:, 1], radar.ray_directions_body[:, 0])
    out = {}
    for k in set(idx.tolist()) - {-1}:
        rays = np.flatnonzero(idx == k)
        j = rays[np.argmin(dist[rays])]
        hits = origin + dist[rays, None] * dirs[rays] - p
        lat = np.abs(-math.sin(psi) * hits[:, 0] + math.cos(psi) * hits[:, 1])
        out[k] = (dist[j], az[j], lat.min())
    return out


def test_scan_matches_python_reference_on_random_poses(radar):
    world = World.from_specs(
        [
            CylinderSpec(type="cylinder", center_m=(0.0, -3.0), diameter_m=0.2, height_m=6.0),
            BoxSpec(type="box", center_m=(10.0, -3.0), length_m=2.0, width_m=2.0, height_m=6.0),
            CylinderSpec(type="cylinder", center_m=(-10.0, -9.0), diameter_m=0.75, height_m=6.0),
            BoxSpec(type="box", center_m=(15.0, -9.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_deg=-45.0),
        ]
    )
    rng = np.random.default_rng(42)
    n_targets = 0
    for _ in range(12):
        p = np.array([rng.uniform(-22, 5), rng.uniform(-11, 0), rng.uniform(1, 5)])
        psi = rng.uniform(-0.6, 0.6)
        R = rot_z(psi) @ rot_y(rng.uniform(-0.2, 0.2)) @ rot_x(rng.uniform(-0.2, 0.2))
        frame = radar.scan(world, p, R, 0.0, heading_yaw_rad=psi)
        ref = _reference_scan(radar, world, p, R, psi)
        assert sorted(tg.track_id for tg in frame.targets) == sorted(ref)
        for tg in frame.targets:
            d0, az, lat = ref[tg.track_id]
            assert tg.range_m == pytest.approx(d0, abs=1e-9)
            assert tg.azimuth_rad == pytest.approx(az, abs=1e-12)
            assert tg.min_abs_lateral_m == pytest.approx(lat, abs=1e-9)
        n_targets += len(frame.targets)
    assert n_targets >= 8


@settings(max_examples=150, deadline=None)
@given(
    st.floats(-30.0, 30.0), st.floats(-30.0, 30.0), st.floats(0.3, 8.0), st.floats(-math.pi, math.pi),
    st.floats(-0.75, 0.75), st.floats(-0.75, 0.75), st.integers(0, 2**32 - 1),
)
def test_in_view_prefilter_never_drops_an_obstacle_a_ray_hits(x, y, z, psi, pitch, roll, seed):
    """The scan against the obstacles :func:`in_view` keeps equals the scan against all of them,
    bit for bit, for any pose (tilts up to 43°, past the wedge test's 40° limit) and field."""
    rng = np.random.default_rng(seed)
    specs = []
    for _ in range(int(rng.integers(1, 12))):
        c = (float(rng.uniform(-35, 35)), float(rng.uniform(-35, 35)))
        if rng.random() < 0.5:
            specs.append(CylinderSpec(type="cylinder", center_m=c, diameter_m=float(rng.uniform(0.1, 3.0)),
                                      height_m=float(rng.uniform(0.5, 12.0))))
        else:
            specs.append(BoxSpec(type="box", center_m=c, length_m=float(rng.uniform(0.3, 4.0)),
                                 width_m=float(rng.uniform(0.3, 4.0)), height_m=float(rng.uniform(0.5, 12.0)),
                                 yaw_deg=float(rng.uniform(-90, 90))))
    obs, edges = World.from_specs(specs).packed
    radar = Radar(RadarConfig())
    R = rot_z(psi) @ rot_y(pitch) @ rot_x(roll)
    p = np.array([x, y, z])
    args = (radar._dirs_b, radar._az_b, R, p, radar._mount, math.cos(psi), math.sin(psi), radar._range, obs, edges,
            radar._n_el, radar._el_step)
    assert np.array_equal(radar_kernel(*args, True), radar_kernel(*args, False))


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e3, 1e3, allow_nan=False), st.floats(-1e3, 1e3, allow_nan=False))
def test_view_atan2_is_within_its_bound_and_the_culling_margins_cover_it(y, x):
    """The radar's culling angles (:func:`view_atan2`) are within their bound of atan2, and the
    margins the culls widen by are far wider, so a scan's hits never depend on the approximation
    (the test above checks the scans bit for bit)."""
    exact = math.atan2(y, x) if (x, y) != (0.0, 0.0) else 0.0
    err = abs(view_atan2(y, x) - exact)
    assert min(err, abs(err - 2.0 * math.pi)) <= VIEW_ATAN2_ERROR_RAD  # ±π are the same direction
    assert CULL_MARGIN_RAD >= 50.0 * VIEW_ATAN2_ERROR_RAD and VIEW_MARGIN_RAD >= 50.0 * VIEW_ATAN2_ERROR_RAD


def test_bad_pose_shapes_are_rejected(radar):
    with pytest.raises(ValueError):
        radar.scan(World(), np.zeros(2), LEVEL, 0.0)
    with pytest.raises(ValueError):
        radar.scan(World(), P0, np.eye(2), 0.0)


def test_off_centre_radar_lateral_from_radar_corridor_from_centre_line():
    # a radar mounted 0.3 m left of the centre: d_b is measured from the radar (Eq 20), the
    # corridor offset from the vehicle's centre line (docs/method.md §6.2)
    radar = Radar(RadarConfig(position_m=(0.2, 0.3, 0.0)))
    world = World([Box((10.0, 0.0), 1.0, 3.0, 6.0)])  # face x = 9.5 across the centre line
    (tg,) = radar.scan(world, P0, LEVEL, 0.0).targets
    assert tg.azimuth_rad == 0.0 and tg.lateral_m == 0.0 and tg.range_m == pytest.approx(9.3)
    # returns on the face lie at lateral 0.3 + 9.3 tan(φ) from the centre line, φ on the 1° grid
    expected = min(abs(0.3 + 9.3 * math.tan(k * DEG)) for k in range(-25, 26) if abs(0.3 + 9.3 * math.tan(k * DEG)) <= 1.5)
    assert tg.min_abs_lateral_m == pytest.approx(expected, abs=1e-9)
    assert expected > 0.02  # (measured from the radar it would be 0)
    pole = World([Cylinder((10.0, 0.0), 0.2, 6.0)])  # on the centre line, 0.3 m right of the radar
    (tg,) = radar.scan(pole, P0, LEVEL, 0.0).targets
    assert tg.lateral_m < -0.15
    assert tg.min_abs_lateral_m <= 0.1 + 1e-9


def test_top_bound_is_not_lowered_by_a_nearer_obstacle_in_the_ray_above(radar):
    """The top bound of an obstacle comes from the ray above its highest return, which passed
    over it — unless something nearer stopped that ray first. Measured (campaign seed 20261229,
    sparse field 761, full tank): a 0.23 m pole 17 m ahead stopped the ray above a 2.3 m tree's
    highest return in one column; the bound read 1.0 m, the memory kept the tree's highest return
    (2.01 m) and the tree was flown over with 0.07 m between the landing gear and its crown."""
    tree = Cylinder((29.28, 24.71), 1.99, 2.3)
    pole = Cylinder((16.86, 21.9), 0.23, 3.2)
    pos = np.array([0.021, 18.0, 3.0])
    R = np.array([[0.99935, -0.009457, 0.034799], [0.009467, 0.999955, -0.000104], [-0.034796, 0.000433, 0.999394]])
    alone = {tg.track_id: tg for tg in radar.scan(World([tree]), pos, R, 0.0, heading_yaw_rad=0.0).targets}
    both = {tg.track_id: tg for tg in radar.scan(World([pole, tree]), pos, R, 0.0, heading_yaw_rad=0.0).targets}
    assert 2.3 <= alone[0].top_m <= 2.3 + 29.0 * math.tan(1.0 * DEG) + 0.05
    assert both[1].top_m >= 2.3  # an upper bound still (it was 2.01 before the fix)
