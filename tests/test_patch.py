"""Issue 11: the sprayer's on/off rule, the patch planner (hand-made and random holes and
obstacles), the missed-area and overlap metrics against a raster oracle, and a small mission
flown with its patch in the same run."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage
from shapely.geometry import LineString, Point, box

from sprayavoid.control.guidance import GS_LEG
from sprayavoid.metrics.missed import SPRAY_KEYS, spray_metrics
from sprayavoid.metrics.trajectory import Trajectory
from sprayavoid.mission.patch import TRACK_TOL_M, pass_swath, plan_patch, unreachable_region
from sprayavoid.mission.scenario import SprayerSpec, scenario_from_dict
from sprayavoid.mission.waypoints import SPRAY_PHASES, leg_flag_table, sprayer_on_log
from sprayavoid.sim.core import L_LEG, L_PHASE, L_T, L_VX, L_VY, N_LOG
from sprayavoid.sim.sprayer import Sprayer, pump_states


# --- the sprayer -----------------------------------------------------------------------------
def test_sprayer_defaults_are_ardupilots():
    """SPRAY_SPEED_MIN 100 cm/s, turn-on delay 100 ms, shut-off delay 1000 ms (AC_Sprayer)."""
    spec = SprayerSpec()
    assert (spec.rule, spec.min_speed_mps, spec.on_delay_s, spec.off_delay_s) == ("speed", 1.0, 0.1, 1.0)


def test_sprayer_speed_rule_on_off_delays_and_command():
    s = Sprayer("speed", min_speed_mps=1.0, on_delay_s=0.1, off_delay_s=1.0)
    dt = 0.01
    t = np.arange(0.0, 6.0, dt)
    speed = np.select([t < 1.0, t < 3.0, t < 3.5, t < 4.5], [0.5, 2.0, 0.3, 2.0], 2.0)
    cmd = t < 5.0
    on = s.update(t, speed, cmd)
    # slow at first: off whatever the command
    assert not on[t < 1.0].any()
    # on strictly more than 0.1 s after the speed reached 1 m/s (t = 1.0)
    first = t[np.argmax(on)]
    assert first == pytest.approx(1.11, abs=1e-9)
    # a 0.5 s slow stretch (shorter than the 1 s off delay) keeps the pump on
    assert on[(t > 1.2) & (t < 5.0)].all()
    # the command stops it at once
    assert not on[t >= 5.0].any()
    # a slow stretch longer than the off delay stops it 1 s (plus one sample) after it began
    s2 = Sprayer("speed", 1.0, 0.1, 1.0)
    speed2 = np.where(t < 2.0, 2.0, 0.2)
    on2 = s2.update(t, speed2, np.ones_like(t, dtype=bool))
    last = t[len(on2) - 1 - np.argmax(on2[::-1])]
    assert last == pytest.approx(3.0, abs=1e-9)


def test_sprayer_chunks_equal_one_pass_and_legs_rule_follows_command():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 30.0, 0.005)
    speed = np.abs(np.cumsum(rng.normal(0.0, 0.05, len(t))))
    cmd = (t % 7.0) < 5.0
    whole = Sprayer("speed").update(t, speed, cmd)
    s = Sprayer("speed")
    cuts = np.sort(rng.choice(len(t), 40, replace=False))
    parts = [s.update(t[a:b], speed[a:b], cmd[a:b]) for a, b in zip([0, *cuts], [*cuts, len(t)], strict=True)]
    assert np.array_equal(np.concatenate(parts), whole)
    assert whole.any() and not whole.all()
    assert np.array_equal(Sprayer("legs").update(t, speed, cmd), cmd)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.5), st.floats(0.0, 2.0))
def test_compiled_pump_rule_equals_its_python_reference(seed, on_delay, off_delay):
    """The compiled ``pump_states`` against its own Python body (``py_func``), state carried over."""
    rng = np.random.default_rng(seed)
    n = 400
    t = np.cumsum(rng.uniform(0.001, 0.05, n))
    fast = rng.random(n) < rng.uniform(0.2, 0.9)
    cmd = rng.random(n) < 0.9
    outs, states = [], []
    for kernel in (pump_states, pump_states.py_func):
        state = np.array([float(rng.integers(2)), np.nan, np.nan]) if not states else states[0][0].copy()
        start = state.copy()
        out = np.zeros(n, dtype=np.bool_)
        kernel(t, fast, cmd, on_delay, off_delay, state, out)
        outs.append(out)
        states.append((start, state))
    assert np.array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(states[0][1], states[1][1])
    assert not outs[0][~cmd].any()  # the command stops the pump at once


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["speed", "legs"]))
def test_log_pass_equals_the_array_rule_in_chunks(seed, rule):
    """``Sprayer.update_log`` (one compiled pass over dense-log rows) against the array version it
    replaced in the loop: ``sprayer_on_log`` for the command, ``update`` for the pump, the edges
    from numpy — over random rows fed in random chunks, the pump's state carried over."""
    rng = np.random.default_rng(seed)
    n = 600
    rows = np.zeros((n, N_LOG))
    rows[:, L_T] = np.cumsum(rng.uniform(0.001, 0.02, n))
    rows[:, L_VX], rows[:, L_VY] = rng.normal(0.0, 1.2, n), rng.normal(0.0, 0.6, n)
    rows[:, L_PHASE] = rng.integers(0, 4, n)
    rows[:, L_LEG] = rng.integers(-1, 9, n)
    flags = tuple(bool(f) for f in rng.random(6) < 0.7)
    table = leg_flag_table(flags)
    fast_s, ref_s = Sprayer(rule, 1.0, 0.1, 0.5), Sprayer(rule, 1.0, 0.1, 0.5)
    cuts = np.sort(rng.choice(np.arange(1, n), 12, replace=False))
    for a, b in zip([0, *cuts], [*cuts, n], strict=True):
        chunk = rows[a:b]
        cmd, on, edges = fast_s.update_log(chunk, table, SPRAY_PHASES)
        ref_cmd = sprayer_on_log(chunk[:, L_PHASE], chunk[:, L_LEG], flags, table)
        ref_on = ref_s.update(chunk[:, L_T], np.hypot(chunk[:, L_VX], chunk[:, L_VY]), ref_cmd)
        assert np.array_equal(cmd, ref_cmd)
        assert np.array_equal(on, ref_on)
        assert np.array_equal(edges, np.flatnonzero(ref_on[1:] != ref_on[:-1]) + 1)
        assert fast_s.on == ref_s.on


