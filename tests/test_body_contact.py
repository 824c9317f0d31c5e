"""Whole-body contact and clearance in 3-D (issue 15): the body model of the vehicle file, the
compiled contact and clearance kernels, the safety metrics and summary keys built on them."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from sprayavoid.errors import ConfigError
from sprayavoid.metrics.safety import clearance, pack_footprints, rotation_matrices, safety_metrics
from sprayavoid.metrics.summary import compute_metrics
from sprayavoid.metrics.trajectory import Trajectory
from sprayavoid.mission.waypoints import Mission
from sprayavoid.sysid.profile import default_profile
from sprayavoid.vehicle.body import (
    BODY_SAMPLE_M,
    PART_NAMES,
    body_clearance_kernel,
    body_contact,
    body_contact_kernel,
    body_model,
    build_body,
)
from sprayavoid.vehicle.body_kernels import CHUNK_CELL_M, body_chunks
from sprayavoid.vehicle.params import load_vehicle
from sprayavoid.world.kernels import pack
from sprayavoid.world.obstacles import Box, Cylinder

Z = 3.0  # flight altitude of the hand-placed cases, m


@pytest.fixture(scope="module")
def body(vehicle):
    return body_model(vehicle)


def quat_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def rows_at(pos, euler=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Dense-log rows (t, x, y, z, vx, vy, vz, qw, qx, qy, qz) for poses."""
    p = np.atleast_2d(np.asarray(pos, dtype=float))
    e = np.broadcast_to(np.asarray(euler, dtype=float), p.shape)
    rows = np.zeros((len(p), 11))
    rows[:, 0] = np.arange(len(p)) * 0.005
    rows[:, 1:4] = p
    rows[:, 7:11] = [quat_from_euler(*ei) for ei in e]
    return rows


def parts_touching(body, pos, euler, obstacles) -> set[str]:
    """Names of the parts touching any of the world obstacles at one pose (compiled kernel)."""
    obs, edges = pack(obstacles)
    m = body_contact_kernel(np.array([pos], float), np.array([euler], float), body.points, body.prims, body.reach_m, obs, edges)
    mask = int(np.bitwise_or.reduce(m[0]))
    return {name for c, name in enumerate(PART_NAMES) if mask & (1 << c)}


def first_part(body, pos, obstacles, euler=(0.0, 0.0, 0.0)) -> str | None:
    obs, edges = pack(obstacles)
    hit = body_contact(rows_at([pos], euler), body, obs, edges)
    return None if hit is None else hit.part


# --- the paper vehicle's body ------------------------------------------------------------------
def test_paper_body_parts_and_extents(vehicle, body) -> None:
    assert body.parts == PART_NAMES
    tank = body.part_points("tank")
    assert tank[:, 2].min() == pytest.approx(-0.5) and tank[:, 2].max() == pytest.approx(-0.3)
    assert np.abs(tank[:, :2]).max() == pytest.approx(0.2)
    gear = body.part_points("gear")
    assert gear[:, 2].min() == pytest.approx(-0.6)  # skids 0.1 m below the tank
    rotor = body.part_points("rotor")
    assert np.all(rotor[:, 2] == 0.0)
    assert np.hypot(rotor[:, 0], rotor[:, 1]).max() == pytest.approx(0.5 + 0.19)
    assert vehicle.rotor_radius_m == 0.19
    arm = body.part_points("arm")
    assert np.hypot(arm[:, 0], arm[:, 1]).max() == pytest.approx(0.5) and np.all(arm[:, 2] == 0.0)
    assert body.reach_m >= np.linalg.norm(body.points, axis=1).max()


