"""Behaviour of the avoidance machine beyond single rows: direction rules, corner cases, timers,
frozen v_A, touched flags, the safety layer, position recovery, disabled machine, NaN inputs."""

from __future__ import annotations

import dataclasses
import math

import pytest
from test_avoidance_support import AY, avoiding_memory, lasers, perception

from sprayavoid.avoidance.config import AvoidanceConfig, default_config
from sprayavoid.avoidance.machine import initial_memory, step, visited_states
from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.avoidance.velocity import PAPER_REFERENCE
from sprayavoid.messages import LaserFrame, Perception, RadarFrame, RadarTarget
from sprayavoid.vehicle.params import default_vehicle

CFG = default_config()
VEHICLE = default_vehicle()


def cfg_with(**opts) -> AvoidanceConfig:
    return AvoidanceConfig.from_vehicle(VEHICLE, AvoidanceOptions(**opts), PAPER_REFERENCE)


def tg_at(lateral: float, forward: float, tid: int = 1, min_abs: float | None = None) -> RadarTarget:
    rng = math.hypot(lateral, forward)
    return RadarTarget(rng, math.atan2(lateral, forward), lateral, forward, abs(lateral) if min_abs is None else min_abs, tid)


def cmd(dec):
    return None if dec.command is None else (dec.command.forward_mps, dec.command.lateral_mps)


def decide_from_q1(lateral: float, d1: float = 5.0, d3: float = 5.0):
    """One step from q1 with the avoided obstacle 2.0 m ahead at d_b = ``lateral``."""
    mem = avoiding_memory("q1", last_t_s=0.0)
    p = perception(0.02, (tg_at(lateral, 2.0),), lasers(0.02, d1=d1, d3=d3))
    return step(mem, p, CFG)


# --- q1 → q2 → q3/q4 in one step; the paper's direction rules ----------------------------------


def test_q2_is_instantaneous_and_both_transitions_are_recorded():
    mem, dec = decide_from_q1(0.0)
    assert dec.events == ("q1_threat_within_s1", "q2_clear_go_right")
    assert dec.transition == "q2_clear_go_right"
    assert visited_states(dec, "q1") == ["q2", "q3"]
    assert dec.state == mem.state == "q3"
    assert cmd(dec) == (0.0, -0.92)


@pytest.mark.parametrize(
    ("lateral", "d1", "d3", "expected"),
    [
        (0.3, 5.0, 5.0, "q3"),  # obstacle on the left → avoid right
        (-0.3, 5.0, 5.0, "q4"),  # obstacle on the right → avoid left
        (0.0, 5.0, 5.0, "q3"),  # centred pole, both front lasers max → right
        (0.0, 1.8, 5.0, "q3"),  # left front laser sees it (d3 ≥ d1) → right
        (0.0, 5.0, 1.8, "q4"),  # right front laser sees it (d3 < d1) → left
        (-0.3, 1.7, 1.9, "q3"),  # both see it: left one closer → right, whatever d_b says
        (0.3, 1.9, 1.7, "q4"),  # both see it: right one closer → left
    ],
)
def test_direction_rules(lateral, d1, d3, expected):
    _, dec = decide_from_q1(lateral, d1, d3)
    assert dec.state == expected


def test_decision_uses_the_nearest_threat_not_a_target_outside_the_corridor():
    mem = avoiding_memory("q1", last_t_s=0.0)
    far_left_outside = tg_at(1.5, 1.0, tid=2)  # nearer, but outside the corridor |y| < d_s
    threat = tg_at(-0.2, 2.0, tid=1)
    _, dec = step(mem, perception(0.02, (far_left_outside, threat)), CFG)
    assert dec.state == "q4"


# --- the d_b corner-case exits of q3 and q4 ------------------------------------------------------


def _in(state: str, lateral: float, targets, **kw):
    mem = avoiding_memory(state, last_t_s=0.0, avoided_lateral_m=lateral, right=state == "q3", **kw)
    return step(mem, perception(0.02, targets), CFG)


def test_q3_corner_exit_needs_db_at_least_arm_tip_lateral():
    thr = CFG.arm_tip_lateral_m
    assert thr == pytest.approx(AY)
    assert _in("q3", thr, (tg_at(thr + 1e-9, 2.0),))[1].state == "q5"
    assert _in("q3", thr, (tg_at(thr - 1e-3, 2.0),))[1].state == "q3"