# --- the patch planner -----------------------------------------------------------------------
def _route_legs(plan, start):
    pts = [tuple(start), *plan.route]
    return [LineString([a, b]) for a, b in zip(pts[:-1], pts[1:], strict=True)]


def _check_clear(plan, start, footprints, d_s):
    for leg in _route_legs(plan, start):
        for fp in footprints:
            assert leg.distance(fp) >= d_s - 1e-6, (leg, fp)


def test_planner_covers_hand_made_holes_without_obstacles():
    holes = shapely.union_all([box(0, 0, 6, 1.5), box(10, -3, 11, 3), Point(20, 0).buffer(1.7), box(-9, 4, -2, 4.3)])
    plan = plan_patch(holes, [], width_m=2.0, safe_distance_m=1.0, start_xy=(-5.0, 0.0), min_area_m2=0.5)
    assert plan.pieces == 4
    assert shapely.difference(holes, pass_swath(plan.passes, 2.0 - 2 * TRACK_TOL_M)).area < 1e-6
    assert plan.residual_m2 < 1e-6


def test_planner_holes_beside_obstacles_covered_up_to_the_unreachable_ring():
    """A pole and a pillar with the strips an avoidance leaves; d_s = 1 m, L_SP = 3 m (nothing
    unreachable) and 2 m (a thin ring is)."""
    fps = [Point(0, 0).buffer(0.1), box(9, -1, 11, 1)]
    holes = shapely.difference(
        shapely.union_all([box(-4, -1.5, 4, 1.5), box(-0.5, -4, 0.5, 4), box(7, -2.5, 13, 2.5)]), shapely.union_all(fps)
    )
    for width in (3.0, 2.0):
        plan = plan_patch(holes, fps, width_m=width, safe_distance_m=1.0, start_xy=(-10.0, 0.0))
        _check_clear(plan, (-10.0, 0.0), fps, 1.0)
        left = shapely.difference(holes, pass_swath(plan.passes, width - 2 * TRACK_TOL_M))
        reach = unreachable_region(fps, 1.0, width)
        # outside the ring only the cusps at the pillar's corners (between the tangent passes of
        # two faces) may stay, each below the planner's residual threshold
        rest = shapely.difference(left, reach)
        assert rest.area < 0.1
        assert all(p.area < 0.02 for p in getattr(rest, "geoms", [rest]))
        if width == 3.0:
            assert reach.area == pytest.approx(shapely.union_all(fps).area, rel=1e-9)  # nothing but the footprints


