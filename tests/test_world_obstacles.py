"""Obstacles: analytic ray hits and distances on each shape (docs/method.md §5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon

from sprayavoid.world.obstacles import CYLINDER_QUAD_SEGS, Box, Cylinder, Obstacle, PolygonPrism
from sprayavoid.world.specs import BoxSpec, CylinderSpec, PolygonSpec

INF = math.inf
SQRT2 = math.sqrt(2.0)


# --- cylinder -----------------------------------------------------------------------------
@pytest.fixture
def pole() -> Cylinder:
    return Cylinder((0.0, 0.0), diameter_m=1.0, height_m=6.0)


def test_cylinder_head_on(pole):
    assert pole.ray_hit((-5.0, 0.0, 3.0), (1.0, 0.0, 0.0)) == pytest.approx(4.5, abs=1e-12)
    # direction length does not matter
    assert pole.ray_hit((-5.0, 0.0, 3.0), (7.0, 0.0, 0.0)) == pytest.approx(4.5, abs=1e-12)


def test_cylinder_oblique_chord(pole):
    # ray along +x at y = 0.3: enters at x = -sqrt(0.25 - 0.09) = -0.4
    assert pole.ray_hit((-5.0, 0.3, 1.0), (1.0, 0.0, 0.0)) == pytest.approx(4.6, abs=1e-12)


def test_cylinder_diagonal_ray():
    c = Cylinder((3.0, 4.0), diameter_m=2.0, height_m=5.0)
    # from the world origin straight at the axis (distance 5) -> surface at 4
    assert c.ray_hit((0.0, 0.0, 2.0), (3.0, 4.0, 0.0)) == pytest.approx(4.0, abs=1e-12)


def test_cylinder_grazing_tangent_hits_just_outside_misses(pole):
    assert pole.ray_hit((-5.0, 0.5, 3.0), (1.0, 0.0, 0.0)) == pytest.approx(5.0, abs=1e-9)
    assert pole.ray_hit((-5.0, 0.5 + 1e-9, 3.0), (1.0, 0.0, 0.0)) == INF
    assert pole.ray_hit((-5.0, 0.5 - 1e-9, 3.0), (1.0, 0.0, 0.0)) < 5.0


def test_cylinder_misses(pole):
    assert pole.ray_hit((-5.0, 2.0, 3.0), (1.0, 0.0, 0.0)) == INF  # beside
    assert pole.ray_hit((-5.0, 0.0, 3.0), (-1.0, 0.0, 0.0)) == INF  # pointing away
    assert pole.ray_hit((-5.0, 0.0, 3.0), (0.0, 1.0, 0.0)) == INF  # perpendicular


def test_cylinder_range_limit(pole):
    assert pole.ray_hit((-5.0, 0.0, 3.0), (1.0, 0.0, 0.0), max_range=4.5) == pytest.approx(4.5)
    assert pole.ray_hit((-5.0, 0.0, 3.0), (1.0, 0.0, 0.0), max_range=4.49) == INF


def test_cylinder_from_inside_is_rejected(pole):
    with pytest.raises(ValueError, match="inside"):
        pole.ray_hit((0.1, 0.0, 3.0), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="inside"):
        pole.ray_hit((0.0, 0.0, 3.0), (0.0, 0.0, 1.0))


def test_cylinder_on_surface_inward_hits_at_zero_outward_misses(pole):
    assert pole.ray_hit((-0.5, 0.0, 3.0), (1.0, 0.0, 0.0)) == 0.0
    assert pole.ray_hit((-0.5, 0.0, 3.0), (-1.0, 0.0, 0.0)) == INF


def test_cylinder_above_top_misses_and_top_face_from_above(pole):
    assert pole.ray_hit((-5.0, 0.0, 6.5), (1.0, 0.0, 0.0)) == INF
    # straight down onto the top face
    assert pole.ray_hit((0.2, 0.0, 10.0), (0.0, 0.0, -1.0)) == pytest.approx(4.0)
    # slanted from above: descends 1 m per 1 m; reaches z = 6 at x = -0.4 (inside the top disc)
    d = pole.ray_hit((-3.4, 0.0, 9.0), (1.0, 0.0, -1.0))
    assert d == pytest.approx(3.0 * SQRT2, abs=1e-12)
    # exactly along the top plane grazes the top face
    assert pole.ray_hit((-5.0, 0.0, 6.0), (1.0, 0.0, 0.0)) == pytest.approx(4.5)


def test_cylinder_below_ground_misses(pole):
    assert pole.ray_hit((-5.0, 0.0, -0.1), (1.0, 0.0, 0.0)) == INF


def test_cylinder_vertical_ray_beside_misses(pole):
    assert pole.ray_hit((2.0, 0.0, 10.0), (0.0, 0.0, -1.0)) == INF


# --- box ----------------------------------------------------------------------------------
def test_box_head_on_and_faces():
    b = Box((0.0, 0.0), length_m=2.0, width_m=1.0, height_m=3.0)
    assert b.ray_hit((-5.0, 0.0, 1.0), (1.0, 0.0, 0.0)) == pytest.approx(4.0)
    assert b.ray_hit((5.0, 0.2, 1.0), (-1.0, 0.0, 0.0)) == pytest.approx(4.0)
    assert b.ray_hit((0.3, -4.0, 1.0), (0.0, 1.0, 0.0)) == pytest.approx(3.5)
    assert b.ray_hit((0.3, 4.0, 1.0), (0.0, -1.0, 0.0)) == pytest.approx(3.5)


def test_box_grazing_along_a_face():
    b = Box((0.0, 0.0), length_m=2.0, width_m=2.0, height_m=3.0)
    assert b.ray_hit((-5.0, 1.0, 1.0), (1.0, 0.0, 0.0)) == pytest.approx(4.0)  # in the face plane y = 1
    assert b.ray_hit((-5.0, 1.0 + 1e-9, 1.0), (1.0, 0.0, 0.0)) == INF


def test_box_grazing_a_corner():
    b = Box((0.0, 0.0), length_m=2.0, width_m=2.0, height_m=3.0)
    # the diagonal line x + y = 2 touches the corner (1, 1) only
    assert b.ray_hit((-1.0, 3.0, 1.0), (1.0, -1.0, 0.0)) == pytest.approx(2.0 * SQRT2, abs=1e-9)
    assert b.ray_hit((-1.0, 3.0 + 1e-9, 1.0), (1.0, -1.0, 0.0)) == INF


def test_box_misses_and_inside():
    b = Box((0.0, 0.0), length_m=2.0, width_m=1.0, height_m=3.0)
    assert b.ray_hit((-5.0, 0.6, 1.0), (1.0, 0.0, 0.0)) == INF
    assert b.ray_hit((-5.0, 0.0, 3.2), (1.0, 0.0, 0.0)) == INF  # above the top
    assert b.ray_hit((-5.0, 0.0, 1.0), (-1.0, 0.0, 0.0)) == INF
    with pytest.raises(ValueError, match="inside"):
        b.ray_hit((0.0, 0.0, 1.0), (1.0, 0.0, 0.0))


def test_box_top_face_from_above():
    b = Box((0.0, 0.0), length_m=2.0, width_m=1.0, height_m=3.0)
    assert b.ray_hit((0.5, 0.0, 8.0), (0.0, 0.0, -1.0)) == pytest.approx(5.0)
    assert b.ray_hit((1.5, 0.0, 8.0), (0.0, 0.0, -1.0)) == INF


def test_box_yaw_90_swaps_extents():
    b = Box((0.0, 0.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_rad=math.pi / 2)
    # long side now along y: a ray at y = 0.45 hits the face x = -0.2
    assert b.ray_hit((-5.0, 0.45, 1.0), (1.0, 0.0, 0.0)) == pytest.approx(4.8)
    unrotated = Box((0.0, 0.0), length_m=1.0, width_m=0.4, height_m=6.0)
    assert unrotated.ray_hit((-5.0, 0.45, 1.0), (1.0, 0.0, 0.0)) == INF


def test_box_yaw_minus_45_from_spec_segment2():
    # docs/method.md §10 Segment 2 box: 1 × 0.4, yaw −45°. Along y = 0 it occupies |x| ≤ 0.2·√2.
    b = Box.from_spec(BoxSpec(type="box", center_m=(0.0, 0.0), length_m=1.0, width_m=0.4, height_m=6.0, yaw_deg=-45.0))
    assert b.ray_hit((-5.0, 0.0, 3.0), (1.0, 0.0, 0.0)) == pytest.approx(5.0 - 0.2 * SQRT2, abs=1e-12)
    # corners R(−45°)(±0.5, ±0.2) = ((u + v)/√2, (v − u)/√2)
    fp = b.footprint
    assert fp.area == pytest.approx(0.4)
    corners = [(0.7 / SQRT2, -0.3 / SQRT2), (0.3 / SQRT2, -0.7 / SQRT2), (-0.7 / SQRT2, 0.3 / SQRT2), (-0.3 / SQRT2, 0.7 / SQRT2)]
    assert fp.symmetric_difference(MultiPoint(corners).convex_hull).area < 1e-12
    # the footprint reaches x = 0.7/√2 ≈ 0.495: a ray along +y at x = 0.4 hits, at x = 0.5 misses
    assert b.ray_hit((0.4, -5.0, 3.0), (0.0, 1.0, 0.0)) < INF
    assert b.ray_hit((0.5, -5.0, 3.0), (0.0, 1.0, 0.0)) == INF


# --- general polygon ----------------------------------------------------------------------
def test_polygon_triangle_hits_and_winding():
    tri_ccw = PolygonPrism([(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)], height_m=2.0)
    tri_cw = PolygonPrism([(0.0, 0.0), (0.0, 2.0), (2.0, 0.0)], height_m=2.0)
    for tri in (tri_ccw, tri_cw):
        assert tri.ray_hit((-3.0, 0.5, 1.0), (1.0, 0.0, 0.0)) == pytest.approx(3.0)
        # hypotenuse x + y = 2 from the far side
        assert tri.ray_hit((5.0, 0.5, 1.0), (-1.0, 0.0, 0.0)) == pytest.approx(3.5)
        assert tri.ray_hit((5.0, 2.5, 1.0), (-1.0, 0.0, 0.0)) == INF
        assert tri.distance((2.0, 2.0, 1.0)) == pytest.approx(SQRT2)


def test_polygon_rejects_non_convex_and_degenerate():
    with pytest.raises(ValueError, match="convex"):
        PolygonPrism([(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)], height_m=1.0)
    with pytest.raises(ValueError):
        PolygonPrism([(0, 0), (1, 1), (2, 2)], height_m=1.0)
    with pytest.raises(ValueError):
        PolygonPrism([(0, 0), (1, 0), (0, 1)], height_m=0.0)


def test_polygon_duplicate_vertices_are_dropped():
    p = PolygonPrism([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1)], height_m=1.0)
    assert len(p.vertices_m) == 4
    assert p.ray_hit((-1.0, 0.5, 0.5), (1.0, 0.0, 0.0)) == pytest.approx(1.0)


def test_from_spec_dispatch():
    specs = [
        CylinderSpec(type="cylinder", center_m=(1.0, 2.0), diameter_m=0.5, height_m=3.0),
        BoxSpec(type="box", center_m=(0.0, 0.0), length_m=1.0, width_m=2.0, height_m=3.0, yaw_deg=30.0),
        PolygonSpec(type="polygon", vertices_m=[(0, 0), (1, 0), (0.5, 1)], height_m=4.0),
    ]
    built = [Obstacle.from_spec(s) for s in specs]
    assert [type(o) for o in built] == [Cylinder, Box, PolygonPrism]
    assert [o.height_m for o in built] == [3.0, 3.0, 4.0]
    assert built[0].footprint.area == pytest.approx(math.pi * 0.25**2, rel=2e-3)
    assert built[1].footprint.area == pytest.approx(2.0)
    assert built[2].footprint.area == pytest.approx(0.5)


# --- distances against shapely ------------------------------------------------------------
coord = st.floats(-10.0, 10.0, allow_nan=False)
height = st.floats(-3.0, 12.0, allow_nan=False)


def _dz(z: float, h: float) -> float:
    return max(0.0, -z, z - h)


@settings(max_examples=200, deadline=None)
@given(
    cx=coord,
    cy=coord,
    w=st.floats(0.1, 5.0),
    ln=st.floats(0.1, 5.0),
    yaw=st.floats(-math.pi, math.pi),
    h=st.floats(0.5, 8.0),
    px=coord,
    py=coord,
    pz=height,
)
def test_box_distance_matches_shapely(cx, cy, w, ln, yaw, h, px, py, pz):
    b = Box((cx, cy), ln, w, h, yaw)
    expected = math.hypot(b.footprint.distance(Point(px, py)), _dz(pz, h))
    assert b.distance((px, py, pz)) == pytest.approx(expected, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    # vertices on a micrometre grid: GEOS's convex hull of points 1e-101 and 1e-285 m apart came out
    # with a reflex vertex (not a hull), which no convex footprint can match
    pts=st.lists(st.tuples(coord, coord).map(lambda p: (round(p[0], 6), round(p[1], 6))), min_size=3, max_size=8),
    h=st.floats(0.5, 8.0),
    px=coord,
    py=coord,
    pz=height,
)
def test_polygon_distance_matches_shapely(pts, h, px, py, pz):
    hull = MultiPoint(pts).convex_hull
    assume(isinstance(hull, Polygon) and hull.area > 1e-2)
    poly = PolygonPrism(list(hull.exterior.coords)[:-1], h)
    expected = math.hypot(hull.distance(Point(px, py)), _dz(pz, h))
    assert poly.distance((px, py, pz)) == pytest.approx(expected, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(cx=coord, cy=coord, d=st.floats(0.05, 4.0), h=st.floats(0.5, 8.0), px=coord, py=coord, pz=height)
def test_cylinder_distance_matches_shapely(cx, cy, d, h, px, py, pz):
    c = Cylinder((cx, cy), d, h)
    # the footprint is an inscribed 128-gon: its distance exceeds the circle's by ≤ the sagitta
    sagitta = 0.5 * d * (1.0 - math.cos(math.pi / (4 * CYLINDER_QUAD_SEGS)))
    poly_d = c.footprint.distance(Point(px, py))
    got = c.distance((px, py, pz))
    lo = math.hypot(max(0.0, poly_d - sagitta), _dz(pz, h))
    hi = math.hypot(poly_d, _dz(pz, h))
    assert lo - 1e-9 <= got <= hi + 1e-9
    # and exactly the circle distance
    exact = math.hypot(max(0.0, Point(cx, cy).distance(Point(px, py)) - 0.5 * d), _dz(pz, h))
    assert got == pytest.approx(exact, abs=1e-12)


def test_distance_inside_is_zero_and_above_is_vertical_gap():
    b = Box((0.0, 0.0), 2.0, 2.0, 3.0)
    assert b.distance((0.0, 0.0, 1.0)) == 0.0
    assert b.distance((0.5, 0.5, 5.0)) == pytest.approx(2.0)
    assert b.distance((2.0, 0.0, 4.0)) == pytest.approx(SQRT2)  # 1 m out, 1 m above: edge
    assert b.contains((1.0, 1.0, 3.0)) and not b.contains((1.0, 1.0, 3.0001))


def test_cylinder_footprint_is_fine_and_inscribed():
    c = Cylinder((1.0, -2.0), 0.75, 6.0)
    coords = np.asarray(c.footprint.exterior.coords)[:-1]
    assert len(coords) == 4 * CYLINDER_QUAD_SEGS
    np.testing.assert_allclose(np.hypot(coords[:, 0] - 1.0, coords[:, 1] + 2.0), 0.375, atol=1e-12)