def test_q4_corner_exit_is_the_mirror_test():
    thr = CFG.arm_tip_lateral_m
    assert _in("q4", -thr, (tg_at(-thr - 1e-9, 2.0),))[1].state == "q5"
    assert _in("q4", -thr, (tg_at(-thr + 1e-3, 2.0),))[1].state == "q4"
    # the paper's literal q4 test (d_b ≥ l sin α) would leave q4 for an obstacle on the LEFT: we do not
    assert _in("q4", 0.5, (tg_at(0.5, 2.0),))[1].state == "q4"


@pytest.mark.parametrize(("state", "lateral", "sign"), [("q3", 0.5, -1.0), ("q4", -0.5, 1.0)])
def test_steady_sidestep_rule_waits_for_v_a(state, lateral, sign):
    """Beyond the paper: q3/q4 end only once the lateral speed reaches 90 % of v_A."""
    v_a = 0.92
    mem = avoiding_memory(state, last_t_s=0.0, avoided_lateral_m=lateral, right=state == "q3")
    slow = perception(0.1, (tg_at(lateral, 2.0),), lateral_speed=sign * 0.5 * v_a)
    fast = perception(0.1, (tg_at(lateral, 2.0),), lateral_speed=sign * 0.95 * v_a)
    assert step(mem, slow, CFG)[1].state == state
    assert step(mem, fast, CFG)[1].state == "q5"
    strict = cfg_with(steady_sidestep=False)
    assert step(mem, slow, strict)[1].state == "q5"


def test_steady_sidestep_rule_also_gates_the_laser_exit():
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.1, touched=(True, False, False, False))
    slow = perception(0.1, (tg_at(0.1, 2.0),), lateral_speed=-0.3)
    fast = perception(0.1, (tg_at(0.1, 2.0),), lateral_speed=-0.9)
    assert step(mem, slow, CFG)[1].state == "q3"
    assert step(mem, fast, CFG)[1].state == "q5"


def test_corner_exit_when_the_radar_no_longer_sees_the_obstacle():
    # valid scan without the avoided obstacle → d_b condition met
    assert _in("q3", 0.1, ())[1].state == "q5"
    assert _in("q4", -0.1, ())[1].state == "q5"
    # another obstacle in the scan does not stand in for the avoided one
    assert _in("q3", 0.1, (tg_at(-3.0, 4.0, tid=7),))[1].state == "q5"
    # an invalid scan is no data: keep the latest d_b and stay
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.1)
    assert step(mem, perception(0.02, (), radar_valid=False), CFG)[1].state == "q3"


def test_touched_front_laser_takes_over_from_db():
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.1)
    mem, dec = step(mem, perception(0.02, (tg_at(0.36, 2.0),), lasers(0.02, d1=1.9)), CFG)
    assert dec.state == "q3" and mem.touched[0]  # d_b ≥ l sin α, but S1 is touched and not clear
    mem, dec = step(mem, perception(0.04, (tg_at(0.5, 2.0),), lasers(0.04, d1=1.9)), CFG)
    assert dec.state == "q3"
    mem, dec = step(mem, perception(0.06, (tg_at(0.55, 2.0),), lasers(0.06)), CFG)
    assert dec.state == "q5" and dec.transition == "q3_s1_clear"


# --- timers ---------------------------------------------------------------------------------------


def _scripted_avoidance(dt: float, n_q3: int, cfg: AvoidanceConfig = CFG):
    """Drive q0 → ... → q0 with scripted sensor readings; return the per-tick states."""
    mem = initial_memory()
    states = []
    t = 0.0

    def go(targets=(), **laser):
        nonlocal mem, t
        mem, dec = step(mem, perception(t, targets, lasers(t, **laser)), cfg)
        states.append(dec.state)
        t += dt
        return dec

    go()
    go((tg_at(0.0, 2.5),))  # q0 → q1
    go((tg_at(0.0, 2.0),))  # q1 → q2 → q3
    assert states[-1] == "q3"
    for k in range(n_q3 - 1):
        go((tg_at(0.05 * k, 2.0),), d1=2.0)  # S1 touched, still sees the obstacle
    go((tg_at(0.5, 2.0),))  # S1 clear → q5
    while states[-1] == "q5":
        go((tg_at(0.6, 2.0),))
    go((tg_at(0.9, -0.05),), d2=0.6)  # S2 touches, the obstacle abeam (no longer ahead of the radar)
    go((), d2=0.6)
    go(())  # S2 clear → q8
    while states[-1] in ("q8", "q9"):
        go(())
    assert states[-1] == "q0"
    return states, mem


