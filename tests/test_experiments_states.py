"""The state sequence and timeline rebuilt from a run's transitions (q2 only in events)."""

from __future__ import annotations

import pytest

from sprayavoid.experiments.states import avoidance_timeline, event_source, first_entry_times, state_sequence

# the transitions the loop records for a centred pole avoided to the right (Segment 1 at 10 %)
CENTRED = [
    {"t": 10.2, "from": "q0", "to": "q1", "name": "q0_threat_in_range", "events": ["q0_threat_in_range"]},
    {"t": 10.4, "from": "q1", "to": "q3", "name": "q2_clear_go_right", "events": ["q1_threat_within_s1", "q2_clear_go_right"]},
    {"t": 11.1, "from": "q3", "to": "q5", "name": "q3_s1_clear", "events": ["q3_s1_clear"]},
    {"t": 11.2, "from": "q5", "to": "q6", "name": "q5_t_tr_from_right", "events": ["q5_t_tr_from_right"]},
    {"t": 12.9, "from": "q6", "to": "q8", "name": "q6_s2_passed", "events": ["q6_s2_passed"]},
    {"t": 13.0, "from": "q8", "to": "q9", "name": "q8_t_tr_return_left", "events": ["q8_t_tr_return_left"]},
    {"t": 13.8, "from": "q9", "to": "q0", "name": "q9_timer_done", "events": ["q9_timer_done"]},
]

LEFT = [
    {"t": 1.0, "from": "q0", "to": "q1", "events": ["q0_threat_in_range"]},
    {"t": 2.0, "from": "q1", "to": "q4", "events": ["q1_threat_within_s1", "q2_d3_lt_d1_go_left"]},
    {"t": 3.0, "from": "q4", "to": "q5", "events": ["q4_s3_clear"]},
    {"t": 3.1, "from": "q5", "to": "q7", "events": ["q5_t_tr_from_left"]},
    {"t": 4.0, "from": "q7", "to": "q8", "events": ["q7_s4_passed"]},
    {"t": 4.1, "from": "q8", "to": "q10", "events": ["q8_t_tr_return_right"]},
    {"t": 5.0, "from": "q10", "to": "q0", "events": ["q10_timer_done"]},
]


def test_centred_pole_sequence_includes_the_instantaneous_q2():
    assert state_sequence(CENTRED) == ["q0", "q1", "q2", "q3", "q5", "q6", "q8", "q9", "q0"]


def test_left_avoidance_sequence_and_two_digit_states():
    assert state_sequence(LEFT) == ["q0", "q1", "q2", "q4", "q5", "q7", "q8", "q10", "q0"]


def test_no_transitions_is_the_initial_state():
    assert state_sequence([]) == ["q0"]
    assert state_sequence([], initial="q1") == ["q1"]


def test_threat_lost_in_q1_returns_to_q0_and_repeats_are_kept_in_order():
    trs = [
        {"t": 1.0, "from": "q0", "to": "q1", "events": ["q0_threat_in_range"]},
        {"t": 1.5, "from": "q1", "to": "q0", "events": ["q1_no_threat"]},
        {"t": 2.0, "from": "q0", "to": "q1", "events": ["q0_threat_in_range"]},
    ]
    assert state_sequence(trs) == ["q0", "q1", "q0", "q1"]


def test_events_that_are_not_transitions_are_ignored():
    """An event's state comes from the transition table, not from its name's prefix."""
    trs = [{"t": 1.0, "from": "q0", "to": "q1", "events": ["safety_stop", "q3_made_up", "q0_threat_in_range"]}]
    assert state_sequence(trs) == ["q0", "q1"]
    assert event_source("safety_stop") is None and event_source("q3_made_up") is None
    assert event_source("q10_timer_done") == "q10"
    assert event_source("q2_clear_go_right") == "q2"


def test_safety_restart_into_q2_from_a_later_state():
    trs = CENTRED[:4] + [
        {"t": 11.5, "from": "q6", "to": "q2", "events": ["q6_new_threat_stop"]},
        {"t": 12.0, "from": "q2", "to": "q4", "events": ["q2_d3_lt_d1_go_left"]},
    ]
    assert state_sequence(trs) == ["q0", "q1", "q2", "q3", "q5", "q6", "q2", "q4"]


def test_a_transition_without_events_still_records_its_target():
    assert state_sequence([{"t": 0.0, "from": "q0", "to": "q1"}]) == ["q0", "q1"]


def test_first_entry_times_put_q2_at_its_transition():
    t = first_entry_times(CENTRED)
    assert t["q1"] == 10.2 and t["q2"] == 10.4 and t["q3"] == 10.4 and t["q9"] == 13.0
    assert t["q0"] == 13.8  # first *entry* (the machine starts in q0)


@pytest.mark.parametrize(
    ("trs", "expected"),
    [
        (CENTRED, {"slow_down": 10.2, "sidestep": 10.4, "pass": 11.2, "return": 13.0, "on_line": 13.8}),
        (LEFT, {"slow_down": 1.0, "sidestep": 2.0, "pass": 3.1, "return": 4.1, "on_line": 5.0}),
        (CENTRED[:2], {"slow_down": 10.2, "sidestep": 10.4, "pass": None, "return": None, "on_line": None}),
        ([], {"slow_down": None, "sidestep": None, "pass": None, "return": None, "on_line": None}),
    ],
)
def test_avoidance_timeline(trs, expected):
    assert avoidance_timeline(trs) == expected