def test_box_samples_are_no_farther_apart_than_the_spacing() -> None:
    b = build_body(0.5, tank=((0.0, 0.0, -0.4), (0.4, 0.4, 0.2)))
    tank = b.part_points("tank")
    # every point of the box surface is within spacing/√2 of a sample: probe random surface points
    rng = np.random.default_rng(1)
    probe = rng.uniform(-1, 1, (2000, 3)) * [0.2, 0.2, 0.1]
    axis = rng.integers(0, 3, 2000)
    probe[np.arange(2000), axis] = np.sign(probe[np.arange(2000), axis]) * np.array([0.2, 0.2, 0.1])[axis]
    probe += [0.0, 0.0, -0.4]
    d = np.min(np.linalg.norm(probe[:, None, :] - tank[None, :, :], axis=2), axis=1)
    assert d.max() <= BODY_SAMPLE_M / math.sqrt(2) + 1e-12


# --- hand-placed contacts, one per part -----------------------------------------------------
def test_box_under_the_tank(body) -> None:
    # a small block under the tank's front half, away from the boom (x ±0.015) and the gear
    post = Box((0.1, 0.0), 0.1, 0.1, Z - 0.45)  # top 0.05 m above the tank bottom (z − 0.5)
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [post]) == {"tank"}
    assert first_part(body, (0, 0, Z), [post]) == "tank"
    low = Box((0.1, 0.0), 0.1, 0.1, Z - 0.51)  # top 1 cm below the tank bottom: nothing there
    assert first_part(body, (0, 0, Z), [low]) is None


def test_the_paper_case_tree_under_the_line_hits_the_tank(body) -> None:
    # a 2.7 m tree under a line flown at 3 m: the arms pass above, the tank (bottom 2.5 m) hits
    tree = Cylinder((0.0, 0.0), 0.3, 2.7)
    parts = parts_touching(body, (0, 0, 3.0), (0, 0, 0), [tree])
    assert "tank" in parts and "arm" not in parts and "rotor" not in parts
    assert first_part(body, (0, 0, 3.0), [tree]) == "tank"
    arms_only = build_body(0.5)
    assert first_part(arms_only, (0, 0, 3.0), [tree]) is None


def test_pole_grazing_a_rotor_disc(body) -> None:
    # the front-left rotor's centre is at (l cos α, l sin α); a tall 0.1 m pole just outside it
    c = np.array([0.5 * math.cos(math.pi / 4), 0.5 * math.sin(math.pi / 4)])
    u = c / np.linalg.norm(c)
    graze = Cylinder(tuple(c + u * (0.19 + 0.05 - 0.005)), 0.1, 6.0)  # 5 mm into the disc
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [graze]) == {"rotor"}
    assert first_part(body, (0, 0, Z), [graze]) == "rotor"
    clear = Cylinder(tuple(c + u * (0.19 + 0.05 + 0.005)), 0.1, 6.0)  # 5 mm outside
    assert first_part(body, (0, 0, Z), [clear]) is None


def test_low_post_under_the_gear(body) -> None:
    post = Cylinder((0.3, 0.3), 0.04, Z - 0.55)  # under the left skid, top 5 cm above its bottom
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [post]) == {"gear"}
    assert first_part(body, (0, 0, Z), [post]) == "gear"


def test_post_under_the_boom_end(body) -> None:
    post = Cylinder((0.0, 0.55), 0.02, Z - 0.52)  # boom bottom at z − 0.535
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [post]) == {"boom"}


def test_thin_pole_through_the_hub_is_an_arm_first(body) -> None:
    pole = Cylinder((0.0, 0.0), 0.02, 6.0)
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [pole]) == {"arm", "tank", "boom"}
    assert first_part(body, (0, 0, Z), [pole]) == "arm"  # part order decides


def test_top_just_below_the_lowest_part_is_no_contact(body) -> None:
    wide = Box((0.0, 0.0), 3.0, 3.0, Z - 0.6 - 1e-3)  # 1 mm below the skids
    assert first_part(body, (0, 0, Z), [wide]) is None
    touching = Box((0.0, 0.0), 3.0, 3.0, Z - 0.6 + 1e-3)
    assert first_part(body, (0, 0, Z), [touching]) == "gear"
    assert parts_touching(body, (0, 0, Z), (0, 0, 0), [touching]) == {"gear"}