@pytest.mark.parametrize(("dt", "n_q3"), [(0.02, 25), (0.1, 6), (0.013, 40)])
def test_return_timer_equals_outbound_lateral_time(dt, n_q3):
    states, mem = _scripted_avoidance(dt, n_q3)
    # the time spent flying laterally: ticks whose decision was q3 or q5 (command held for dt)
    outbound = sum(dt for s in states if s in ("q3", "q5"))
    back = sum(dt for s in states if s == "q9")
    assert back == pytest.approx(outbound, abs=dt + 1e-9)
    assert states.count("q5") * dt >= CFG.trigger_time_s(0.92) - 1e-9
    assert mem == dataclasses.replace(initial_memory(), last_t_s=mem.last_t_s, last_data_t_s=mem.last_data_t_s)


def test_q5_time_counts_toward_the_return_and_timer_counts_down_in_q9():
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.1, touched=(True, False, False, False))
    mem, _ = step(mem, perception(0.5, (tg_at(0.6, 2.0),)), CFG)  # 0.5 s in q3, S1 clear → q5
    assert mem.state == "q5" and mem.lateral_timer_s == pytest.approx(0.5)
    mem, _ = step(mem, perception(0.6, (tg_at(0.7, 2.0),)), CFG)  # 0.1 s in q5 → q6
    assert mem.state == "q6" and mem.lateral_timer_s == pytest.approx(0.6)
    mem = dataclasses.replace(mem, state="q9", state_time_s=0.0)
    mem, dec = step(mem, perception(0.9, ()), CFG)
    assert dec.state == "q9" and mem.lateral_timer_s == pytest.approx(0.3)
    mem, dec = step(mem, perception(1.2, ()), CFG)
    assert dec.state == "q0" and dec.transition == "q9_timer_done"


# --- frozen v_A, touched flags -------------------------------------------------------------------


def test_v_a_frozen_at_q1_entry_and_refrozen_next_avoidance():
    mem = initial_memory()
    mem, dec = step(mem, perception(0.0, (tg_at(0.0, 2.5),), level=0.1), CFG)
    assert dec.state == "q1" and cmd(dec) == (pytest.approx(0.92), 0.0)
    mem, dec = step(mem, perception(0.1, (tg_at(0.0, 2.0),), level=1.0), CFG)
    assert dec.state == "q3" and cmd(dec) == (0.0, pytest.approx(-0.92))
    # back to q0, new avoidance at a full tank
    mem = dataclasses.replace(mem, state="q1")
    mem, dec = step(mem, perception(0.2, (), level=1.0), CFG)
    assert dec.state == "q0" and dec.command is None
    mem, dec = step(mem, perception(0.3, (tg_at(0.0, 2.5),), level=1.0), CFG)
    assert cmd(dec) == (pytest.approx(1.17), 0.0)


def test_touched_flags_accumulate_during_the_avoidance_and_reset_in_q0():
    paper = cfg_with(safety_layer=False)  # the paper's rule: one reading below max touches
    mem = initial_memory()
    mem, _ = step(mem, perception(0.0, (), lasers(0.0, d2=1.0)), paper)
    assert mem.touched == (False,) * 4  # q0: nothing is tracked
    mem, _ = step(mem, perception(0.1, (tg_at(0.0, 2.5),), lasers(0.1, d4=1.0)), paper)
    assert mem.state == "q1" and mem.touched == (False, False, False, True)
    mem, _ = step(mem, perception(0.2, (tg_at(0.0, 2.4),), lasers(0.2, d1=2.0)), paper)
    assert mem.touched == (True, False, False, True)
    mem, dec = step(mem, perception(0.3, ()), paper)  # no threat any more → q0
    assert dec.state == "q0" and mem.touched == (False,) * 4