@st.composite
def _scene(draw):
    n = draw(st.integers(0, 3))
    fps = []
    for _ in range(n):
        x, y = draw(st.floats(-12, 12)), draw(st.floats(-6, 6))
        if draw(st.booleans()):
            fps.append(Point(x, y).buffer(draw(st.floats(0.05, 0.6))))
        else:
            w, h, a = draw(st.floats(0.2, 2.0)), draw(st.floats(0.2, 2.0)), draw(st.floats(0, 180))
            fps.append(shapely.affinity.rotate(box(x - w / 2, y - h / 2, x + w / 2, y + h / 2), a))
    holes = []
    for _ in range(draw(st.integers(1, 4))):
        x, y = draw(st.floats(-14, 14)), draw(st.floats(-8, 8))
        w, h, a = draw(st.floats(0.3, 8.0)), draw(st.floats(0.3, 3.0)), draw(st.floats(0, 180))
        holes.append(shapely.affinity.rotate(box(x - w / 2, y - h / 2, x + w / 2, y + h / 2), a))
    d_s = draw(st.sampled_from([1.0, 1.48, 2.0]))
    width = draw(st.sampled_from([2.0, 3.0, 4.0]))
    hole = shapely.union_all(holes)
    if fps:
        hole = shapely.difference(hole, shapely.union_all(fps))
    return fps, hole, d_s, width


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_scene())
def test_planner_random_holes_never_within_d_s_and_covers_what_it_can(scene):
    fps, hole, d_s, width = scene
    start = (-20.0, -12.0)
    plan = plan_patch(hole, fps, width_m=width, safe_distance_m=d_s, start_xy=start, min_area_m2=0.5)
    # no leg of the route (passes and connections) within d_s of a footprint
    _check_clear(plan, start, fps, d_s)
    assert len(plan.route) == len(plan.spray)
    if fps:
        return  # coverage with obstacles is checked on the hand-made scenes (squeezed gaps may defeat it)
    # without obstacles every piece of at least 0.5 m² is covered completely
    big = [p for p in getattr(hole, "geoms", [hole]) if p.area >= 0.5]
    if big:
        left = shapely.difference(shapely.union_all(big), pass_swath(plan.passes, width - 2 * TRACK_TOL_M))
        assert left.area < 1e-3


