"""One test per transition row (guard true → its target; guard false → stays), and table structure.

Every row of :data:`TRANSITIONS` must have a scenario in :data:`SCENARIOS`; a new row without
one fails ``test_every_row_has_a_scenario`` and its own parametrised case.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import pytest
from test_avoidance_support import avoiding_memory, lasers, perception

from sprayavoid.avoidance.config import AvoidanceConfig, default_config
from sprayavoid.avoidance.machine import Memory, step, visited_states
from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.avoidance.table import (
    COMMAND_TEXT,
    MANOEUVRE_STATES,
    ROWS_BY_STATE,
    STATE_BY_NAME,
    STATE_NAMES,
    TRANSITIONS,
    render_markdown,
    render_mermaid,
)
from sprayavoid.avoidance.velocity import PAPER_REFERENCE
from sprayavoid.messages import Perception, RadarTarget, RememberedObstacle
from sprayavoid.vehicle.params import default_vehicle

CFG = default_config()
CFG_POSITION = AvoidanceConfig.from_vehicle(default_vehicle(), AvoidanceOptions(recovery="position"), PAPER_REFERENCE)
T0 = 1.0  # memory's last tick
T1 = 1.01  # this tick (dt = 10 ms, far below t_TR ≈ 61 ms)


def tgt(lateral: float, rng: float = 2.0, tid: int = 1) -> RadarTarget:
    fwd = math.sqrt(rng * rng - lateral * lateral)
    return RadarTarget(rng, math.atan2(lateral, fwd), lateral, fwd, abs(lateral), tid)


# A "neutral" situation per state: fresh data and no guard of that state true.
NEUTRAL: dict[str, tuple[dict, tuple[RadarTarget, ...]]] = {
    "q0": ({}, ()),
    "q1": ({}, (tgt(0.0, 2.5),)),
    "q2": ({"avoided_lateral_m": 0.3}, (tgt(0.3),)),
    "q3": ({"avoided_lateral_m": 0.1}, (tgt(0.1),)),
    "q4": ({"avoided_lateral_m": -0.1, "right": False}, (tgt(-0.1),)),
    "q5": ({"offset_s": -0.5}, (tgt(0.6),)),
    "q6": ({"offset_s": -0.6}, (tgt(0.9, 1.0),)),
    "q7": ({"offset_s": 0.6, "right": False}, (tgt(-0.9, 1.0),)),
    "q8": ({"offset_s": -0.6}, ()),
    "q9": ({"offset_s": -0.6}, ()),
    "q10": ({"offset_s": 0.6, "right": False}, ()),
}

Case = tuple[Memory, Perception, AvoidanceConfig]


def case(state: str, mem: dict | None = None, targets=None, laser: dict | None = None, cfg: AvoidanceConfig = CFG, **pkw) -> Case:
    base_mem, base_targets = NEUTRAL[state]
    m = avoiding_memory(state, last_t_s=T0, last_data_t_s=T0, **{**base_mem, **(mem or {})})
    tg = base_targets if targets is None else targets
    if targets is None and state == "q2":  # the radar sees the avoided obstacle where the memory says
        tg = (tgt(m.avoided_lateral_m),)
    p = perception(T1, tuple(tg), lasers(T1, **(laser or {})), **pkw)
    return m, p, cfg


def _sensor_loss(state: str) -> tuple[Case, Case]:
    extra = {"safety_stop": True} if state == "q2" else {}
    lost = avoiding_memory(state, last_t_s=T0, last_data_t_s=0.0, **{**NEUTRAL[state][0], **extra})
    p_lost = Perception(T1, perception(T1, radar_valid=False).radar, lasers(T1, valid=False), 1.0, 0.1, 3.5)
    return (lost, p_lost, CFG), case(state, extra)


def _new_threat(state: str) -> tuple[Case, Case]:
    neutral_targets = NEUTRAL[state][1]
    return case(state, targets=(*neutral_targets, tgt(0.0, 1.5, tid=2))), case(
        state, targets=(*neutral_targets, tgt(0.0, 1.5, tid=1))
    )


SCENARIOS: dict[str, Callable[[], tuple[Case, Case]]] = {
    # d_SD + d_S1 = 2.83 m at 10 %, 3.5 m/s, plus the reaction allowance 0.7 s × 3.5 m/s = 2.45 m
    "q0_threat_in_range": lambda: (case("q0", targets=(tgt(0.0, 5.2),)), case("q0", targets=(tgt(0.0, 5.35),))),
    "q1_threat_within_s1": lambda: (case("q1", targets=(tgt(0.0, 2.1),)), case("q1", targets=(tgt(0.0, 2.2),))),
    "q1_no_threat": lambda: (case("q1", targets=(tgt(1.2, 2.0),)), case("q1", targets=(), radar_valid=False)),
    "q2_safety_settle": lambda: (
        case("q2", {"safety_stop": True, "state_time_s": 0.5}),
        case("q2", {"safety_stop": True, "state_time_s": 1.0}),
    ),
    "q2_clear_go_right": lambda: (case("q2", {"avoided_lateral_m": 0.0}), case("q2", {"avoided_lateral_m": -0.01})),
    "q2_clear_go_left": lambda: (case("q2", {"avoided_lateral_m": -0.01}), case("q2", {"avoided_lateral_m": 0.0})),
    "q2_d3_ge_d1_go_right": lambda: (case("q2", laser={"d1": 2.0, "d3": 2.0}), case("q2", laser={"d3": 1.9, "d1": 2.0})),
    "q2_d3_lt_d1_go_left": lambda: (case("q2", laser={"d3": 1.9, "d1": 2.0}), case("q2", laser={"d1": 1.9})),
    "q3_corner_clear": lambda: (
        case("q3", {"avoided_lateral_m": 0.36}, targets=(tgt(0.36),)),
        case("q3", {"avoided_lateral_m": 0.36, "touched": (True, False, False, False)}, targets=(tgt(0.36),), laser={"d1": 1.0}),
    ),
    "q3_s1_clear": lambda: (
        case("q3", {"touched": (True, False, False, False)}),
        case("q3", {"touched": (True, False, False, False)}, laser={"d1": 4.99}),
    ),
    "q4_corner_clear": lambda: (
        case("q4", {"avoided_lateral_m": -0.36}, targets=(tgt(-0.36),)),
        case("q4", {"avoided_lateral_m": 0.36}, targets=(tgt(0.36),)),
    ),
    "q4_s3_clear": lambda: (
        case("q4", {"touched": (False, False, True, False)}),
        case("q4", {"touched": (False, False, True, False)}, laser={"d3": 4.99}),
    ),
    "q5_t_tr_from_right": lambda: (case("q5", {"state_time_s": 0.06}), case("q5", {"state_time_s": 0.04})),
    "q5_t_tr_from_left": lambda: (
        case("q5", {"state_time_s": 0.06, "right": False}),
        case("q5", {"state_time_s": 0.04, "right": False}),
    ),
    # the avoided obstacle abeam of the centre (no longer ahead of the radar), S2 reads max again
    "q6_s2_passed": lambda: (
        case("q6", {"touched": (False, True, False, False), "avoided_forward_m": -0.1}, targets=(tgt(0.9, 0.9, tid=-1),)),
        case("q6", {"touched": (False, True, False, False), "avoided_forward_m": -0.1}, targets=(tgt(0.9, 0.9, tid=-1),),
             laser={"d2": 0.6}),
    ),
    # the avoided obstacle 1.6 m behind (d_s + l_DA = 1.5 m) by dead reckoning; 1.4 m behind: not yet
    "q6_passed_by_dead_reckoning": lambda: (
        case("q6", {"avoided_forward_m": -1.6, "avoided_far_m": -1.6}, targets=()),
        # the nearest return is behind but the obstacle's remembered extent is not yet
        case("q6", {"avoided_forward_m": -1.6, "avoided_far_m": -1.4}, targets=()),
    ),
    "q7_passed_by_dead_reckoning": lambda: (
        case("q7", {"avoided_forward_m": -1.6, "avoided_far_m": -1.6}, targets=()),
        # the nearest return is behind but the obstacle's remembered extent is not yet
        case("q7", {"avoided_forward_m": -1.6, "avoided_far_m": -1.4}, targets=()),
    ),
    # [memory] another remembered obstacle (track 2) on one side of the sidestep: go the other way
    "q2_right_blocked_go_left": lambda: (
        case("q2", remembered=(RememberedObstacle(2, 0.5, 1.0, -1.5, -1.2),)),
        case("q2", remembered=(RememberedObstacle(2, 0.5, 1.0, -1.5, -1.2), RememberedObstacle(3, 0.5, 1.0, 1.2, 1.5))),
    ),
    "q2_left_blocked_go_right": lambda: (
        case("q2", remembered=(RememberedObstacle(2, 1.0, 2.0, 0.8, 1.1),)),
        case("q2", remembered=(RememberedObstacle(2, 6.0, 7.0, 0.8, 1.1),)),  # far ahead: not in the way
    ),
    "q1_shield_holds_decide": lambda: (
        case("q1", {"state_time_s": 1.5}, shield_held=1.5),
        case("q1", {"state_time_s": 1.5}, shield_held=0.5),
    ),
    "q3_shield_holds_switch_side": lambda: (
        case("q3", {"state_time_s": 1.5}, shield_held=1.5),
        case("q3", {"state_time_s": 0.5}, shield_held=1.5),
    ),
    "q4_shield_holds_switch_side": lambda: (
        case("q4", {"state_time_s": 1.5}, shield_held=1.5),
        case("q4", {"state_time_s": 1.5}, shield_held=0.5),
    ),
    "q6_shield_holds_sidestep_more": lambda: (
        case("q6", {"state_time_s": 1.5}, shield_held=1.5),
        case("q6", {"state_time_s": 1.5}, shield_held=0.9),
    ),
    "q7_shield_holds_sidestep_more": lambda: (
        case("q7", {"state_time_s": 1.5}, shield_held=1.5),
        case("q7", {"state_time_s": 0.9}, shield_held=1.5),
    ),
    "q9_shield_holds_resume_mission": lambda: (
        case("q9", {"state_time_s": 1.5}, shield_held=1.5),
        case("q9", {"state_time_s": 1.5}, shield_held=0.0),
    ),
    "q10_shield_holds_resume_mission": lambda: (
        case("q10", {"state_time_s": 1.5}, shield_held=1.5),
        case("q10", {"state_time_s": 0.2}, shield_held=1.5),
    ),
    "q7_s4_passed": lambda: (
        case("q7", {"touched": (False, False, False, True), "avoided_forward_m": -0.1}, targets=(tgt(-0.9, 0.9, tid=-1),)),
        case("q7", {"touched": (False, False, False, True), "avoided_forward_m": -0.1}, targets=(tgt(-0.9, 0.9, tid=-1),),
             laser={"d4": 0.6}),
    ),
    "q8_t_tr_return_left": lambda: (case("q8", {"state_time_s": 0.06}), case("q8", {"state_time_s": 0.04})),
    "q8_t_tr_return_right": lambda: (
        case("q8", {"state_time_s": 0.06, "offset_s": 0.6}),
        case("q8", {"state_time_s": 0.04, "offset_s": 0.6}),
    ),
    "q9_timer_done": lambda: (case("q9", {"offset_s": -0.005}), case("q9", {"offset_s": -0.02})),
    "q9_on_line": lambda: (case("q9", cfg=CFG_POSITION, cross_track=-0.04), case("q9", cfg=CFG_POSITION, cross_track=-0.06)),
    "q10_timer_done": lambda: (case("q10", {"offset_s": 0.005}), case("q10", {"offset_s": 0.02})),
    "q10_on_line": lambda: (case("q10", cfg=CFG_POSITION, cross_track=0.04), case("q10", cfg=CFG_POSITION, cross_track=0.06)),
}
for _s in STATE_NAMES:
    SCENARIOS[f"{_s}_sensor_loss_hold"] = lambda s=_s: _sensor_loss(s)
for _s in MANOEUVRE_STATES:
    SCENARIOS[f"{_s}_new_threat_stop"] = lambda s=_s: _new_threat(s)


def _expected_command(kind: str, mem: Memory):
    v = mem.v_a_mps
    return {
        "mission": None,
        "hover": (0.0, 0.0),
        "forward": (v, 0.0),
        "right": (0.0, -v),
        "left": (0.0, v),
        "previous": (0.0, -v) if mem.right else (0.0, v),
    }[kind]


def _as_tuple(cmd):
    return None if cmd is None else (cmd.forward_mps, cmd.lateral_mps)


def test_every_row_has_a_scenario():
    missing = [r.name for r in TRANSITIONS if r.name not in SCENARIOS]
    assert not missing, f"rows without a test scenario: {missing}"
    assert not set(SCENARIOS) - {r.name for r in TRANSITIONS}, "scenarios for rows that no longer exist"


@pytest.mark.parametrize("row", TRANSITIONS, ids=lambda r: r.name)
def test_row_guard_true_goes_to_its_target(row):
    if row.name not in SCENARIOS:
        pytest.fail(f"no scenario for row {row.name}")
    (mem, p, cfg), _ = SCENARIOS[row.name]()
    assert mem.state == row.source
    new, dec = step(mem, p, cfg)
    assert dec.events and dec.events[0] == row.name, f"expected {row.name} to fire first, got {dec.events}"
    if row.target == row.source:
        assert dec.state == row.source
        assert _as_tuple(dec.command) == (0.0, 0.0) and new.hover
    else:
        assert visited_states(dec, row.source)[0] == row.target
        if not STATE_BY_NAME[row.target].transient:
            assert dec.state == row.target == new.state
            assert _as_tuple(dec.command) == (
                None if row.command_kind == "mission" else pytest.approx(_expected_command(row.command_kind, new))
            )


@pytest.mark.parametrize("row", TRANSITIONS, ids=lambda r: r.name)
def test_row_guard_false_does_not_fire(row):
    if row.name not in SCENARIOS:
        pytest.fail(f"no scenario for row {row.name}")
    _, (mem, p, cfg) = SCENARIOS[row.name]()
    new, dec = step(mem, p, cfg)
    assert row.name not in dec.events
    if not STATE_BY_NAME[row.source].transient:
        assert dec.state == row.source == new.state, f"expected to stay in {row.source}, got {dec.events}"
        assert dec.events == ()


def test_every_state_has_an_exit_and_rows_are_well_formed():
    names = [r.name for r in TRANSITIONS]
    assert len(names) == len(set(names))
    assert tuple(f"q{i}" for i in range(11)) == STATE_NAMES
    for s in STATE_NAMES:
        exits = [r for r in ROWS_BY_STATE[s] if r.target != s]
        assert exits, f"{s} has no exit"
    for r in TRANSITIONS:
        assert r.source in STATE_NAMES and r.target in STATE_NAMES
        assert r.command_kind in COMMAND_TEXT
        assert r.layer in ("paper", "safety", "recovery")
        assert r.guard.__doc__, f"guard of {r.name} needs a docstring (it is the printed condition)"
        if r.layer == "paper" and not STATE_BY_NAME[r.target].transient:
            assert r.command_kind == STATE_BY_NAME[r.target].command_kind, r.name
        if r.target == r.source:
            assert r.layer == "safety" and r.command_kind == "hover"
    # every state is reachable from q0 by paper rows
    reach, frontier = {"q0"}, ["q0"]
    while frontier:
        s = frontier.pop()
        for r in ROWS_BY_STATE[s]:
            if r.layer == "paper" and r.target not in reach:
                reach.add(r.target)
                frontier.append(r.target)
    assert reach == set(STATE_NAMES)


def test_paper_table_targets_match_spec():
    """docs/method.md §6.3: the paper rows form exactly the corrected Table 1."""
    edges = {(r.source, r.target) for r in TRANSITIONS if r.layer == "paper"}
    assert edges == {
        ("q0", "q1"), ("q1", "q2"), ("q1", "q0"), ("q2", "q3"), ("q2", "q4"), ("q3", "q5"), ("q4", "q5"),
        ("q5", "q6"), ("q5", "q7"), ("q6", "q8"), ("q7", "q8"), ("q8", "q9"), ("q8", "q10"), ("q9", "q0"), ("q10", "q0"),
    }  # fmt: skip


def test_q2_rows_are_exhaustive_for_any_front_lasers_and_side():
    for d1 in (1.0, 2.0, 5.0, math.nan):
        for d3 in (1.0, 2.0, 5.0, math.nan):
            for lat in (-0.5, 0.0, 0.5):
                mem, p, cfg = case("q2", {"avoided_lateral_m": lat}, laser={"d1": d1, "d3": d3})
                _, dec = step(mem, p, cfg)
                assert dec.state in ("q3", "q4"), (d1, d3, lat, dec)


def test_rendered_tables_list_every_row():
    md = render_markdown()
    mm = render_mermaid()
    for r in TRANSITIONS:
        assert f"`{r.name}`" in md and r.condition in md
        assert f"{r.source} --> {r.target}: {r.name}" in mm
    assert mm.startswith("stateDiagram-v2")


@pytest.mark.parametrize("state", STATE_NAMES)
def test_any_state_gives_a_decision_for_odd_perceptions(state):
    odd = [
        perception(T1),
        perception(T1, (tgt(0.0, 0.3),), lasers(T1, d1=0.1, d2=0.1, d3=0.1, d4=0.1)),
        perception(T1, (), lasers(T1, valid=False), radar_valid=False),
        perception(
            math.nan,
            (tgt(0.0, 1.0, tid=-1),),
            lasers(T1, d1=math.nan, d3=-1.0),
            level=math.nan,
            v_d=math.nan,
            cross_track=math.nan,
        ),
        perception(T1 + 100.0, (), lasers(T1 + 100.0, valid=False), radar_valid=False),
    ]
    for p in odd:
        mem = avoiding_memory(state, last_t_s=T0, last_data_t_s=T0, **NEUTRAL[state][0])
        new, dec = step(mem, p, CFG)
        assert dec.state in STATE_NAMES and new.state == dec.state
        assert (dec.command is None) == (dec.state == "q0" and not new.hover)


@pytest.mark.parametrize("state,laser", [("q6", {"d2": 0.8}), ("q7", {"d4": 0.8}), ("q6", {"d4": 0.8})])
def test_dead_reckoned_pass_never_ends_while_a_side_laser_sees_something(state, laser):
    # the whole remembered extent is behind, but a side laser still returns (a long or rotated box)
    mem, p, cfg = case(state, {"avoided_forward_m": -1.6, "avoided_far_m": -1.6}, targets=(), laser=laser)
    _, dec = step(mem, p, cfg)
    assert f"{state}_passed_by_dead_reckoning" not in dec.events
    mem, p, cfg = case(state, {"avoided_forward_m": -1.6, "avoided_far_m": -1.6}, targets=())
    _, dec = step(mem, p, cfg)
    assert dec.events == (f"{state}_passed_by_dead_reckoning",)


@pytest.mark.parametrize("state,right,lateral,fires", [
    # sidestepping right (q3): the avoided obstacle must end up at least d_s on the left
    ("q3", True, (0.1, 0.6), False),  # its right edge 0.1 m left of the centre line: not yet
    ("q3", True, (0.6, 1.4), True),  # 0.6 m + t_TR v_A + d_DR ≥ d_s − tolerance
    ("q4", False, (-0.6, -0.1), False),
    ("q4", False, (-1.4, -0.6), True),
])
def test_sidestep_waits_for_the_remembered_extent(state, right, lateral, fires):
    ext = (RememberedObstacle(1, 0.5, 2.5, lateral[0], lateral[1]),)
    # the radar's nearest return alone already says the corner is clear (|d_b| ≥ l_DA sin α)
    db = 0.5 if right else -0.5
    mem, p, cfg = case(state, {"avoided_lateral_m": db, "right": right}, targets=(tgt(db),), remembered=ext)
    _, dec = step(mem, p, cfg)
    assert (f"{state}_corner_clear" in dec.events) is fires


@pytest.mark.parametrize(
    "state, cross, safety, fires",
    [
        ("q9", 0.6, True, True),  # 0.6 m past the line to the left (> 0.5 d_s): the return ends
        ("q9", 0.4, True, False),  # within 0.5 d_s: the timer decides
        ("q9", 0.6, False, False),  # strict paper (no safety layer): only the timer
        ("q10", -0.6, True, True),
        ("q10", -0.4, True, False),
        ("q10", 0.6, True, False),  # still left of the line: going right is the way back
    ],
)
def test_a_timer_return_ends_once_well_past_the_line(state, cross, safety, fires):
    """[safety] The lateral timer counts the commanded sidestep; when the shield held or slowed it
    the count runs long, and a return that has passed the line by half d_s (1 m here) ends."""
    cfg = dataclasses.replace(CFG, safety_layer=safety)
    offset = -2.0 if state == "q9" else 2.0  # the timer is far from done
    mem, p, _ = case(state, {"offset_s": offset}, cfg=cfg, cross_track=cross)
    _, dec = step(mem, p, cfg)
    assert (f"{state}_timer_done" in dec.events) is fires


@pytest.mark.parametrize("state,touched", [("q6", (False, True, False, False)), ("q7", (False, False, False, True))])
@pytest.mark.parametrize("ahead,fires", [(0.3, False), (0.0, True), (-0.4, True)])
def test_a_side_laser_pass_ends_only_once_the_avoided_obstacle_is_not_ahead(state, touched, ahead, fires):
    # the side laser was touched (by the avoided obstacle, or by a neighbour in a cluster) and reads
    # max again: the pass ends only when the avoided obstacle is no longer ahead (pass_ahead_m = 0;
    # 0.3 m ahead it is still abeam of the arms, and a return from there cut past it)
    right = state == "q6"
    mem, p, cfg = case(state, {"touched": touched, "right": right, "offset_s": -0.6 if right else 0.6,
                               "avoided_forward_m": ahead, "avoided_far_m": ahead}, targets=())
    assert cfg.pass_ahead_m == 0.0
    _, dec = step(mem, p, cfg)
    assert (f"{state}_s{2 if right else 4}_passed" in dec.events) == fires