def test_safety_layer_needs_two_readings_for_a_laser_return():
    mem = initial_memory()
    mem, _ = step(mem, perception(0.1, (tg_at(0.0, 2.5),), lasers(0.1, d4=1.0)), CFG)
    assert mem.state == "q1" and mem.touched == (False,) * 4  # one echo: not touched
    mem, _ = step(mem, perception(0.2, (tg_at(0.0, 2.45),), lasers(0.2, d1=2.0)), CFG)
    assert mem.touched == (False,) * 4  # S4 gone, S1 new: still nothing confirmed
    mem, _ = step(mem, perception(0.3, (tg_at(0.0, 2.4),), lasers(0.3, d1=1.9)), CFG)
    assert mem.touched == (True, False, False, False)  # S1 on two readings


def test_a_single_front_laser_echo_does_not_decide_the_side():
    # obstacle on the right (d_b < 0) → left; a one-reading echo on S1 would say "d3 ≥ d1 → right"
    mem = avoiding_memory("q1", last_t_s=0.0, raw_hits=(False,) * 4)
    p = perception(0.1, (tg_at(-0.3, 2.0),), lasers(0.1, d1=4.6), speed=0.9)
    assert step(mem, p, CFG)[1].state == "q4"
    assert step(mem, p, cfg_with(safety_layer=False))[1].state == "q3"


def test_touched_flags_ignore_nan_and_negative_readings():
    mem = avoiding_memory("q6", last_t_s=0.0)
    mem, dec = step(mem, perception(0.02, (), lasers(0.02, d1=math.nan, d2=-1.0, d3=math.inf, d4=math.nan)), CFG)
    assert mem.touched == (False,) * 4 and dec.state == "q6"


# --- safety layer ----------------------------------------------------------------------------------


def test_new_close_threat_stops_and_redecides_after_settling():
    mem = avoiding_memory("q6", last_t_s=0.0, offset_s=-0.6)
    new = tg_at(-0.3, 1.5, tid=2)  # a second obstacle, right of centre, 1.5 m < d_S1
    mem, dec = step(mem, perception(0.02, (tg_at(0.9, 0.6), new)), CFG)
    assert dec.state == "q2" and cmd(dec) == (0.0, 0.0) and dec.transition == "q6_new_threat_stop"
    assert mem.safety_stop and mem.avoided_id == 2 and mem.known_ids == {1, 2}
    for k in range(1, 10):  # hover for safety_settle_s = 1 s
        mem, dec = step(mem, perception(0.02 + 0.1 * k, (new,), speed=0.0), CFG)
        assert dec.state == "q2" and cmd(dec) == (0.0, 0.0) and dec.transition == "q2_safety_settle"
    mem, dec = step(mem, perception(1.021, (new,), speed=0.0), CFG)
    assert dec.state == "q4" and cmd(dec) == (0.0, pytest.approx(0.92))  # new obstacle on the right → left
    assert not mem.safety_stop
    # the offset (lateral timer) did not run during the hover
    assert mem.offset_s == pytest.approx(-0.6)


def test_known_obstacle_is_not_a_new_threat():
    mem = avoiding_memory("q5", last_t_s=0.0, offset_s=-0.5)
    _, dec = step(mem, perception(0.01, (tg_at(0.6, 1.0, tid=1),)), CFG)
    assert dec.state == "q5"


def test_new_threat_by_gating_without_track_ids():
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_id=-1, known_ids=frozenset(), avoided_lateral_m=0.1, avoided_forward_m=2.0)
    same = tg_at(0.1 + 0.92 * 0.02, 2.0, tid=-1)  # the avoided obstacle, moved as predicted
    other = tg_at(-0.5, 1.2, tid=-1)
    mem1, dec = step(mem, perception(0.02, (same,)), CFG)
    assert dec.state == "q3" and mem1.avoided_lateral_m == pytest.approx(same.lateral_m)
    _, dec = step(mem, perception(0.02, (same, other)), CFG)
    assert dec.state == "q2" and dec.transition == "q3_new_threat_stop"


