"""The 11-state avoidance machine as data (docs/method.md §6.3, the paper's Table 1 corrected).

States q0..q10 are :data:`STATES`; transitions are the rows of :data:`TRANSITIONS`, each a
:class:`Transition` with a name, a source state, a guard, a target state, the command issued
when it fires and an optional action on the machine's memory. Guards are small named pure
functions ``guard(memory, observation, config) -> bool``; their docstrings are the conditions
printed by ``sprayavoid avoidance table``, so the documentation is generated from this module.

The table is split by responsibility: the states and the row type are in
:mod:`~sprayavoid.avoidance.table_spec`, the guards in :mod:`~sprayavoid.avoidance.guards`, the
actions in :mod:`~sprayavoid.avoidance.actions`; this module builds the rows from them, renders
them, and re-exports every name of the three, so ``sprayavoid.avoidance.table`` is the one
place to import the machine's definition from.

Rows are evaluated in table order for the current state; the first true guard fires. q2 is
instantaneous: entering it evaluates its rows within the same step (unless the safety layer
holds it). Guards and actions read only the memory (already updated with this tick's sensor
data: timers, touched flags, the avoided obstacle's latest reading), the per-tick observation
and the configuration — see :mod:`sprayavoid.avoidance.machine`.

Conventions (docs/method.md §1): commands are (forward, lateral) in the heading frame, lateral positive to
the left; "right" is −y. d_b > 0: obstacle on the left.
"""

from __future__ import annotations

from .actions import (  # noqa: F401 (re-exported: the table's public names)
    _avoid,
    _go,
    end_avoidance,
    go_left,
    go_right,
    safety_stop,
    select_obstacle,
    sidestep_more,
    start_avoidance,
    start_pass,
    switch_side,
)
from .guards import (  # noqa: F401 (re-exported: the table's public names)
    BRAKED_FRACTION,
    STEADY_FRACTION,
    _at_edge,
    _away_speed,
    _braked,
    _extent_clears,
    _front_clear,
    _line_is_left,
    _not_ahead,
    _side_blocked,
    _steady,
    _stop_keeps_d_s,
    _use_timer,
    clear_obstacle_left,
    clear_obstacle_right,
    d3_ge_d1,
    d3_lt_d1,
    left_blocked,
    new_close_threat,
    no_threat,
    passed_by_dead_reckoning,
    q3_corner_clear,
    q4_corner_clear,
    q9_on_line,
    q9_timer_done,
    q10_on_line,
    q10_timer_done,
    right_blocked,
    s1_clear,
    s2_passed,
    s3_clear,
    s4_passed,
    safety_settling,
    sensor_loss,
    shield_holds,
    shield_holds_with_threat,
    t_tr_elapsed_line_left,
    t_tr_elapsed_line_right,
    t_tr_elapsed_went_left,
    t_tr_elapsed_went_right,
    threat_in_range,
    threat_within_s1,
)
from .machine_state import Memory, Observation  # noqa: F401 (re-exported)
from .table_spec import (  # noqa: F401 (re-exported: the table's public names)
    AVOIDING_STATES,
    COMMAND_TEXT,
    MANOEUVRE_STATES,
    STATE_BY_NAME,
    STATE_NAMES,
    STATES,
    Action,
    CommandKind,
    Guard,
    StateSpec,
    Transition,
)

# --- the table ------------------------------------------------------------------------------


def _safety_rows(state: str, can_restart: bool) -> tuple[Transition, ...]:
    rows = [Transition(f"{state}_sensor_loss_hold", state, sensor_loss, state, "hover", layer="safety")]
    if can_restart:
        rows.append(Transition(f"{state}_new_threat_stop", state, new_close_threat, "q2", "hover", safety_stop, layer="safety"))
    return tuple(rows)


