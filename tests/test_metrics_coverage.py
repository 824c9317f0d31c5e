"""Coverage (docs/method.md §9): ideal areas of Eq 30, a 5 cm raster oracle, hand-computed sidesteps,
and properties (bounds, monotone under added spray runs)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.ndimage import gaussian_filter1d

from sprayavoid.metrics.coverage import coverage, ideal_region, sprayed_region, spraying_runs, swath
from sprayavoid.metrics.trajectory import ideal_trajectory
from sprayavoid.mission import Mission, boustrophedon_mission, rectangle

PAPER_FIELD = rectangle(-20.0, 20.0, -12.0, 0.0)
STRAIGHT = Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], speed_mps=3.5, path_gap_m=2.0)


def paper_mission(gap: float) -> Mission:
    return boustrophedon_mission(PAPER_FIELD, gap, 3.5, altitude_m=3.0, start_corner="nw")


# --- a raster oracle, independent of GEOS --------------------------------------------------
def _in_rect(px, py, a, u, lo, hi, d):
    """Points whose along-track coordinate from ``a`` along unit ``u`` is in [lo, hi] and |cross| ≤ d."""
    rx, ry = px - a[0], py - a[1]
    s = rx * u[0] + ry * u[1]
    c = -rx * u[1] + ry * u[0]
    return (s >= lo) & (s <= hi) & (np.abs(c) <= d)


def _in_convex(px, py, quad):
    """Points inside a convex polygon (vertices in order, either winding)."""
    q = np.asarray(quad, float)
    signs = []
    for i in range(len(q)):
        (x0, y0), (x1, y1) = q[i], q[(i + 1) % len(q)]
        signs.append((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0))
    s = np.stack(signs)
    return np.all(s >= -1e-12, axis=0) | np.all(s <= 1e-12, axis=0)


def raster_swath(paths, width, x0, x1, y0, y1, h=0.05):
    """Boolean raster (cell centres, spacing h) of the swath rule: flat rectangles per segment,
    square caps at the ends of each piece, mitre wedges at joins, pieces split at turns > 90°."""
    d = 0.5 * width
    xs = np.arange(x0 + h / 2, x1, h)
    ys = np.arange(y0 + h / 2, y1, h)
    grid = np.zeros((len(ys), len(xs)), dtype=bool)

    def window(bx0, bx1, by0, by1):
        i0, i1 = np.searchsorted(xs, bx0 - 1e-9), np.searchsorted(xs, bx1 + 1e-9)
        j0, j1 = np.searchsorted(ys, by0 - 1e-9), np.searchsorted(ys, by1 + 1e-9)
        px, py = np.meshgrid(xs[i0:i1], ys[j0:j1])
        return (slice(j0, j1), slice(i0, i1)), px, py

    for raw in paths:
        p = np.asarray(raw, float)
        keep = np.concatenate(([True], np.hypot(*np.diff(p, axis=0).T) > 1e-12))
        p = p[keep]
        if len(p) == 1:
            sl, px, py = window(p[0, 0] - d, p[0, 0] + d, p[0, 1] - d, p[0, 1] + d)
            grid[sl] |= (np.abs(px - p[0, 0]) <= d) & (np.abs(py - p[0, 1]) <= d)
            continue
        seg = np.diff(p, axis=0)
        lens = np.hypot(seg[:, 0], seg[:, 1])
        u = seg / lens[:, None]
        n_seg = len(seg)
        # piece boundaries: ends of the path and turns sharper than 90°
        cut = {0, n_seg}
        for k in range(1, n_seg):
            if np.dot(u[k - 1], u[k]) < 0.0:
                cut.add(k)
        for k in range(n_seg):
            lo = -d if k in cut else 0.0  # square cap at a piece start
            hi = lens[k] + (d if (k + 1) in cut else 0.0)  # square cap at a piece end
            a = p[k]
            e0, e1 = a + lo * u[k], a + hi * u[k]
            sl, px, py = window(min(e0[0], e1[0]) - d, max(e0[0], e1[0]) + d, min(e0[1], e1[1]) - d, max(e0[1], e1[1]) + d)
            grid[sl] |= _in_rect(px, py, a, u[k], lo, hi, d)
        for k in range(1, n_seg):
            if k in cut:
                continue
            u1, u2 = u[k - 1], u[k]
            turn = u1[0] * u2[1] - u1[1] * u2[0]  # > 0: left turn, outer side is the right
            if abs(turn) < 1e-15:
                continue
            side = -1.0 if turn > 0 else 1.0
            n1 = side * np.array([-u1[1], u1[0]])
            n2 = side * np.array([-u2[1], u2[0]])
            v = p[k]
            m = v + d * (n1 + n2) / (1.0 + n1 @ n2)
            quad = [v, v + d * n1, m, v + d * n2]
            q = np.asarray(quad)
            sl, px, py = window(q[:, 0].min(), q[:, 0].max(), q[:, 1].min(), q[:, 1].max())
            grid[sl] |= _in_convex(px, py, quad)
    return grid, h


def oracle_coverage_area(paths, width, ideal, h=0.05):
    """Area of swath ∩ ideal region from the raster; ``ideal`` is a convex polygon (vertex array)."""
    q = np.asarray(ideal, float)
    x0, y0 = q.min(axis=0)
    x1, y1 = q.max(axis=0)
    grid, h = raster_swath(paths, width, x0, x1, y0, y1, h)
    xs = np.arange(x0 + h / 2, x1, h)
    ys = np.arange(y0 + h / 2, y1, h)
    px, py = np.meshgrid(xs, ys)
    return float((grid & _in_convex(px, py, q)).sum()) * h * h


def rotate(xy, angle_deg):
    a = np.radians(angle_deg)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return np.asarray(xy, float) @ R.T


def rotated_mission(m: Mission, angle_deg: float) -> Mission:
    wp = np.array(m.waypoints)
    wp[:, :2] = rotate(wp[:, :2], angle_deg)
    return Mission(wp, m.speed_mps, m.path_gap_m, m.takeoff_hold_s)


def smooth_path(corners, spacing=0.01, sigma_m=0.4):
    """Dense path through ``corners`` with corners rounded by a Gaussian filter (like a real flight)."""
    c = np.asarray(corners, float)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(c, axis=0).T))))
    ss = np.arange(0.0, s[-1], spacing)
    xy = np.column_stack((np.interp(ss, s, c[:, 0]), np.interp(ss, s, c[:, 1])))
    return gaussian_filter1d(xy, sigma_m / spacing, axis=0, mode="nearest")


SIDESTEP = [(-20, 0), (-3, 0), (-3, -1.5), (3, -1.5), (3, 0), (20, 0)]


# --- ideal region -----------------------------------------------------------------------
@pytest.mark.parametrize(("gap", "area"), [(4.0, 704.0), (3.0, 645.0), (2.0, 588.0)])
def test_ideal_area_matches_eq30(gap: float, area: float) -> None:
    region = ideal_region(paper_mission(gap))
    assert region.area == pytest.approx(area, abs=1e-9)
    assert area == (40.0 + gap) * (12.0 + gap)  # Eq 30 with Y_M = 12 m (SPEC erratum)
    # it is exactly the rectangle grown by L_SP/2
    rect = shapely.box(-20 - gap / 2, -12 - gap / 2, 20 + gap / 2, gap / 2)
    assert region.symmetric_difference(rect).area < 1e-9


def test_ideal_region_excludes_takeoff() -> None:
    m = Mission([(0, 0, 0), (0, 0, 3), (10, 0, 3)], 2.0, 2.0)
    assert ideal_region(m).area == pytest.approx(12.0 * 2.0)
    assert ideal_region(Mission([(0, 0, 0), (0, 0, 3)], 2.0, 2.0)).is_empty


# --- ideal flights --------------------------------------------------------------------
@pytest.mark.parametrize("gap", [4.0, 3.0, 2.0])
def test_ideal_flight_covers_everything(gap: float) -> None:
    m = paper_mission(gap)
    traj = ideal_trajectory(m, rate_hz=200.0)
    r = coverage(m, traj.xy, traj.spraying)
    assert r.coverage_pct == pytest.approx(100.0, abs=1e-9)
    assert r.coverage_area_m2 == pytest.approx(r.ideal_area_m2, abs=1e-6)
    assert r.uncovered.area < 1e-6


def test_no_spraying_no_coverage() -> None:
    traj = ideal_trajectory(STRAIGHT, rate_hz=50.0)
    r = coverage(STRAIGHT, traj.xy, np.zeros(len(traj), bool))
    assert r.coverage_pct == 0.0 and r.sprayed.is_empty
    assert r.uncovered.area == pytest.approx(r.ideal_area_m2)


# --- hand-computed cases --------------------------------------------------------------
def test_sidestep_loses_the_expected_area() -> None:
    # 2 m swath (d = 1) along y = 0, sidestep of 1.5 m to the right between x = -3 and 3.
    # Ideal strip: 42 x 2 = 84 m². The lateral legs cover x in [-4, -2] and [2, 4] fully;
    # the strip x in [-2, 2], y in [-0.5, 1] (4 x 1.5 = 6 m²) is missed.
    r = coverage(STRAIGHT, np.array(SIDESTEP, float), np.ones(len(SIDESTEP), bool))
    assert r.ideal_area_m2 == pytest.approx(84.0)
    assert r.coverage_area_m2 == pytest.approx(78.0, abs=1e-9)
    assert r.coverage_pct == pytest.approx(100.0 * 78.0 / 84.0, abs=1e-9)
    assert r.uncovered.symmetric_difference(shapely.box(-2, -0.5, 2, 1)).area < 1e-9


def test_spraying_gap_loses_the_expected_area() -> None:
    # sprayer off between x = -5 and x = 5 (two runs): each run gets square caps, so the
    # unsprayed stretch is x in [-4, 4] → 8 x 2 = 16 m² of 84 m² missed
    xy = np.column_stack((np.linspace(-20, 20, 401), np.zeros(401)))
    on = (xy[:, 0] <= -5.0) | (xy[:, 0] >= 5.0)
    r = coverage(STRAIGHT, xy, on)
    assert r.coverage_area_m2 == pytest.approx(84.0 - 16.0, abs=1e-9)
    assert len(spraying_runs(xy, on)) == 2


def test_single_sample_run_is_a_square() -> None:
    g = sprayed_region(np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([True, False]), 2.0)
    assert g.area == pytest.approx(4.0)


def test_reversal_gets_square_caps_not_a_mitre_spike() -> None:
    # out 10 m and almost straight back: split at the sharp turn, each side with a square cap
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 0.05]])
    g = swath([xy], 2.0)
    minx, miny, maxx, maxy = g.bounds
    assert maxx == pytest.approx(11.0, abs=0.01)  # cap, not the 5 d mitre spike to x = 15
    assert minx == pytest.approx(-1.0, abs=0.01)


def test_mitre_corner_is_square() -> None:
    g = swath([np.array([[0.0, 0.0], [10.0, 0.0], [10.0, -5.0]])], 2.0)
    assert g.area == pytest.approx(12.0 * 2.0 + 2.0 * 5.0)
    assert g.covers(shapely.Point(10.99, 0.99))  # the outer corner is square


# --- the raster oracle --------------------------------------------------------------------
def _compare(mission: Mission, paths: list[np.ndarray], angle_deg: float = 0.0) -> None:
    """Shapely coverage of the spray runs ``paths`` against the raster oracle, to 0.1 %.

    The scene is rotated by ``angle_deg`` so that long straight swath edges do not line up
    with the raster rows: a near-horizontal edge just off a row of cell centres biases a
    cell-centre raster by up to h/2 per metre, which is sampling error, not a disagreement.
    """
    mission = rotated_mission(mission, angle_deg)
    paths = [rotate(p, angle_deg) for p in paths]
    xy, on = [], []
    for i, p in enumerate(paths):
        if i:  # one sample with the sprayer off separates the runs
            xy.append(p[:1])
            on.append(np.zeros(1, bool))
        xy.append(p)
        on.append(np.ones(len(p), bool))
    xy, on = np.concatenate(xy), np.concatenate(on)
    assert len(spraying_runs(xy, on)) == len(paths)
    r = coverage(mission, xy, on)
    region = ideal_region(mission)
    assert region.convex_hull.area == pytest.approx(region.area)  # a rectangle for these missions
    ideal = np.asarray(region.convex_hull.exterior.coords)[:-1]
    oracle = oracle_coverage_area(paths, mission.path_gap_m, ideal)
    assert abs(r.coverage_area_m2 - oracle) <= 1e-3 * r.ideal_area_m2, (r.coverage_area_m2, oracle)
    assert abs(r.coverage_area_m2 - oracle) <= 1e-3 * r.coverage_area_m2


def test_oracle_sharp_sidestep() -> None:
    _compare(STRAIGHT, [np.array(SIDESTEP, float)])


@pytest.mark.parametrize("angle", [17.0, 33.3])
def test_oracle_sharp_sidestep_rotated(angle: float) -> None:
    _compare(STRAIGHT, [np.array(SIDESTEP, float)], angle)


@pytest.mark.parametrize(("sigma", "angle"), [(0.2, 17.0), (0.4, 33.3), (0.6, 17.0)])
def test_oracle_smooth_sidestep_dense(sigma: float, angle: float) -> None:
    # rounded corners, 1 cm spacing: exercises the decimation too
    _compare(STRAIGHT, [smooth_path(SIDESTEP, spacing=0.01, sigma_m=sigma)], angle)


def test_oracle_smooth_boustrophedon_with_avoidances_and_a_spray_gap() -> None:
    m = paper_mission(4.0)
    wp = m.spray_path_xy
    corners = [wp[0], (-3, 0), (-3, -1.3), (2, -1.3), (2, 0), wp[1], wp[2], (12, -4), (12, -5.4), (8, -5.4), (8, -4), wp[3]]
    corners += list(wp[4:])
    path = smooth_path(corners, spacing=0.02, sigma_m=0.3)
    # sprayer off for a while on the third line
    k = np.flatnonzero((np.abs(path[:, 1] + 8.0) < 1e-3) & (path[:, 0] > -5) & (path[:, 0] < 0))
    _compare(m, [path[: k[0]], path[k[-1] :]], 17.0)


def test_oracle_classifies_every_cell_like_shapely() -> None:
    # the strongest check: the swath rule rasterised independently picks exactly the cells
    # whose centres shapely's swath contains (up to centres on the boundary)
    path = smooth_path(SIDESTEP, spacing=0.01, sigma_m=0.4)
    r = coverage(STRAIGHT, path, np.ones(len(path), bool))
    grid, h = raster_swath([path], 2.0, -21.0, 21.0, -1.0, 1.0)
    px, py = np.meshgrid(np.arange(-21 + h / 2, 21, h), np.arange(-1 + h / 2, 1, h))
    ours = shapely.intersects_xy(r.covered, px, py)
    differ = grid ^ ours
    if differ.any():
        near = shapely.distance(r.covered.boundary, shapely.points(px[differ], py[differ]))
        assert np.all(near < 2e-3), near.max()  # within the decimation tolerance of the edge
    assert grid.sum() > 0.8 * grid.size


def test_oracle_rejects_a_wrong_swath() -> None:
    # the comparison is sharp enough to notice a 1 cm wider swath
    path = np.array(SIDESTEP, float)
    r = coverage(Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], 3.5, 2.02), path, np.ones(len(path), bool))
    oracle = oracle_coverage_area([path], 2.0, [(-21, -1), (21, -1), (21, 1), (-21, 1)])
    assert abs(r.coverage_area_m2 - oracle) > 1e-3 * 84.0


# --- decimation accuracy and properties ----------------------------------------------------
def test_decimation_is_accurate_on_dense_paths() -> None:
    path = smooth_path(SIDESTEP, spacing=0.004, sigma_m=0.5)
    on = np.ones(len(path), bool)
    exact = coverage(STRAIGHT, path, on, tolerance_m=0.0).coverage_area_m2
    fast = coverage(STRAIGHT, path, on).coverage_area_m2
    assert abs(fast - exact) < 1e-4 * 84.0


point = st.tuples(st.floats(-25, 25), st.floats(-4, 4))
polyline = st.lists(point, min_size=1, max_size=8).map(lambda p: np.array(p, float))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(paths=st.lists(polyline, min_size=1, max_size=3), gap=st.floats(0.5, 5.0))
def test_coverage_is_a_percentage(paths: list[np.ndarray], gap: float) -> None:
    m = Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], 3.0, gap)
    xy = np.concatenate(paths)
    on = np.ones(len(xy), bool)
    r = coverage(m, xy, on)
    assert 0.0 <= r.coverage_pct <= 100.0 + 1e-9
    assert r.coverage_area_m2 <= r.ideal_area_m2 + 1e-9
    assert r.coverage_area_m2 + r.uncovered.area == pytest.approx(r.ideal_area_m2, rel=1e-9, abs=1e-9)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(a=polyline, b=polyline, gap=st.floats(0.5, 5.0))
def test_adding_a_spray_run_never_lowers_coverage(a: np.ndarray, b: np.ndarray, gap: float) -> None:
    m = Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], 3.0, gap)
    base = coverage(m, a, np.ones(len(a), bool)).coverage_area_m2
    xy = np.concatenate((a, [a[-1]], b))
    on = np.concatenate((np.ones(len(a), bool), [False], np.ones(len(b), bool)))
    more = coverage(m, xy, on).coverage_area_m2
    assert more >= base - 1e-9 * max(1.0, base)


@settings(max_examples=40, deadline=None)
@given(dx=st.floats(-3, 3), dy=st.floats(-3, 3), gap=st.floats(0.5, 4.0))
def test_coverage_is_translation_invariant(dx: float, dy: float, gap: float) -> None:
    m = Mission([(-20, 0, 0), (-20, 0, 3), (20, 0, 3)], 3.0, gap)
    m2 = Mission(np.asarray(m.waypoints) + [dx, dy, 0.0], 3.0, gap)
    path = np.array(SIDESTEP, float)
    a = coverage(m, path, np.ones(len(path), bool)).coverage_pct
    b = coverage(m2, path + [dx, dy], np.ones(len(path), bool)).coverage_pct
    assert a == pytest.approx(b, abs=1e-6)
    assert math.isfinite(a)


def _hairpin(r: float) -> np.ndarray:
    """Out along y = 0 to x = 10, a half loop of radius r in ~1 mm steps past x = 10, back along y = 2 r."""
    out = np.column_stack((np.linspace(0.0, 10.0, 1001), np.zeros(1001)))
    th = np.linspace(-np.pi / 2, np.pi / 2, max(8, int(np.pi * r / 1e-3)))
    loop = np.column_stack((10.0 + r * np.cos(th), r + r * np.sin(th)))
    back = np.column_stack((np.linspace(10.0, 0.0, 1001), np.full(1001, 2 * r)))
    return np.vstack((out, loop, back))


@pytest.mark.parametrize("tol", [0.0, 1e-3])
def test_tight_hairpin_is_a_reversal_with_square_caps(tol: float) -> None:
    # a 1 cm overshoot loop at a 2 m swath is a stop and reverse: square caps d past the tip
    r = 0.01
    g = sprayed_region(_hairpin(r), np.ones(2002 + int(np.pi * r / 1e-3), bool), 2.0, tolerance_m=tol)
    minx, miny, maxx, maxy = g.bounds
    assert maxx == pytest.approx(10.0 + r + 1.0, abs=2e-3)
    assert g.area == pytest.approx((11.0 + r + 1.0) * (2.0 + 2 * r), rel=1e-4)  # the full rectangle


@pytest.mark.parametrize(("r", "tol"), [(0.05, 0.0), (0.05, 1e-3), (0.2, 1e-3)])
def test_wider_loops_are_smooth_turns_without_spikes(r: float, tol: float) -> None:
    # a loop several times GEOS's simplification scale is a smooth U-turn: its outer edge is
    # round (radius r + d), never a mitre spike
    xy = _hairpin(r)
    g = sprayed_region(xy, np.ones(len(xy), bool), 2.0, tolerance_m=tol)
    maxx = g.bounds[2]
    assert maxx == pytest.approx(10.0 + r + 1.0, abs=5e-3)
    half_disc = 0.5 * np.pi * (1.0 + r) ** 2
    assert g.area == pytest.approx(11.0 * (2.0 + 2 * r) + half_disc, rel=1e-3)


def test_doctests_of_the_coverage_module() -> None:
    import doctest

    import sprayavoid.metrics.coverage as mod

    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