def test_sensor_loss_stops_after_timeout_and_resumes_when_data_returns():
    mem = avoiding_memory("q5", last_t_s=0.0, last_data_t_s=0.0, offset_s=-0.5, state_time_s=0.0)
    dead = Perception(0.0, RadarFrame(0.0, (), False), LaserFrame(0.0, 5, 5, 5, 5, 5.0, False), 0.0, 0.1, 3.5)
    states = []
    for k in range(1, 11):
        t = 0.1 * k
        mem, dec = step(mem, dataclasses.replace(dead, t_s=t), CFG)
        states.append((dec.state, cmd(dec)))
    # q5 ran for t_TR ≈ 61 ms, then q6; the loss (> 0.5 s) stops the vehicle from t = 0.6 s on
    assert states[0][0] == "q6"
    assert all(c == (0.92, 0.0) for s, c in states[:5])
    assert all(s == "q6" and c == (0.0, 0.0) for s, c in states[5:])
    offset_at_stop = mem.offset_s
    mem, dec = step(mem, perception(1.1, (tg_at(0.9, 0.5),), lasers(1.1, d2=0.5)), CFG)
    assert dec.state == "q6" and cmd(dec) == (0.92, 0.0) and not mem.hover and mem.offset_s == offset_at_stop


def test_sensor_loss_within_timeout_does_not_stop():
    mem = avoiding_memory("q6", last_t_s=0.0, last_data_t_s=0.0)
    dead = Perception(0.5, RadarFrame(0.5, (), False), LaserFrame(0.5, 5, 5, 5, 5, 5.0, False), 0.9, 0.1, 3.5)
    _, dec = step(mem, dead, CFG)
    assert cmd(dec) == (0.92, 0.0)


def test_stale_frames_count_as_sensor_loss():
    mem = avoiding_memory("q0", last_t_s=0.0, last_data_t_s=0.0)
    stale = Perception(1.0, RadarFrame(0.0, ()), LaserFrame(0.0, 5, 5, 5, 5, 5.0), 3.5, 0.1, 3.5)
    _, dec = step(mem, stale, CFG)
    assert dec.state == "q0" and cmd(dec) == (0.0, 0.0) and dec.transition == "q0_sensor_loss_hold"


def test_radar_dropout_in_q1_is_not_no_threat():
    mem = avoiding_memory("q1", last_t_s=0.0)
    _, dec = step(mem, perception(0.02, (), radar_valid=False), CFG)
    assert dec.state == "q1"


def test_safety_layer_off_follows_the_paper():
    cfg = cfg_with(safety_layer=False)
    mem = avoiding_memory("q6", last_t_s=0.0)
    _, dec = step(mem, perception(0.02, (tg_at(-0.3, 1.5, tid=2),)), cfg)
    assert dec.state == "q6" and cmd(dec) == (0.92, 0.0)
    mem = avoiding_memory("q6", last_t_s=0.0, last_data_t_s=0.0)
    dead = Perception(5.0, RadarFrame(5.0, (), False), LaserFrame(5.0, 5, 5, 5, 5, 5.0, False), 0.9, 0.1, 3.5)
    _, dec = step(mem, dead, cfg)
    assert dec.state == "q6" and cmd(dec) == (0.92, 0.0)


# --- recovery modes -------------------------------------------------------------------------------


def test_position_recovery_returns_by_cross_track_not_timer():
    cfg = cfg_with(recovery="position", recovery_tolerance_m=0.05)
    mem = avoiding_memory("q9", last_t_s=0.0, offset_s=0.3)  # timer would already be done
    mem, dec = step(mem, perception(0.1, cross_track=-0.4), cfg)
    assert dec.state == "q9" and cmd(dec) == (0.0, 0.92)
    mem, dec = step(mem, perception(0.2, cross_track=-0.04), cfg)
    assert dec.state == "q0" and dec.transition == "q9_on_line"
    mem = avoiding_memory("q10", last_t_s=0.0, offset_s=-0.3, right=False)
    _, dec = step(mem, perception(0.1, cross_track=0.3), cfg)
    assert dec.state == "q10"
    _, dec = step(mem, perception(0.1, cross_track=-0.5), cfg)  # overshoot ends the return too
    assert dec.state == "q0"
    # without cross-track data the timer is the fallback
    _, dec = step(avoiding_memory("q9", last_t_s=0.0, offset_s=-0.005), perception(0.01, cross_track=math.nan), cfg)
    assert dec.state == "q0" and dec.transition == "q9_timer_done"


def test_timer_recovery_ignores_cross_track():
    mem = avoiding_memory("q9", last_t_s=0.0, offset_s=-0.5)
    _, dec = step(mem, perception(0.1, cross_track=0.0), CFG)
    assert dec.state == "q9"