def _build() -> tuple[Transition, ...]:
    T = Transition
    rows: list[Transition] = []
    rows += _safety_rows("q0", False)
    rows += [T("q0_threat_in_range", "q0", threat_in_range, "q1", "forward", start_avoidance)]
    rows += _safety_rows("q1", False)
    rows += [
        T("q1_threat_within_s1", "q1", threat_within_s1, "q2", "hover", select_obstacle),
        T("q1_no_threat", "q1", no_threat, "q0", "mission", end_avoidance),
        T("q1_shield_holds_decide", "q1", shield_holds_with_threat, "q2", "hover", select_obstacle, layer="safety"),
    ]
    rows += _safety_rows("q2", False)
    rows += [
        T("q2_safety_settle", "q2", safety_settling, "q2", "hover", layer="safety"),
        T("q2_right_blocked_go_left", "q2", right_blocked, "q4", "left", go_left, layer="safety"),
        T("q2_left_blocked_go_right", "q2", left_blocked, "q3", "right", go_right, layer="safety"),
        T("q2_clear_go_right", "q2", clear_obstacle_left, "q3", "right", go_right),
        T("q2_clear_go_left", "q2", clear_obstacle_right, "q4", "left", go_left),
        T("q2_d3_ge_d1_go_right", "q2", d3_ge_d1, "q3", "right", go_right),
        T("q2_d3_lt_d1_go_left", "q2", d3_lt_d1, "q4", "left", go_left),
    ]
    rows += _safety_rows("q3", True)
    rows += [
        T("q3_corner_clear", "q3", q3_corner_clear, "q5", "previous"),
        T("q3_s1_clear", "q3", s1_clear, "q5", "previous"),
        T("q3_shield_holds_switch_side", "q3", shield_holds, "q4", "left", switch_side, layer="safety"),
    ]
    rows += _safety_rows("q4", True)
    rows += [
        T("q4_corner_clear", "q4", q4_corner_clear, "q5", "previous"),
        T("q4_s3_clear", "q4", s3_clear, "q5", "previous"),
        T("q4_shield_holds_switch_side", "q4", shield_holds, "q3", "right", switch_side, layer="safety"),
    ]
    rows += _safety_rows("q5", True)
    rows += [
        T("q5_t_tr_from_right", "q5", t_tr_elapsed_went_right, "q6", "forward", start_pass),
        T("q5_t_tr_from_left", "q5", t_tr_elapsed_went_left, "q7", "forward", start_pass),
    ]
    rows += _safety_rows("q6", True)
    rows += [
        T("q6_s2_passed", "q6", s2_passed, "q8", "forward"),
        T("q6_passed_by_dead_reckoning", "q6", passed_by_dead_reckoning, "q8", "forward", layer="safety"),
        T("q6_shield_holds_sidestep_more", "q6", shield_holds, "q3", "right", sidestep_more, layer="safety"),
    ]
    rows += _safety_rows("q7", True)
    rows += [
        T("q7_s4_passed", "q7", s4_passed, "q8", "forward"),
        T("q7_passed_by_dead_reckoning", "q7", passed_by_dead_reckoning, "q8", "forward", layer="safety"),
        T("q7_shield_holds_sidestep_more", "q7", shield_holds, "q4", "left", sidestep_more, layer="safety"),
    ]
    rows += _safety_rows("q8", True)
    rows += [
        T("q8_t_tr_return_left", "q8", t_tr_elapsed_line_left, "q9", "left"),
        T("q8_t_tr_return_right", "q8", t_tr_elapsed_line_right, "q10", "right"),
    ]
    rows += _safety_rows("q9", True)
    rows += [
        T("q9_timer_done", "q9", q9_timer_done, "q0", "mission", end_avoidance),
        T("q9_on_line", "q9", q9_on_line, "q0", "mission", end_avoidance, layer="recovery"),
        T("q9_shield_holds_resume_mission", "q9", shield_holds, "q0", "mission", end_avoidance, layer="safety"),
    ]
    rows += _safety_rows("q10", True)
    rows += [
        T("q10_timer_done", "q10", q10_timer_done, "q0", "mission", end_avoidance),
        T("q10_on_line", "q10", q10_on_line, "q0", "mission", end_avoidance, layer="recovery"),
        T("q10_shield_holds_resume_mission", "q10", shield_holds, "q0", "mission", end_avoidance, layer="safety"),
    ]
    return tuple(rows)


TRANSITIONS: tuple[Transition, ...] = _build()
"""All rows, grouped by source state in state order, evaluated in this order."""
ROWS_BY_STATE: dict[str, tuple[Transition, ...]] = {s: tuple(r for r in TRANSITIONS if r.source == s) for s in STATE_NAMES}
TRANSITION_BY_NAME: dict[str, Transition] = {r.name: r for r in TRANSITIONS}


# --- rendering (the documentation is generated from the table) ------------------------------


def _state_command_text(s: StateSpec) -> str:
    if s.transient:
        return "none of its own (hover while the safety layer holds it)"
    if s.command_kind == "previous":
        return "previous lateral: (0, −v_A) after q3, (0, +v_A) after q4"
    return COMMAND_TEXT[s.command_kind]


def _row_command_text(r: Transition) -> str:
    if STATE_BY_NAME[r.target].transient and r.target != r.source and r.layer == "paper":
        return "that of the q2 row fired in the same step"
    return COMMAND_TEXT[r.command_kind]


def render_markdown() -> str:
    """The states and the transition table as Markdown (``sprayavoid avoidance table``)."""
    lines = [
        "| state | meaning | command (forward, lateral) |",
        "|---|---|---|",
    ]
    for s in STATES:
        lines.append(f"| {s.name} | {s.meaning} | {_state_command_text(s)} |")
    lines += [
        "",
        "| # | transition | from | when | to | command | action | layer |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(TRANSITIONS, 1):
        action = r.action.__name__ if r.action is not None else ""
        lines.append(
            f"| {i} | `{r.name}` | {r.source} | {r.condition} | {r.target} | {_row_command_text(r)} | {action} | {r.layer} |"
        )
    return "\n".join(lines) + "\n"


def render_mermaid() -> str:
    """The machine as a Mermaid state diagram."""
    lines = ["stateDiagram-v2", "    [*] --> q0"]
    for r in TRANSITIONS:
        lines.append(f"    {r.source} --> {r.target}: {r.name}")
    return "\n".join(lines) + "\n"