def test_attitude_turns_the_body(body) -> None:
    # rolled 30° right-wing-down (positive roll): the right rotor dips 0.5 sin 30° × sin α lower
    c = np.array([0.5 * math.cos(math.pi / 4), -0.5 * math.sin(math.pi / 4)])  # front-right rotor
    stub = Box(tuple(c), 0.05, 0.05, Z - 0.1)
    assert first_part(body, (0, 0, Z), [stub]) is None
    assert "rotor" in parts_touching(body, (0, 0, Z), (math.radians(30.0), 0.0, 0.0), [stub])
    assert first_part(body, (0, 0, Z), [stub], euler=(math.radians(30.0), 0.0, 0.0)) == "rotor"


def test_first_contact_row_and_obstacle(body) -> None:
    obstacles = [Cylinder((50.0, 0.0), 0.2, 6.0, "far"), Cylinder((2.0, 0.0), 0.2, 2.55, "low")]
    xs = np.linspace(0.0, 2.0, 201)
    rows = rows_at(np.column_stack((xs, np.zeros_like(xs), np.full_like(xs, Z))))
    obs, edges = pack(obstacles)
    hit = body_contact(rows, body, obs, edges)
    assert hit is not None and hit.obstacle == 1 and hit.part == "tank"
    # the tank's front face (x + 0.2) meets the pole's surface (1.9)
    assert rows[hit.row, 1] == pytest.approx(1.7, abs=0.011)
    assert body_contact(rows[: hit.row], body, obs, edges) is None


# --- compiled vs a simple reference -------------------------------------------------------------
SMALL = build_body(
    0.5, rotor_radius_m=0.19, tank=((0.0, 0.0, -0.4), (0.4, 0.4, 0.2)),
    gear=[((0.0, 0.3, -0.58), (0.8, 0.03, 0.04))], boom=[((0.0, 0.0, -0.52), (0.03, 1.2, 0.03))], spacing_m=0.04,
)


def reference(body, pos, euler, polys):
    """Part masks and min clearance by plain numpy/shapely over the same sample points."""
    R = rotation_matrices(np.array([euler]))[0]
    world = np.asarray(pos) + body.points @ R.T
    part_of = np.repeat(body.prims[:, 6].astype(int), body.prims[:, 5].astype(int))
    masks = []
    for poly, h in polys:
        inside = shapely.intersects_xy(poly, world[:, 0], world[:, 1])  # boundary included
        inside &= (world[:, 2] >= 0.0) & (world[:, 2] <= h)
        masks.append(int(np.bitwise_or.reduce(np.where(inside, 1 << part_of, 0))))
    return masks, float(np.min(clearance(world, polys)))


shapes = st.one_of(
    st.builds(lambda x, y, r: Point(x, y).buffer(r, 16), st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(0.02, 0.5)),
    st.builds(
        lambda x, y, a, b, yaw: affinity.rotate(box(x - a, y - b, x + a, y + b), yaw, origin=(x, y)),
        st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(0.02, 0.6), st.floats(0.02, 0.6), st.floats(0.0, 180.0),
    ),
    # a non-convex L shape (split into triangles by pack_footprints)
    st.builds(
        lambda x, y: Polygon([(x, y), (x + 0.8, y), (x + 0.8, y + 0.2), (x + 0.2, y + 0.2), (x + 0.2, y + 0.8), (x, y + 0.8)]),
        # no subnormal corners: a body point at x = 0 on an edge at x = 1e-308 is "on the boundary"
        # to the kernel and just outside to shapely (found by Hypothesis, session 15)
        st.floats(-1.2, 0.5, allow_subnormal=False), st.floats(-1.2, 0.5, allow_subnormal=False),
    ),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    shapes, st.floats(2.2, 3.4),
    st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-math.pi, math.pi),
)
def test_compiled_matches_reference(poly, height, roll, pitch, yaw) -> None:
    pos, euler = (0.0, 0.0, Z), (roll, pitch, yaw)
    polys = [(poly, height)]
    want_masks, want_clear = reference(SMALL, pos, euler, polys)
    obs, edges, owner = pack_footprints(polys)
    got = body_contact_kernel(np.array([pos]), np.array([euler]), SMALL.points, SMALL.prims, SMALL.reach_m, obs, edges)
    assert int(np.bitwise_or.reduce(got[0])) == want_masks[0]
    d, i, k, p = body_clearance_kernel(np.array([pos]), np.array([euler]), SMALL.points, SMALL.prims, SMALL.reach_m, obs, edges)
    assert d == pytest.approx(want_clear, abs=1e-9)
    # the dense-log (quaternion) path agrees with the Euler path
    hit = body_contact(rows_at([pos], euler), SMALL, obs, edges)
    assert (hit is not None) == (want_masks[0] != 0)
    if hit is not None:
        assert hit.part == PART_NAMES[min(c for c in range(5) if want_masks[0] & (1 << c))]
        assert owner[hit.obstacle] == 0