def test_position_recovery_chooses_the_return_side_by_cross_track():
    cfg = cfg_with(recovery="position")
    mem = avoiding_memory("q8", last_t_s=0.0, offset_s=0.4, state_time_s=1.0)  # timer says line is right
    _, dec = step(mem, perception(0.01, cross_track=-0.9), cfg)  # but the vehicle is right of the line
    assert dec.state == "q9"


# --- disabled machine, NaN and odd inputs -----------------------------------------------------------


def test_disabled_machine_is_always_q0():
    cfg = cfg_with(enabled=False)
    mem = initial_memory()
    for k in range(5):
        mem, dec = step(mem, perception(0.1 * k, (tg_at(0.0, 0.5),), lasers(0.1 * k, d1=0.3, d3=0.3)), cfg)
        assert dec.state == "q0" and dec.command is None and dec.events == ()


def test_nan_level_gives_the_most_conservative_v_a():
    mem, dec = step(initial_memory(), perception(0.0, (tg_at(0.0, 2.5),), level=math.nan), CFG)
    assert dec.state == "q1" and cmd(dec) == (0.75, 0.0)
    # and the trigger distance uses the full-tank (longest) d_SD
    far = CFG.slowdown_distance_m(1.0, 3.5) + CFG.first_safe_distance_m - 0.01
    assert far > 2.9
    _, dec = step(initial_memory(), perception(0.0, (tg_at(0.0, far),), level=math.nan), CFG)
    assert dec.state == "q1"


def test_nan_targets_and_times_are_no_data():
    bad = RadarTarget(math.nan, 0.0, 0.0, math.nan, 0.0, 3)
    _, dec = step(initial_memory(), perception(0.0, (bad,)), CFG)
    assert dec.state == "q0" and dec.command is None
    mem = avoiding_memory("q5", last_t_s=0.0, offset_s=-0.5)
    mem2, dec = step(mem, perception(math.nan, (tg_at(0.6, 2.0),)), CFG)
    assert dec.state == "q5" and mem2.offset_s == mem.offset_s and mem2.last_t_s == 0.0


def test_time_going_backwards_does_not_run_timers_backwards():
    mem = avoiding_memory("q3", last_t_s=5.0, last_data_t_s=5.0, avoided_lateral_m=0.1, offset_s=-0.2)
    mem2, _ = step(mem, perception(4.0, (tg_at(0.1, 2.0),)), CFG)
    assert mem2.offset_s == -0.2 and mem2.last_t_s == 4.0


def test_target_behind_or_outside_the_corridor_does_not_trigger():
    behind = RadarTarget(1.0, math.pi, 0.0, -1.0, 0.0, 1)
    outside = tg_at(1.0, 1.5)  # min |lateral| = d_s is not < d_s
    for tg in (behind, outside):
        _, dec = step(initial_memory(), perception(0.0, (tg,)), CFG)
        assert dec.state == "q0"


def test_tilted_box_corner_in_corridor_is_a_threat():
    # nearest return outside the corridor (d_b = 1.3 m) but a corner reaches |y| = 0.4 m
    box = tg_at(1.3, 2.0, min_abs=0.4)
    _, dec = step(initial_memory(), perception(0.0, (box,)), CFG)
    assert dec.state == "q1"


def test_inconsistent_memory_never_commands_zero_or_nan_v_a():
    mem = avoiding_memory("q3", v_a_mps=math.nan)
    _, dec = step(mem, perception(0.02, (tg_at(0.0, 2.0),)), CFG)
    assert dec.command is not None and dec.command.lateral_mps == -CFG.v_a_min_mps


# --- beyond-the-paper gates (each switchable back to the strict paper) ---------------------------


def test_reaction_allowance_extends_the_trigger_distance():
    paper = cfg_with(reaction_time_s=0.0)
    # d_SD + d_S1 = 2.83 m at 10 %, 3.5 m/s; the allowance adds 0.7 s × 3.5 m/s
    assert paper.trigger_distance_m(0.1, 3.5) == pytest.approx(2.83, abs=0.01)
    assert CFG.trigger_distance_m(0.1, 3.5) == pytest.approx(2.83 + 2.45, abs=0.01)
    assert CFG.trigger_distance_m(0.1, 3.5, actual_speed_mps=5.0) == pytest.approx(2.83 + 3.5, abs=0.01)
    far = perception(0.1, (tg_at(0.0, 4.0),), v_d=3.5, speed=3.5)
    assert step(initial_memory(), far, CFG)[1].state == "q1"
    assert step(initial_memory(), far, paper)[1].state == "q0"