# --- the metrics against a raster oracle -----------------------------------------------------
def test_missed_and_overlap_metrics_against_a_raster():
    """Straight spraying runs along x (square-capped swaths are then rectangles), one pillar on
    line 2: line 2 dry around it (a hole near it), the east half of line 4 shifted 0.4 m south (a
    sliver far from it) and an extra pass over part of line 1 (sprayed twice: overlap)."""
    w, d_s = 2.0, 1.0
    ideal = box(-11, -7, 11, 1)  # lines at y = 0, -2, -4, -6 from x = -10 to 10, swath 2 m
    px0, px1, py0, py1 = -8.0, -7.0, -2.2, -1.8
    pillar = box(px0, py0, px1, py1)
    runs = [  # (x0, x1, y, leg)
        (-10.0, 10.0, 0.0, 1), (-5.0, 10.0, -2.0, 3), (-10.0, 10.0, -4.0, 5),
        (-10.0, 0.0, -6.0, 7), (0.0, 10.0, -6.4, 7), (-4.0, 4.0, 0.5, 9),
    ]
    t, xy, on, leg = [], [], [], []
    tt = 0.0
    for x0, x1, y, k in runs:
        xs = np.linspace(x0, x1, 400)
        for x in xs:
            t.append(tt)
            xy.append((x, y))
            on.append(True)
            leg.append(k)
            tt += 0.01
        t.append(tt)  # a pump-off sample between the runs
        xy.append((x1, y))
        on.append(False)
        leg.append(k + 1)
        tt += 0.01
    xy = np.asarray(xy)
    pos = np.column_stack((xy, np.full(len(xy), 3.0)))
    traj = Trajectory(np.asarray(t), pos, np.zeros((len(t), 3)), np.asarray(on), np.asarray(leg))
    m = spray_metrics(traj, ideal, [pillar], safe_distance_m=d_s, width_m=w)
    assert tuple(m) == SPRAY_KEYS and m["patch"] == "off"

    # raster: 2 cm cells
    h = 0.02
    gx = np.arange(-11 + h / 2, 11, h)
    gy = np.arange(-7 + h / 2, 1, h)
    gx2, gy2 = np.meshgrid(gx, gy)
    count = np.zeros(gx2.shape, dtype=int)
    for x0, x1, y, _ in runs:
        count += (gx2 >= x0 - w / 2) & (gx2 <= x1 + w / 2) & (gy2 >= y - w / 2) & (gy2 <= y + w / 2)
    in_pillar = (gx2 >= px0) & (gx2 <= px1) & (gy2 >= py0) & (gy2 <= py1)
    sprayable = ~in_pillar
    missed = sprayable & (count == 0)
    cell = h * h
    assert m["sprayable_area_m2"] == pytest.approx(sprayable.sum() * cell, rel=2e-3)
    assert m["sprayable_coverage_pct"] == pytest.approx(100 * (sprayable & (count > 0)).sum() / sprayable.sum(), abs=0.05)
    assert m["overlap_m2"] == pytest.approx((count >= 2).sum() * cell, rel=5e-3)
    # pieces: connected missed cells, near when a cell is within d_s + L_SP of the pillar
    lab, n = ndimage.label(missed)
    dx = np.maximum(np.maximum(px0 - gx2, gx2 - px1), 0.0)
    dy = np.maximum(np.maximum(py0 - gy2, gy2 - py1), 0.0)
    near_cell = np.hypot(dx, dy) <= d_s + w
    near = sliver = 0.0
    for k in range(1, n + 1):
        comp = lab == k
        if (comp & near_cell).any():
            near += comp.sum() * cell
        else:
            sliver += comp.sum() * cell
    assert near > 5.0 and sliver > 1.0  # the scene has both
    assert m["missed_near_obstacles_m2"] == pytest.approx(near, rel=1e-2)
    assert m["missed_slivers_m2"] == pytest.approx(sliver, rel=2e-2)


# --- a small mission flown with its patch ----------------------------------------------------
SMALL = {
    "name": "patch-small",
    "liquid_level": 0.5,
    "mission": {
        "speed_mps": 2.5, "takeoff_hold_s": 1.0, "patch": "end",
        "boustrophedon": {"x_range_m": [-7.0, 7.0], "y_range_m": [-2.0, 0.0], "path_gap_m": 2.0, "altitude_m": 3.0,
                          "start_corner": "nw", "direction_deg": 0.0, "last_line": "far_edge", "edge_offset_m": 0.0},
    },
    "obstacles": [{"type": "cylinder", "name": "pole", "center_m": [0.0, -1.0], "diameter_m": 0.3, "height_m": 6.0}],
    "avoidance": {"safe_distance_multiplier": 2.0},
}


@pytest.fixture(scope="module")
def small_runs():
    from sprayavoid.app.run import run_scenario

    on = run_scenario(scenario_from_dict(SMALL))
    off = run_scenario(scenario_from_dict({**SMALL, "mission": {**SMALL["mission"], "patch": "off"}}))
    return on, off


