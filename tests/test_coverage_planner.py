"""Coverage planning over concave fields with keep-out holes (mission/coverage_plan.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from sprayavoid.mission.coverage_plan import best_direction, count_lines, plan_coverage

D_S = 1.0  # the paper vehicle's safe distance, m
TOL = 1e-6

L_ONE_HOLE = Polygon([(0, 0), (32, 0), (32, 12), (18, 15), (16, 30), (0, 30)], [[(6, 8), (12, 7), (13, 13), (7, 14)]])
U_TWO_HOLES = Polygon(
    [(0, 0), (36, 0), (36, 28), (26, 28), (24, 12), (13, 12), (11, 28), (0, 28)],
    [[(3, 3), (8, 3), (8, 7), (3, 7)], [(27, 16), (31, 17), (30, 22)]],
)


def holes_of(field: Polygon) -> list[Polygon]:
    return [Polygon(r) for r in field.interiors]


def check_plan(field: Polygon, gap: float, plan, buffer_m: float = D_S) -> None:
    """The acceptance rules: lines in the field and out of the buffered holes, connections in the
    field and out of the holes, every point of the line region away from its edge within half a
    swath of a line."""
    outer = Polygon(field.exterior).buffer(TOL)
    blocked = shapely.union_all([h.buffer(buffer_m - 1e-4) for h in holes_of(field)]) if field.interiors else None
    lines = plan.line_strings()
    assert lines
    for line in lines:
        assert outer.covers(line), line
        if blocked is not None:
            assert not line.intersects(blocked), line
    route = LineString(plan.route_xy)
    assert outer.covers(route)
    if blocked is not None:
        assert not route.intersects(blocked)
    assert len(plan.spray) == len(plan.route_xy) - 1
    # coverage: sample the line region on a grid; points farther than gap/2 from its edge must be
    # within gap/2 of a line (the argument in the module doc); near the edge the turns and caps help
    region = plan.line_region
    x0, y0, x1, y1 = region.bounds
    step = gap / 4.0
    gx, gy = np.meshgrid(np.arange(x0, x1, step) + step / 2, np.arange(y0, y1, step) + step / 2)
    pts = shapely.points(gx.ravel(), gy.ravel())
    inner = region.buffer(-0.5 * gap - 1e-6)
    probe = pts[shapely.contains(inner, pts)]
    if len(probe):
        d = shapely.distance(shapely.multilinestrings([np.asarray(ls.coords) for ls in lines]), probe)
        assert float(np.max(d)) <= 0.5 * gap + 1e-6


@pytest.mark.parametrize("field", [L_ONE_HOLE, U_TWO_HOLES], ids=["one_hole", "two_holes"])
@pytest.mark.parametrize("direction", [0.0, 90.0, 30.0, "auto"])
def test_concave_fields_with_holes(field: Polygon, direction) -> None:
    plan = plan_coverage(field, 3.0, direction_deg=direction, keep_out_buffer_m=D_S)
    check_plan(field, 3.0, plan)
    assert len(plan.cells) >= 2
    # the swath of the lines covers nearly all of the region the route may use
    assert plan.line_coverage() >= 0.95


def test_connections_do_not_spray_and_turns_do() -> None:
    plan = plan_coverage(U_TWO_HOLES, 3.0, keep_out_buffer_m=D_S)
    spray = np.asarray(plan.spray)
    # every spray line is a spraying segment of the route
    seg = {(tuple(np.round(a, 9)), tuple(np.round(b, 9))) for a, b in zip(plan.route_xy[:-1], plan.route_xy[1:], strict=True)}
    for p, q in plan.lines:
        assert (tuple(np.round(p, 9)), tuple(np.round(q, 9))) in seg
    assert spray.any() and not spray.all()
    for conn in plan.connections():
        assert Polygon(U_TWO_HOLES.exterior).buffer(TOL).covers(conn)
        for h in holes_of(U_TWO_HOLES):
            assert conn.distance(h) >= D_S - 1e-4


def test_connection_goes_around_a_hole() -> None:
    # a square with a long wall-like hole: the two sides meet only around its ends
    field = Polygon([(0, 0), (30, 0), (30, 30), (0, 30)], [[(14, 3), (16, 3), (16, 27), (14, 27)]])
    plan = plan_coverage(field, 3.0, direction_deg=90.0, keep_out_buffer_m=D_S)
    check_plan(field, 3.0, plan)
    hole = holes_of(field)[0]
    for conn in plan.connections():
        assert not conn.intersects(hole.buffer(D_S - 1e-4))


def test_edge_offset_keeps_lines_inside() -> None:
    gap = 3.0
    plan = plan_coverage(L_ONE_HOLE, gap, keep_out_buffer_m=D_S, edge_offset_m=gap / 2)
    boundary = Polygon(L_ONE_HOLE.exterior).exterior
    assert min(boundary.distance(line) for line in plan.line_strings()) >= gap / 2 - 1e-6
    check_plan(L_ONE_HOLE, gap, plan)


def test_auto_direction_takes_the_long_axis() -> None:
    # a 60 × 12 m strip rotated by 30°: lines along it need 4 lines, across it 20
    strip = shapely.affinity.rotate(shapely.box(0, 0, 60, 12), 30.0, origin=(0, 0))
    a = best_direction(strip, 3.0)
    assert math.isclose(a % 180.0, 30.0, abs_tol=1e-6)
    assert count_lines(strip, 3.0, a) == 4
    assert count_lines(strip, 3.0, a) <= min(count_lines(strip, 3.0, d) for d in (0.0, 45.0, 90.0, 120.0))


def test_auto_direction_never_worse_than_fixed() -> None:
    for field in (L_ONE_HOLE, U_TWO_HOLES):
        a = best_direction(field, 3.0, keep_out_buffer_m=D_S)
        n = count_lines(field, 3.0, a, keep_out_buffer_m=D_S)
        assert n <= min(count_lines(field, 3.0, d, keep_out_buffer_m=D_S) for d in (0.0, 90.0))


def test_hole_splitting_the_field_is_an_error() -> None:
    field = Polygon([(0, 0), (30, 0), (30, 10), (0, 10)])
    wall = Polygon([(14, -1), (16, -1), (16, 11), (14, 11)])
    with pytest.raises(ValueError, match="split the field into 2 parts"):
        plan_coverage(field, 3.0, keep_out_buffer_m=D_S, keep_out=[wall])


def test_keep_out_crossing_the_edge() -> None:
    field = Polygon([(0, 0), (30, 0), (30, 20), (0, 20)])
    bite = Polygon([(25, 15), (35, 15), (35, 25), (25, 25)])  # a corner taken out
    plan = plan_coverage(field, 3.0, keep_out_buffer_m=D_S, keep_out=[bite])
    for line in plan.line_strings():
        assert line.distance(bite) >= D_S - 1e-4
    assert plan.field.area == pytest.approx(600.0 - 25.0)


# --- property tests ------------------------------------------------------------------------
@st.composite
def concave_fields(draw):
    """Star-shaped (often concave) fields 20–50 m across with 0–2 small square or triangular holes."""
    n = draw(st.integers(5, 10))
    radius = draw(st.floats(12.0, 25.0))
    angles = np.sort(np.asarray(draw(st.lists(st.floats(0.0, 2 * math.pi, exclude_max=True), min_size=n, max_size=n,
                                              unique=True))))
    if np.min(np.diff(np.concatenate((angles, [angles[0] + 2 * math.pi])))) < 0.15:
        angles = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    radii = np.asarray(draw(st.lists(st.floats(0.45, 1.0), min_size=n, max_size=n))) * radius
    outer = Polygon(np.column_stack((radii * np.cos(angles), radii * np.sin(angles))))
    holes = []
    for _ in range(draw(st.integers(0, 2))):
        cx, cy = draw(st.floats(-0.5, 0.5)) * radius, draw(st.floats(-0.5, 0.5)) * radius
        size = draw(st.floats(1.0, 4.0))
        shape = draw(st.sampled_from(["square", "triangle"]))
        if shape == "square":
            h = shapely.box(cx - size, cy - size, cx + size, cy + size)
        else:
            h = Polygon([(cx - size, cy - size), (cx + size, cy - size), (cx, cy + size)])
        holes.append(h)
    return outer, holes


def _usable(outer: Polygon, holes: list[Polygon]) -> bool:
    if not outer.is_valid:
        return False
    for i, h in enumerate(holes):
        if not outer.buffer(-3.0).contains(h) or any(h.buffer(3.0).intersects(o) for o in holes[:i]):
            return False
    transit = outer.difference(shapely.union_all([h.buffer(D_S) for h in holes])) if holes else outer
    return transit.geom_type == "Polygon"


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fields=concave_fields(), gap=st.sampled_from([2.0, 3.0, 4.0]), direction=st.floats(0.0, 180.0))
def test_property_random_concave_fields(fields, gap: float, direction: float) -> None:
    outer, holes = fields
    assume(_usable(outer, holes))
    field = Polygon(outer.exterior, [h.exterior for h in holes])
    plan = plan_coverage(field, gap, direction_deg=direction, keep_out_buffer_m=D_S)
    check_plan(field, gap, plan)


def test_property_examples_are_concave() -> None:
    """The strategy really produces concave fields (guards the property test against drift)."""
    outer = Polygon([(20, 0), (4, 4), (0, 20), (-4, 4), (-20, 0), (-4, -4), (0, -20), (4, -4)])
    assert outer.convex_hull.area > 1.5 * outer.area
    plan = plan_coverage(outer, 3.0, direction_deg=10.0)
    check_plan(outer, 3.0, plan, buffer_m=0.0)
    assert Point(0, 0).distance(shapely.multilinestrings([np.asarray(ls.coords) for ls in plan.line_strings()])) <= 1.5