def test_clearance_search_over_many_samples_matches_brute_force() -> None:
    rng = np.random.default_rng(7)
    n = 60
    pos = np.column_stack((rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(1.5, 4.0, n)))
    eul = rng.uniform(-0.5, 0.5, (n, 3))
    polys = [(Point(0.5, 0.0).buffer(0.3, 16), 3.0), (box(-2.0, -1.0, -1.5, 1.0), 2.0)]
    obs, edges, owner = pack_footprints(polys)
    d, i, k, p = body_clearance_kernel(pos, eul, SMALL.points, SMALL.prims, SMALL.reach_m, obs, edges)
    brute = [min(reference(SMALL, pos[j], eul[j], polys)[1], math.inf) for j in range(n)]
    assert d == pytest.approx(min(brute), abs=1e-9)
    assert i == int(np.argmin(brute)) or brute[i] == pytest.approx(d, abs=1e-9)


def test_body_chunks_partition_each_primitive_within_their_radius(body) -> None:
    """The clearance search's chunks: every sample point once, in its own primitive's rows, and
    within its chunk's radius of the chunk's centre (so skipping a chunk on that bound is exact)."""
    pts, chunks, spans = body_chunks(body.points, body.prims, CHUNK_CELL_M)
    assert pts.shape == body.points.shape and int(chunks[:, 5].sum()) == len(body.points)
    for q, prim in enumerate(body.prims):
        j0, cnt = int(prim[4]), int(prim[5])
        mine = chunks[spans[q, 0] : spans[q, 0] + spans[q, 1]]
        assert int(mine[:, 5].sum()) == cnt and mine[0, 4] == j0
        got = np.unique(pts[j0 : j0 + cnt], axis=0)
        assert np.array_equal(got, np.unique(body.points[j0 : j0 + cnt], axis=0))
        for c in mine:
            rows = pts[int(c[4]) : int(c[4]) + int(c[5])]
            assert np.all(np.linalg.norm(rows - c[:3], axis=1) <= c[3])
            assert c[3] <= CHUNK_CELL_M * math.sqrt(3.0) + 1e-9


def test_clearance_search_of_the_full_body_matches_brute_force(body) -> None:
    """The vehicle's own body (thousands of points), samples passing a pole and a box."""
    rng = np.random.default_rng(11)
    n = 25
    pos = np.column_stack((rng.uniform(-2.5, 2.5, n), rng.uniform(-2.0, 2.0, n), rng.uniform(2.0, 3.5, n)))
    eul = rng.uniform(-0.4, 0.4, (n, 3))
    polys = [(Point(0.4, 0.1).buffer(0.15, 16), 4.0), (affinity.rotate(box(-2.2, -0.8, -1.6, 0.6), 30.0), 2.5)]
    obs, edges, _ = pack_footprints(polys)
    d, i, _, _ = body_clearance_kernel(pos, eul, body.points, body.prims, body.reach_m, obs, edges)
    brute = [reference(body, pos[j], eul[j], polys)[1] for j in range(n)]
    assert d == pytest.approx(min(brute), abs=1e-9) and brute[i] == pytest.approx(d, abs=1e-9)