def test_small_mission_patch_flown_in_the_same_run(small_runs):
    on, off = small_runs
    s, s0 = on.summary, off.summary
    assert s["status"] == "completed" and s0["status"] == "completed"
    assert s["collisions"] == 0
    assert s["patch"] == "end" and s0["patch"] == "off"
    # the lines are the same flight: the patch starts where the patch-off run ends
    assert s["lines_time_s"] == pytest.approx(s0["mission_time_s"], abs=1e-6)
    assert s["sprayable_coverage_before_patch_pct"] == pytest.approx(s0["sprayable_coverage_pct"], abs=1e-9)
    assert s["patch_passes"] >= 1 and s["patch_length_m"] > 0.0
    assert s["mission_time_s"] == pytest.approx(s["lines_time_s"] + s["patch_time_s"], abs=1e-6)
    # the patch sprays what the lines missed
    assert s["sprayable_coverage_pct"] > s0["sprayable_coverage_pct"] + 0.5
    # patch legs flagged in the tick log, pump column present
    ticks = on.result.ticks
    assert ticks["patch"].any() and not off.result.ticks["patch"].any()
    assert (ticks["t"][ticks["patch"]] >= s["lines_time_s"] - 0.1).all()
    # the honest sprayer: never on below 1 m/s once the off delay has run out, and the metrics used it
    pump = on.result.spray["pump"]
    assert np.array_equal(on.trajectory.spraying, pump)
    assert len(pump) == len(on.result.dense)


def test_paper_rule_without_patch_matches_the_phase_rule(small_runs):
    """The legs rule sprays exactly on the spray legs and their alignments (the paper's rule)."""
    from sprayavoid.app.run import run_scenario

    sc = scenario_from_dict({**SMALL, "mission": {**SMALL["mission"], "patch": "off"}, "sprayer": {"rule": "legs"}})
    out = run_scenario(sc)
    d = out.result.dense
    phase_rule = (d[:, 14] == 1) | (d[:, 14] == 2)
    assert np.array_equal(out.trajectory.spraying, phase_rule)
    assert math.isfinite(out.summary["coverage_pct"])


def test_planner_starts_from_outside_the_field_and_stays_in_it():
    """The lines may end past the field's edge (an overshoot): the route first comes back in,
    then every pass and connection stays inside the field grown by half a swath."""
    bounds = box(-1.0, -1.0, 31.0, 31.0)
    holes = shapely.union_all([box(2, 2, 8, 3), box(20, 25, 28, 26.5)])
    fps = [Point(15, 15).buffer(0.3)]
    start = (32.5, 29.0)
    plan = plan_patch(holes, fps, width_m=2.0, safe_distance_m=1.0, start_xy=start, bounds=bounds)
    assert plan.skipped_passes == 0 and len(plan.passes) >= 2
    assert bounds.contains(Point(plan.route[0]))
    for leg in _route_legs(plan, start)[1:]:
        assert bounds.buffer(1e-6).contains(leg)
    _check_clear(plan, start, fps, 1.0)


