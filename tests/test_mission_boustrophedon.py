"""Boustrophedon generator: the paper's Table 5 exactly, the width rules, polygons, directions."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from sprayavoid.mission import Mission, boustrophedon_mission, boustrophedon_waypoints, rectangle
from sprayavoid.world.specs import FieldSpec

PAPER_FIELD = rectangle(-20.0, 20.0, -12.0, 0.0)

# Table 5 of the paper, "Mission Waypoint Coordinates (x, y, z)", transcribed.
TABLE5 = {
    4.0: [
        (-20, 0, 0), (-20, 0, 3), (20, 0, 3), (20, -4, 3), (-20, -4, 3),
        (-20, -8, 3), (20, -8, 3), (20, -12, 3), (-20, -12, 3),
    ],
    3.0: [
        (-20, 0, 0), (-20, 0, 3), (20, 0, 3), (20, -3, 3), (-20, -3, 3), (-20, -6, 3),
        (20, -6, 3), (20, -9, 3), (-20, -9, 3), (-20, -12, 3), (20, -12, 3),
    ],
    2.0: [
        (-20, 0, 0), (-20, 0, 3), (20, 0, 3), (20, -2, 3), (-20, -2, 3), (-20, -4, 3),
        (20, -4, 3), (20, -6, 3), (-20, -6, 3), (-20, -8, 3), (20, -8, 3), (20, -10, 3),
        (-20, -10, 3), (-20, -12, 3), (20, -12, 3),
    ],
}  # fmt: skip


@pytest.mark.parametrize("gap", [4.0, 3.0, 2.0])
def test_reproduces_table5_exactly(gap: float) -> None:
    wp = boustrophedon_waypoints(PAPER_FIELD, gap, altitude_m=3.0, start_corner="nw")
    expected = np.array(TABLE5[gap], dtype=float)
    assert wp.shape == expected.shape
    assert np.array_equal(wp, expected)  # exact, not approximate


@pytest.mark.parametrize(("gap", "n_wp", "length"), [(4.0, 9, 175.0), (3.0, 11, 215.0), (2.0, 15, 295.0)])
def test_paper_counts_and_ideal_lengths(gap: float, n_wp: int, length: float) -> None:
    m = boustrophedon_mission(PAPER_FIELD, gap, 3.5, altitude_m=3.0, start_corner="nw")
    assert m.n_waypoints == n_wp
    assert m.ideal_length_m == pytest.approx(length, abs=1e-12)
    assert m.path_gap_m == gap


def test_field_spec_and_vertex_list_inputs_agree() -> None:
    a = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0)
    b = boustrophedon_waypoints(FieldSpec.rectangle(-20, 20, -12, 0), 4.0, altitude_m=3.0)
    c = boustrophedon_waypoints([(-20, -12), (20, -12), (20, 0), (-20, 0)], 4.0, altitude_m=3.0)
    assert np.array_equal(a, b) and np.array_equal(a, c)


def test_width_not_multiple_far_edge_rule() -> None:
    # 12 m wide, 5 m gap: lines at 0, -5, -10 and an extra line on the far edge -12
    wp = boustrophedon_waypoints(PAPER_FIELD, 5.0, altitude_m=3.0, last_line="far_edge")
    ys = sorted(set(wp[1:, 1].tolist()), reverse=True)
    assert ys == [0.0, -5.0, -10.0, -12.0]
    assert wp[-1, 1] == -12.0


def test_width_not_multiple_within_rule() -> None:
    wp = boustrophedon_waypoints(PAPER_FIELD, 5.0, altitude_m=3.0, last_line="within")
    ys = sorted(set(wp[1:, 1].tolist()), reverse=True)
    assert ys == [0.0, -5.0, -10.0]


def test_exact_multiple_adds_no_extra_line() -> None:
    for rule in ("far_edge", "within"):
        wp = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0, last_line=rule)
        assert len(wp) == 9


def test_start_corners() -> None:
    for corner, start in {"nw": (-20, 0), "ne": (20, 0), "sw": (-20, -12), "se": (20, -12)}.items():
        wp = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0, start_corner=corner)
        assert tuple(wp[0, :2]) == start, corner
        assert wp[0, 2] == 0.0 and wp[1, 2] == 3.0
        assert tuple(wp[1, :2]) == start
    # an explicit point picks the nearest corner's line end
    wp = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0, start_corner=(19.0, -11.0))
    assert tuple(wp[0, :2]) == (20.0, -12.0)


def test_lines_alternate_and_are_spaced_by_gap() -> None:
    wp = boustrophedon_waypoints(PAPER_FIELD, 2.0, altitude_m=3.0)
    lines = wp[1:].reshape(-1, 2, 3)
    dx = lines[:, 1, 0] - lines[:, 0, 0]
    assert np.all(dx[::2] > 0) and np.all(dx[1::2] < 0)
    assert np.allclose(np.diff(lines[:, 0, 1]), -2.0)


def test_direction_90_lines_along_y() -> None:
    wp = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0, direction_deg=90.0, start_corner="sw")
    lines = wp[1:].reshape(-1, 2, 3)
    assert np.all(lines[:, 0, 0] == lines[:, 1, 0])  # constant x on each line
    assert lines[:, 0, 0].tolist() == [-20, -16, -12, -8, -4, 0, 4, 8, 12, 16, 20]
    assert tuple(wp[0, :2]) == (-20.0, -12.0)


def test_convex_polygon_lines_clipped_and_alternating() -> None:
    tri = [(0.0, 0.0), (10.0, 0.0), (5.0, 8.0)]
    wp = boustrophedon_waypoints(tri, 2.0, altitude_m=3.0, start_corner="sw")
    lines = wp[1:].reshape(-1, 2, 3)
    # lines at y = 0, 2, 4, 6; y = 8 touches only the apex and is dropped
    assert lines[:, 0, 1].tolist() == [0.0, 2.0, 4.0, 6.0]
    poly = Polygon(tri)
    for (xa, ya, _), (xb, yb, _) in lines:
        # clipped exactly to the triangle's edges: half-width = 5 (1 - y/8)
        half = 5.0 * (1.0 - ya / 8.0)
        assert sorted((xa, xb)) == pytest.approx([5.0 - half, 5.0 + half])
        for x, y in ((xa, ya), (xb, yb)):
            assert poly.exterior.distance(Point(x, y)) < 1e-12  # ends on the field boundary
    dx = lines[:, 1, 0] - lines[:, 0, 0]
    assert np.all(np.sign(dx) == [1, -1, 1, -1])


def test_rotated_rectangle_direction_along_its_edge() -> None:
    # a 40 x 12 rectangle rotated by 30 deg, lines along its long side
    a = np.radians(30.0)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    corners = np.array([(0, 0), (40, 0), (40, 12), (0, 12)], float) @ R.T
    wp = boustrophedon_waypoints(corners.tolist(), 4.0, altitude_m=3.0, direction_deg=30.0, start_corner=tuple(corners[0]))
    m = Mission(wp, 3.0, 4.0)
    assert m.n_waypoints == 9
    assert m.ideal_length_m == pytest.approx(175.0, abs=1e-9)
    assert np.allclose(wp[0, :2], corners[0], atol=1e-9)


def test_edge_offset_keeps_swath_inside() -> None:
    wp = boustrophedon_waypoints(PAPER_FIELD, 4.0, altitude_m=3.0, edge_offset_m=2.0)
    ys = sorted(set(wp[1:, 1].tolist()), reverse=True)
    assert ys == [-2.0, -6.0, -10.0]


@pytest.mark.parametrize(
    ("kwargs", "msg"),
    [
        ({"path_gap_m": 0.0}, "path_gap_m"),
        ({"path_gap_m": -1.0}, "path_gap_m"),
        ({"altitude_m": 0.0}, "altitude_m"),
        ({"start_corner": "north"}, "start_corner"),
        ({"edge_offset_m": 7.0}, "narrower"),
    ],
)
def test_bad_arguments(kwargs: dict, msg: str) -> None:
    args = {"path_gap_m": 4.0, "altitude_m": 3.0} | kwargs
    gap = args.pop("path_gap_m")
    with pytest.raises(ValueError, match=msg):
        boustrophedon_waypoints(PAPER_FIELD, gap, **args)


def test_concave_field_rejected() -> None:
    L = [(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)]
    with pytest.raises(ValueError, match="convex"):
        boustrophedon_waypoints(L, 2.0, altitude_m=3.0)