# --- safety metrics and summary ---------------------------------------------------------------
def straight(x0, x1, n=801, y=0.0, z=Z):
    x = np.linspace(x0, x1, n)
    return np.linspace(0.0, (x1 - x0) / 3.5, n), np.column_stack((x, np.full(n, y), np.full(n, z)))


def test_collisions_by_part_and_first_contact(body) -> None:
    t, pos = straight(-5.0, 15.0, 4001)
    tree = (Point(0.0, 0.0).buffer(0.3, 32), 2.7)  # under the line: tank, boom and skids hit it
    post = (Point(8.0, 0.3).buffer(0.02, 32), Z - 0.55)  # under the left skid only
    eul = np.zeros_like(pos)
    r = safety_metrics(t, pos, eul, [tree, post], arm_length_m=0.5, safe_distance_m=1.0, body=body)
    assert r.collisions == 2
    assert r.collisions_by_part["tank"] == 1 and r.collisions_by_part["gear"] == 2
    assert r.collisions_by_part["arm"] == 0 and r.collisions_by_part["rotor"] == 0
    assert set(r.collisions_by_part) == set(PART_NAMES)
    assert r.collision_obstacles == (0, 1)
    assert r.min_body_clearance_m == 0.0
    # the tank's front face (x + 0.2) meets the tree (surface x = −0.3) first; the skids (front
    # x + 0.4, inner side y = 0.285) only at x = −0.494
    assert r.first_collision_part == "tank" and r.first_collision_obstacle == 0
    assert r.first_collision_t_s == pytest.approx((-0.3 - 0.2 + 5.0) / 3.5, abs=0.003)
    assert r.collisions_by_part["boom"] == 1
    # the arms alone fly over both
    arms = safety_metrics(t, pos, eul, [tree, post], arm_length_m=0.5, safe_distance_m=1.0)
    assert arms.collisions == 0 and arms.first_collision_part is None
    # the paper's centre clearance does not depend on the body model
    assert arms.min_clearance_m == r.min_clearance_m and arms.min_clearance_obstacle == r.min_clearance_obstacle


def test_body_clearance_passing_a_pole(body) -> None:
    t, pos = straight(-5.0, 5.0, 1001)  # x steps of 1 cm, x = 0 included
    pole = (Point(0.0, 1.5).buffer(0.1, 32), 6.0)  # a footprint vertex points at the vehicle
    r = safety_metrics(t, pos, np.zeros_like(pos), [pole], arm_length_m=0.5, safe_distance_m=1.0, body=body)
    assert r.collisions == 0 and r.first_collision_part is None
    assert r.min_clearance_m == pytest.approx(1.4, abs=1e-9)
    # the boom's end (y = 0.6) is the body's widest point: 1.5 − 0.1 − 0.6 (to within the
    # samples: the boom's 3 cm end face is sampled at x = ±5 mm, ±15 mm)
    assert 0.8 - 1e-9 <= r.min_body_clearance_m <= 0.8 + 1e-3
    assert r.min_body_clearance_part == "boom" and r.min_body_clearance_obstacle == 0
    assert abs(r.min_body_clearance_t_s - t[500]) <= 0.03 / 3.5