# --- what the machine is shown on a patch pass ------------------------------------------------
def test_a_patch_pass_hides_from_the_machine_only_what_lies_past_where_it_stops(vehicle) -> None:
    """A pass (10, 0) → (20, 0): a target past its end, the overshoot of a stop begun there and
    d_s is dropped from the machine's radar frame; nearer ones, connections and the mission's
    legs see the frame unchanged."""
    from types import SimpleNamespace

    from sprayavoid.control.cascade import C_G, C_TAN_TILT
    from sprayavoid.control.guidance import GP_ACC_FRAC, GP_SH_LAG
    from sprayavoid.messages import RadarFrame, RadarTarget
    from sprayavoid.sim.flight import Flight
    from sprayavoid.sim.patch_phase import PatchPhase, PatchSettings

    wp = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [10.0, 0.0, 3.0], [20.0, 0.0, 3.0], [20.0, 5.0, 3.0]])
    flight = Flight(vehicle, 0.5, wp, 2.5)
    phase = PatchPhase(PatchSettings("end", 0.5, box(0, -1, 20, 1), (), 1.0, 3.0))
    phase.first_leg, phase.plan = 2, SimpleNamespace(spray=[True, False])  # leg 2 sprays, leg 3 connects
    mount, d_s = 0.3, 1.0

    def frame(*forward):
        return RadarFrame(1.0, tuple(RadarTarget(f, 0.0, 0.0, f, 0.0, k) for k, f in enumerate(forward)))

    def seen(leg, x, vx, *forward):
        nav = np.zeros(13)
        nav[0], nav[2], nav[3] = x, 3.0, vx
        return [tg.forward_m for tg in phase.pass_view(frame(*forward), flight, leg, nav, mount, d_s).targets]

    # hovering at x = 12 on the pass: it stops 8 m on; kept up to 8 + d_s = 9 m from the centre
    assert seen(2, 12.0, 0.0, 8.0, 8.69, 8.71, 12.0) == [8.0, 8.69]
    # at 2 m/s the stop runs on for the shield's lag and the braking at this level
    acc = flight.gp[GP_ACC_FRAC] * flight.model[C_G] * flight.model[C_TAN_TILT]
    reach = 8.0 + 2.0 * flight.gp[GP_SH_LAG] + 4.0 / (2.0 * acc) + d_s
    assert seen(2, 12.0, 2.0, reach - mount - 0.01, reach - mount + 0.01) == [pytest.approx(reach - mount - 0.01)]
    # a connection, a mission leg and a frame without targets: unchanged
    assert seen(3, 20.0, 0.0, 3.0, 30.0) == [3.0, 30.0]
    assert seen(1, 0.0, 0.0, 3.0, 30.0) == [3.0, 30.0]
    empty = RadarFrame(1.0, ())
    assert phase.pass_view(empty, flight, 2, np.zeros(13), mount, d_s) is empty


def test_short_connections_take_the_heading_of_the_pass_they_lead_to():
    """``hold_pass_headings``: a chain of connection legs no longer than the limit gets the heading
    (and its cosine and sine) of the pass after it, its direction unchanged; a longer chain keeps
    facing where it goes, and the passes keep theirs."""
    from sprayavoid.control.guidance import LT_COS, LT_PSI, LT_SIN, LT_UX, LT_UY, leg_table
    from sprayavoid.sim.patch_phase import hold_pass_headings

    # mission: takeoff and one line; route: 3 m north to pass 1 (east), a 2-leg connection of 4 m
    # going north then west, pass 2 (west), a 20 m connection south, pass 3 (east)
    wp = np.array([(0, 0, 0), (0, 0, 3), (10, 0, 3),  # mission (legs 0, 1)
                   (10, 3, 3), (14, 3, 3),  # route leg 0 (connection), leg 1 (pass 1)
                   (14, 5, 3), (12, 5, 3), (8, 5, 3),  # legs 2, 3 (connection 4 m), leg 4 (pass 2, west)
                   (8, -15, 3), (12, -15, 3)], dtype=float)  # leg 5 (connection 20 m), leg 6 (pass 3)
    legs = leg_table(wp)
    before = legs.copy()
    first = 2  # flight leg of route leg 0
    spray = [False, True, False, False, True, False, True]
    assert hold_pass_headings(legs, first, spray, 12.0) == 3
    for k, (psi, cos, sin) in ((first, (0.0, 1.0, 0.0)), (first + 2, (math.pi, -1.0, 0.0)), (first + 3, (math.pi, -1.0, 0.0))):
        assert legs[k, LT_PSI] == pytest.approx(psi)  # the heading of the pass after the chain
        assert (legs[k, LT_COS], legs[k, LT_SIN]) == pytest.approx((cos, sin), abs=1e-12)
        np.testing.assert_array_equal(legs[k, [LT_UX, LT_UY]], before[k, [LT_UX, LT_UY]])  # its own direction
    unchanged = [k for k in range(len(legs)) if k not in (first, first + 2, first + 3)]  # passes, the long chain
    np.testing.assert_array_equal(legs[unchanged], before[unchanged])
    assert hold_pass_headings(legs.copy(), first, spray, 0.0) == 0