def test_braking_gate_holds_q1_until_down_to_v_a():
    mem = avoiding_memory("q1", last_t_s=0.0)
    close = (tg_at(0.0, 2.0),)
    fast = perception(0.1, close, speed=2.5)
    slow = perception(0.1, close, speed=0.95)
    assert step(mem, fast, CFG)[1].state == "q1"
    assert step(mem, slow, CFG)[1].state in ("q3", "q4")
    assert step(mem, fast, cfg_with(braking_gate=False))[1].state in ("q3", "q4")


def test_edge_trigger_catches_a_threat_leaving_the_fov():
    mem = avoiding_memory("q1", last_t_s=0.0)
    # lateral 0.95 m (inside d_s = 1 m) at azimuth 24° — d0 = 2.34 m > d_S1, about to leave the FoV
    lat, fwd = 0.95, 0.95 / math.tan(math.radians(24.0))
    edge = perception(0.1, (tg_at(lat, fwd),), speed=0.9)
    assert step(mem, edge, CFG)[1].state in ("q3", "q4")
    assert step(mem, edge, cfg_with(edge_trigger=False))[1].state == "q1"


def test_side_lasers_restart_at_the_decision():
    # S2 saw something during the slowdown: it must not count as having touched the avoided obstacle
    mem = avoiding_memory("q1", last_t_s=0.0, touched=(False, True, False, True))
    new, dec = step(mem, perception(0.1, (tg_at(0.0, 2.0),), speed=0.9), CFG)
    assert dec.state == "q3"
    assert new.touched[1] is False and new.touched[3] is False


def test_sidestep_ends_early_when_the_stop_already_keeps_d_s():
    # the obstacle is 0.95 m aside: stopping now (0.3 v_A) still ends ≥ d_s = 1 m beside it
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.95, right=True)
    assert step(mem, perception(0.1, (tg_at(0.95, 2.0),), lateral_speed=-0.3 * 0.92), CFG)[1].state == "q5"
    # 0.5 m aside it must run up to v_A first
    mem = avoiding_memory("q3", last_t_s=0.0, avoided_lateral_m=0.5, right=True)
    assert step(mem, perception(0.1, (tg_at(0.5, 2.0),), lateral_speed=-0.3 * 0.92), CFG)[1].state == "q3"


def test_edge_trigger_does_not_wait_for_the_braking_gate():
    # a threat at the FoV edge is beside the vehicle: sidestep now, even if still fast
    mem = avoiding_memory("q1", last_t_s=0.0)
    lat, fwd = 0.95, 0.95 / math.tan(math.radians(24.0))
    assert step(mem, perception(0.1, (tg_at(lat, fwd),), speed=2.5), CFG)[1].state in ("q3", "q4")
    # straight ahead within d_S1 but still fast: keep braking
    assert step(mem, perception(0.1, (tg_at(0.0, 2.0),), speed=2.5), CFG)[1].state == "q1"


@pytest.mark.parametrize(("state", "touched"), [("q6", (False, True, False, False)), ("q7", (False, False, False, True))])
def test_a_side_laser_echo_does_not_end_the_pass_while_the_obstacle_is_ahead(state, touched):
    # the side laser was touched (e.g. a false echo) and reads max again, but the radar still has the
    # avoided obstacle 1.5 m ahead: the safety layer keeps passing; the strict paper machine ends the pass
    right = state == "q6"
    mem = avoiding_memory(state, last_t_s=0.0, touched=touched, right=right, avoided_forward_m=1.5,
                          avoided_lateral_m=0.9 if right else -0.9)
    target = (tg_at(0.9 if right else -0.9, 1.5),)
    assert step(mem, perception(0.1, target), CFG)[1].state == state
    assert step(mem, perception(0.1, target), cfg_with(safety_layer=False))[1].state == "q8"
    beside = replace_mem(mem, avoided_forward_m=0.0)
    assert step(beside, perception(0.1, (tg_at(0.9 if right else -0.9, 0.0),)), CFG)[1].state == "q8"


def replace_mem(mem, **kw):
    return dataclasses.replace(mem, **kw)
