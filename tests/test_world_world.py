"""World: compiled ray and distance kernels against pure-Python references; field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from sprayavoid.world.field import Field
from sprayavoid.world.obstacles import Box, Cylinder, Obstacle, PolygonPrism
from sprayavoid.world.specs import BoxSpec, CylinderSpec, FieldSpec
from sprayavoid.world.world import World

INF = math.inf

SEGMENT3 = [
    CylinderSpec(type="cylinder", center_m=(0.0, -3.0), diameter_m=0.2, height_m=6.0),
    BoxSpec(type="box", center_m=(10.0, -3.0), length_m=2.0, width_m=2.0, height_m=6.0),
    CylinderSpec(type="cylinder", center_m=(-10.0, -9.0), diameter_m=0.75, height_m=6.0),
    BoxSpec(type="box", center_m=(15.0, -9.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_deg=-45.0),
]


def mixed_world() -> World:
    return World(
        [
            Cylinder((0.0, 0.0), 1.0, 6.0),
            Box((6.0, 2.0), 2.0, 1.0, 3.0, math.radians(30.0)),
            PolygonPrism([(-6.0, -3.0), (-3.0, -4.0), (-2.0, -1.0), (-4.0, 0.5), (-6.5, -1.0)], 4.0),
            Cylinder((3.0, -6.0), 2.5, 1.5),
            Box((-5.0, 6.0), 0.4, 3.0, 8.0, math.radians(-60.0)),
        ]
    )


# --- an independent reference: intersect each face separately ------------------------------
def _face_reference(o: Obstacle, origin: np.ndarray, u: np.ndarray) -> float:
    """First hit by testing each face (sides, top, bottom) on its own; tolerant point tests."""
    tol = 1e-9
    ts: list[float] = []
    h = o.height_m
    fp = o.footprint

    def on_cap(t: float) -> bool:
        q = origin + t * u
        if isinstance(o, Cylinder):
            return math.hypot(q[0] - o.center_m[0], q[1] - o.center_m[1]) <= o.radius_m + tol
        return fp.distance(Point(q[0], q[1])) <= tol

    if u[2] != 0.0:
        for zc in (0.0, h):
            t = (zc - origin[2]) / u[2]
            if t >= 0.0 and on_cap(t):
                ts.append(t)
    if isinstance(o, Cylinder):
        dx, dy = origin[0] - o.center_m[0], origin[1] - o.center_m[1]
        a = u[0] ** 2 + u[1] ** 2
        if a > 0.0:
            b = 2.0 * (dx * u[0] + dy * u[1])
            c = dx * dx + dy * dy - o.radius_m**2
            disc = b * b - 4.0 * a * c
            if disc >= 0.0:
                for t in ((-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)):
                    if t >= 0.0 and -tol <= origin[2] + t * u[2] <= h + tol:
                        ts.append(t)
    else:
        v = np.asarray(o.vertices_m)
        for i in range(len(v)):
            p0, p1 = v[i], v[(i + 1) % len(v)]
            e = p1 - p0
            n = np.array([e[1], -e[0]])
            den = n @ u[:2]
            if den == 0.0:
                continue
            t = n @ (p0 - origin[:2]) / den
            if t < 0.0:
                continue
            q = origin + t * u
            s = (q[:2] - p0) @ e / (e @ e)
            if -tol <= s <= 1.0 + tol and -tol <= q[2] <= h + tol:
                ts.append(t)
    return min(ts) if ts else INF


def _random_rays(rng: np.random.Generator, n: int, world: World) -> tuple[np.ndarray, np.ndarray]:
    o = np.column_stack((rng.uniform(-12, 12, n), rng.uniform(-12, 12, n), rng.uniform(-1, 10, n)))
    u = rng.normal(size=(n, 3))
    u[: n // 2, 2] *= 0.1  # many nearly horizontal rays, like the sensors'
    # a third aimed near an obstacle (its bounding circle, random height) so that many hit
    aim = rng.integers(world.n_obstacles, size=n // 3)
    bc = np.array([world.obstacles[k].bounding_circle for k in aim])
    target = np.column_stack(
        (
            bc[:, 0] + bc[:, 2] * rng.uniform(-1.2, 1.2, n // 3),
            bc[:, 1] + bc[:, 2] * rng.uniform(-1.2, 1.2, n // 3),
            rng.uniform(0.0, 1.2, n // 3) * world.heights[aim],
        )
    )
    u[n - n // 3 :] = target - o[n - n // 3 :]
    u /= np.linalg.norm(u, axis=1)[:, None]
    outside = world.distances_many(o).min(axis=1) > 1e-6
    return o[outside], u[outside]


def test_cast_rays_matches_python_and_face_references_on_random_rays():
    world = mixed_world()
    rng = np.random.default_rng(1234)
    o, u = _random_rays(rng, 3000, world)
    dist, idx = world.cast_rays(o, u, max_range=20.0)
    n_hits = 0
    for i in range(len(o)):
        per_obstacle = [ob.ray_hit(o[i], u[i], 20.0) for ob in world.obstacles]
        faces = [_face_reference(ob, o[i], u[i]) for ob in world.obstacles]
        faces = [t if t <= 20.0 else INF for t in faces]
        ref_d = min(per_obstacle)
        assert min(faces) == pytest.approx(ref_d, abs=1e-7), i
        if ref_d == INF:
            assert dist[i] == INF and idx[i] == -1
        else:
            n_hits += 1
            assert dist[i] == pytest.approx(ref_d, abs=1e-9)
            assert per_obstacle[idx[i]] == pytest.approx(ref_d, abs=1e-9)
    assert n_hits > 600  # the sample really exercises hits


@settings(max_examples=300, deadline=None)
@given(
    ox=st.floats(-15, 15),
    oy=st.floats(-15, 15),
    oz=st.floats(-2, 10),
    ux=st.floats(-1, 1),
    uy=st.floats(-1, 1),
    uz=st.floats(-1, 1),
    max_range=st.floats(0.1, 40.0),
)
def test_cast_rays_matches_python_reference_hypothesis(ox, oy, oz, ux, uy, uz, max_range):
    world = mixed_world()
    n = math.sqrt(ux * ux + uy * uy + uz * uz)
    if n < 1e-6:
        return
    o = np.array([[ox, oy, oz]])
    u = np.array([[ux, uy, uz]]) / n
    dist, idx = world.cast_rays(o, u, max_range)
    refs = []
    inside = None
    for k, ob in enumerate(world.obstacles):
        try:
            refs.append(ob.ray_hit(o[0], u[0], max_range))
        except ValueError:
            inside = k
            refs.append(0.0)
    if inside is not None:  # the kernel reports contact on the obstacle containing the origin
        assert dist[0] == 0.0 and idx[0] == inside
        return
    ref = min(refs)
    if ref == INF:
        assert dist[0] == INF and idx[0] == -1
    else:
        assert dist[0] == pytest.approx(ref, abs=1e-9)
        assert refs[idx[0]] == pytest.approx(ref, abs=1e-9)


def test_nearer_obstacle_hides_farther_on_the_same_ray():
    world = World([Cylinder((10.0, 0.0), 0.5, 6.0), Cylinder((5.0, 0.0), 0.5, 6.0)])
    d, k = world.first_hit((0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
    assert (d, k) == (pytest.approx(4.75), 1)
    d, k = world.first_hit((20.0, 0.0, 1.0), (-1.0, 0.0, 0.0))
    assert (d, k) == (pytest.approx(9.75), 0)


def test_range_limit_and_miss_values():
    world = World([Cylinder((10.0, 0.0), 0.5, 6.0)])
    assert world.first_hit((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), 9.75) == (pytest.approx(9.75), 0)
    assert world.first_hit((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), 9.7) == (INF, -1)
    dist, idx = world.cast_rays(np.zeros((2, 3)), np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), 30.0)
    assert np.all(np.isinf(dist)) and idx.tolist() == [-1, -1] and idx.dtype == np.int64


def test_cast_rays_origin_inside_reads_contact():
    world = World([Cylinder((10.0, 0.0), 0.5, 6.0), Box((0.0, 0.0), 2.0, 2.0, 3.0)])
    d, k = world.first_hit((0.2, 0.1, 1.0), (1.0, 0.0, 0.0))
    assert (d, k) == (0.0, 1)
    with pytest.raises(ValueError):
        world.obstacles[1].ray_hit((0.2, 0.1, 1.0), (1.0, 0.0, 0.0))


def test_ground_is_not_an_obstacle_and_top_is_hit_from_above():
    world = World([Box((5.0, 0.0), 2.0, 2.0, 1.0)])
    # aimed down at the ground short of the box: nothing
    assert world.first_hit((0.0, 0.0, 3.0), (1.0, 0.0, -1.0)) == (INF, -1)
    # aimed down onto the box top: reaches z = 1 at x = 5 after 2·√2 m
    d, k = world.first_hit((3.0, 0.0, 3.0), (1.0, 0.0, -1.0))
    assert k == 0 and d == pytest.approx(2.0 * math.sqrt(2.0))


def test_segment3_world_from_specs_and_dicts():
    w1 = World.from_specs(SEGMENT3, FieldSpec.rectangle(-20, 20, -12, 0))
    w2 = World.from_specs([s.model_dump() for s in SEGMENT3])
    assert w1.n_obstacles == len(w2) == 4
    np.testing.assert_array_equal(w1.heights, [6.0, 6.0, 6.0, 6.0])
    assert [round(fp.area, 3) for fp in w1.footprints] == [round(math.pi * 0.01, 3), 4.0, round(math.pi * 0.375**2, 3), 0.4]
    assert w1.field is not None and w1.field.area_m2 == pytest.approx(480.0) and w2.field is None
    # first obstacle seen head-on from the takeoff line y = −3
    assert w1.first_hit((-20.0, -3.0, 3.0), (1.0, 0.0, 0.0)) == (pytest.approx(19.9), 0)


def test_distances_many_matches_python_and_min_distance():
    world = mixed_world()
    rng = np.random.default_rng(7)
    pts = np.column_stack((rng.uniform(-12, 12, 500), rng.uniform(-12, 12, 500), rng.uniform(-2, 10, 500)))
    got = world.distances_many(pts)
    assert got.shape == (500, world.n_obstacles)
    ref = np.array([[o.distance(p) for o in world.obstacles] for p in pts])
    np.testing.assert_allclose(got, ref, atol=1e-12)
    assert (got == 0.0).any()  # some samples are inside
    np.testing.assert_allclose(world.distances(pts[3]), ref[3], atol=1e-12)
    assert world.min_distance(pts[3]) == pytest.approx(ref[3].min(), abs=1e-12)


def test_empty_world():
    w = World()
    assert w.first_hit((0, 0, 1), (1, 0, 0)) == (INF, -1)
    assert w.distances((0, 0, 1)).shape == (0,)
    assert w.min_distance((0, 0, 1)) == INF
    assert w.distances_many(np.zeros((3, 3))).shape == (3, 0)


def test_bad_shapes_are_rejected():
    w = mixed_world()
    with pytest.raises(ValueError):
        w.cast_rays(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError):
        w.first_hit((0, 0, 0), (0, 0, 0))
    with pytest.raises(TypeError):
        World(["not an obstacle"])  # type: ignore[list-item]


def test_field():
    f = Field.from_spec(FieldSpec.rectangle(-20.0, 20.0, -12.0, 0.0))
    assert f.area_m2 == pytest.approx(480.0)
    assert f.bounds == (-20.0, -12.0, 20.0, 0.0)
    assert f.contains(0.0, -6.0) and f.contains(20.0, 0.0) and not f.contains(0.0, 0.1)
    tri = Field([(0, 0), (4, 0), (0, 3)])
    assert tri.area_m2 == pytest.approx(6.0)
    with pytest.raises(ValueError):
        Field([(0, 0), (1, 1), (0, 1), (1, 0)])  # self-intersecting