def test_a_patch_leg_without_progress_is_given_up_not_the_mission():
    """The progress watchdog on a patch leg (the lines are done): the leg is given up and the
    route flown on, as for a leg the shield holds — the mission is not ``blocked``. On the lines
    it still ends the mission (tests/test_watchdog.py, tests/test_loop_safety.py)."""
    from sprayavoid.app.run import simulator

    sim = simulator(scenario_from_dict(SMALL))
    while sim.step() and (sim.patch.first_leg < 0 or int(sim.flight.gs[GS_LEG]) <= sim.patch.first_leg):
        pass
    assert not sim.stopped and sim.patch.is_patch_leg(int(sim.flight.gs[GS_LEG]))
    leg = int(sim.flight.gs[GS_LEG])
    sim.watchdog.stalled = lambda *a: True  # no progress from here on, whatever the vehicle does
    sim.step()
    assert not sim.stopped and sim.patch.skipped_legs == 1 and int(sim.flight.gs[GS_LEG]) > leg
    while sim.step():
        pass
    assert sim.status == "completed" and sim.patch.skipped_legs >= 2


def test_a_connection_held_short_of_its_pass_ends_there_and_the_pass_is_flown():
    """sim.patch_phase.PatchPhase.end_held_connection: the shield holds the vehicle on a patch
    connection, its end (the pass start) inside a kept disc — after PATCH_END_HELD_S the
    connection ends where the vehicle is and the pass it leads to comes next (its alignment),
    instead of both being given up after blocked_after_s (skip_leg, which goes on past the pass).
    Not before that time, not on a pass, not with the end reachable."""
    from types import SimpleNamespace

    from sprayavoid.control.guidance import GS_PHASE, PH_ALIGN, PH_TRACK
    from sprayavoid.sim.flight import Flight
    from sprayavoid.sim.join_phase import JoinPhase
    from sprayavoid.sim.patch_phase import PATCH_END_HELD_S, PatchPhase, PatchSettings
    from sprayavoid.vehicle.params import default_vehicle

    # legs 1 (the mission's line), 2 (a connection), 3 (a pass), 4 (a connection), 5 (a pass)
    wp = np.array([[0, 0, 0], [0, 0, 3], [10, 0, 3], [10, 3, 3], [0, 3, 3], [0, 6, 3], [10, 6, 3]], dtype=float)
    phase = PatchPhase(PatchSettings("end", 0.5, box(0, -1, 10, 7), (), 1.0, 3.0))
    phase.first_leg, phase.plan = 2, SimpleNamespace(spray=[False, True, False, True])
    over = np.array([[10.3, 3.4, 1.0]])  # covers the connection's end (10, 3): out of reach

    def held_on(leg: int, discs: np.ndarray):
        f = Flight(default_vehicle(), 0.1, wp, 3.5)
        f.gs[GS_PHASE], f.gs[GS_LEG] = PH_TRACK, leg
        f.shield_obstacles = discs
        return f

    f, join = held_on(2, over), JoinPhase()
    assert not phase.end_held_connection(f, 2, 0.5 * PATCH_END_HELD_S, join)  # not held long enough yet
    assert not phase.end_held_connection(f, 3, PATCH_END_HELD_S, join)  # a pass is no connection
    reachable = held_on(2, np.array([[11.6, 3.0, 1.4]]))  # its edge 0.2 m past the end
    assert not phase.end_held_connection(reachable, 2, PATCH_END_HELD_S, join)
    assert (f.gs[GS_PHASE], f.gs[GS_LEG]) == (PH_TRACK, 2) and join.ends_given_up == 0
    assert phase.end_held_connection(f, 2, PATCH_END_HELD_S, join)
    assert (f.gs[GS_PHASE], f.gs[GS_LEG]) == (PH_ALIGN, 3) and join.ends_given_up == 1  # on to its pass
    g = held_on(2, over)
    assert phase.skip_leg(g, 2) and int(g.gs[GS_LEG]) == 4  # what the blocked wait used to do: the pass lost