def test_summary_names_part_and_obstacles(body) -> None:
    t, pos = straight(-5.0, 5.0, 2001)
    traj = Trajectory(t=t, pos=pos, euler=np.zeros_like(pos), spraying=np.zeros(len(t), bool), leg=np.zeros(len(t), int))
    mission = Mission(waypoints=np.array([[-5.0, 0.0, 0.0], [-5.0, 0.0, Z], [5.0, 0.0, Z]]), speed_mps=3.5, path_gap_m=3.0)
    obstacles = [(Point(0.0, 0.0).buffer(0.3, 32), 2.7), (Point(0.0, 3.0).buffer(0.2, 32), 6.0)]
    out = compute_metrics(traj, mission, obstacles, arm_length_m=0.5, safe_distance_m=1.0, body=body, obstacle_names=["tree", ""])
    assert out["contact_part"] == "tank" and out["contact_obstacle"] == "tree"
    assert out["collisions"] == 1 and out["min_body_clearance_m"] == 0.0
    assert out["min_body_clearance_part"] == "tank" and out["min_body_clearance_obstacle"] == "tree"
    assert out["min_clearance_obstacle"] == "tree"
    free = compute_metrics(traj, mission, obstacles[1:], arm_length_m=0.5, safe_distance_m=1.0, body=body, obstacle_names=[""])
    assert free["contact_part"] is None and free["contact_obstacle"] is None and free["collisions"] == 0
    assert free["min_clearance_obstacle"] == 0 and free["min_body_clearance_obstacle"] == 0  # unnamed: the index
    assert free["min_body_clearance_m"] == pytest.approx(3.0 - 0.2 - 0.6, abs=1e-3)
    none = compute_metrics(traj, mission, [], arm_length_m=0.5, safe_distance_m=1.0, body=body)
    assert none["min_body_clearance_m"] is None and none["min_clearance_obstacle"] is None


# --- the vehicle file's body fields ---------------------------------------------------------------
def write(tmp_path, text):
    p = tmp_path / "v.toml"
    p.write_text(text)
    return p


def body_free(vehicle_text: str) -> str:
    return vehicle_text[: vehicle_text.index("[body]")]


def test_body_is_not_part_of_the_dynamics_hash(tmp_path, vehicle, vehicle_text) -> None:
    bare = load_vehicle(write(tmp_path, body_free(vehicle_text)))
    assert bare.body.gear == () and bare.body.boom == () and bare.body.rotor_radius_m is None
    assert bare.rotor_radius_m == pytest.approx(0.38 * 0.5)  # the default
    assert bare.dynamics_hash() == vehicle.dynamics_hash()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a loop-code warning is not the point here
        assert default_profile(vehicle).vehicle.dynamics_hash == vehicle.dynamics_hash()  # not stale


def test_rotors_must_not_overlap(tmp_path, vehicle_text) -> None:
    p = write(tmp_path, vehicle_text.replace("rotor_radius_m = 0.19", "rotor_radius_m = 0.4"))
    with pytest.raises(ConfigError) as e:
        load_vehicle(p)
    msg = e.value.format()
    assert str(p) in msg and "body.rotor_radius_m" in msg and "overlap" in msg and "(0, 0.354]" in msg
    assert load_vehicle(write(tmp_path, vehicle_text.replace("rotor_radius_m = 0.19", "rotor_radius_m = 0.35")))


@pytest.mark.parametrize(
    ("old", "new", "fragments"),
    [
        ("rotor_radius_m = 0.19", "rotor_radius_m = -0.1", ("body.rotor_radius_m", "greater than 0")),
        ("rotor_radius_m = 0.19", "rotor_radius_m = 'big'", ("body.rotor_radius_m",)),
        ("size_m = [0.8, 0.03, 0.04]", "size_m = [0.8, 0.0, 0.04]", ("body.gear[0]", "size_m", "(0, 10]")),
        ("center_m = [0.0, 0.0, -0.52]", "center_m = [0.0, 0.0, -20.0]", ("body.boom[0]", "center_m", "[-10, 10]")),
        ("center_m = [0.0, 0.0, -0.52]", "center_m = [0.0, -0.52]", ("body.boom[0].center_m",)),
        ("[body]", "[body]\nfairing = 1", ("body.fairing", "unknown key", "rotor_radius_m")),
        (
            "size_m = [0.03, 1.2, 0.03]", "size_m = [0.03, 1.2, 0.03]\ncolour = 'red'",
            ("body.boom[0].colour", "unknown key", "center_m"),
        ),
    ],
)
def test_bad_body_fields(tmp_path, vehicle_text, old, new, fragments) -> None:
    assert old in vehicle_text
    p = write(tmp_path, vehicle_text.replace(old, new, 1))
    with pytest.raises(ConfigError) as e:
        load_vehicle(p)
    msg = e.value.format()
    assert str(p) in msg
    for frag in fragments:
        assert frag in msg, msg
