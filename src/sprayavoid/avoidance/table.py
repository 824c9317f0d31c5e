"""The 11-state avoidance machine as data (docs/method.md §6.3, the paper's Table 1 corrected).

States q0..q10 are :data:`STATES`; transitions are the rows of :data:`TRANSITIONS`, each a
:class:`Transition` with a name, a source state, a guard, a target state, the command issued
when it fires and an optional action on the machine's memory. Guards are small named pure
functions ``guard(memory, observation, config) -> bool``; their docstrings are the conditions
printed by ``sprayavoid avoidance table``, so the documentation is generated from this module.

Rows are evaluated in table order for the current state; the first true guard fires. q2 is
instantaneous: entering it evaluates its rows within the same step (unless the safety layer
holds it). Guards and actions read only the memory (already updated with this tick's sensor
data: timers, touched flags, the avoided obstacle's latest reading), the per-tick observation
and the configuration — see :mod:`sprayavoid.avoidance.machine`.

Conventions (docs/method.md §1): commands are (forward, lateral) in the heading frame, lateral positive to
the left; "right" is −y. d_b > 0: obstacle on the left.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal

from .machine_state import Memory, Observation

if TYPE_CHECKING:
    from ..messages import RadarTarget
    from .config import AvoidanceConfig

CommandKind = Literal["mission", "forward", "right", "left", "previous", "hover"]
Guard = Callable[["Memory", "Observation", "AvoidanceConfig"], bool]
Action = Callable[["Memory", "Observation", "AvoidanceConfig"], "Memory"]

COMMAND_TEXT: dict[str, str] = {
    "mission": "mission guidance",
    "forward": "(v_A, 0)",
    "right": "(0, −v_A)",
    "left": "(0, +v_A)",
    "previous": "previous lateral",
    "hover": "(0, 0) hover",
}


@dataclass(frozen=True)
class StateSpec:
    """One state: name, meaning, the command it issues while active, and whether it is instantaneous."""

    name: str
    meaning: str
    command_kind: CommandKind
    transient: bool = False


STATES: tuple[StateSpec, ...] = (
    StateSpec("q0", "follow the reference path", "mission"),
    StateSpec("q1", "slow down to v_A", "forward"),
    StateSpec("q2", "decide the side (instantaneous; hovers only when the safety layer holds it)", "hover", transient=True),
    StateSpec("q3", "fly right, lateral timer counts up", "right"),
    StateSpec("q4", "fly left, lateral timer counts up", "left"),
    StateSpec("q5", "keep the lateral velocity for t_TR, lateral timer counts up", "previous"),
    StateSpec("q6", "pass, obstacle on the left", "forward"),
    StateSpec("q7", "pass, obstacle on the right", "forward"),
    StateSpec("q8", "keep the forward velocity for t_TR", "forward"),
    StateSpec("q9", "return left, lateral timer counts down", "left"),
    StateSpec("q10", "return right, lateral timer counts down", "right"),
)
STATE_NAMES: tuple[str, ...] = tuple(s.name for s in STATES)
STATE_BY_NAME: dict[str, StateSpec] = {s.name: s for s in STATES}
AVOIDING_STATES = frozenset(STATE_NAMES[1:])
"""States of an ongoing avoidance (touched flags accumulate, v_A is frozen)."""
MANOEUVRE_STATES = frozenset(("q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10"))
"""q3–q10: where the safety layer watches for a new close threat."""


@dataclass(frozen=True)
class Transition:
    """One row of the transition table.

    Attributes
    ----------
    name: unique name, logged in :attr:`sprayavoid.messages.Decision.events`
    source: state the row belongs to
    guard: ``guard(memory, observation, config) -> bool``; its docstring's first line is the
        printed condition
    target: state after the row fires (equal to ``source`` for the safety layer's holds)
    command_kind: command issued when the row fires (normally the target's own command)
    action: optional ``action(memory, observation, config) -> memory`` applied when it fires
    layer: ``"paper"`` (the docs/method.md §6.3 table), ``"safety"`` (safety layer, off for strict-paper
        runs) or ``"recovery"`` (the ``position`` recovery mode)
    """

    name: str
    source: str
    guard: Guard
    target: str
    command_kind: CommandKind
    action: Action | None = None
    layer: Literal["paper", "safety", "recovery"] = "paper"

    @property
    def condition(self) -> str:
        """The guard's condition in words (its docstring's first line)."""
        doc = (self.guard.__doc__ or self.guard.__name__).strip()
        return doc.splitlines()[0].strip().rstrip(".")


# --- guards ---------------------------------------------------------------------------------
# Every guard is pure and total: it must answer for any memory/observation, including NaN
# readings (already turned into "no data" by the observation).


def sensor_loss(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """safety layer: no radar or laser data for more than sensor_loss_timeout_s"""
    return cfg.safety_layer and obs.data_lost


def new_close_threat(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """safety layer: a new threat (not an obstacle of this avoidance) with d0 < d_S1"""
    return cfg.safety_layer and obs.new_threat is not None


def safety_settling(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """safety stop: hovering for less than safety_settle_s"""
    return mem.safety_stop and mem.state_time_s < cfg.safety_settle_s


def threat_in_range(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """threat with d0 ≤ d_SD + d_S1 [+ v t_reaction] (d_SD from the current v_D and P_LQ)"""
    tg = obs.nearest
    v = obs.v_along_mps if obs.v_along_mps == obs.v_along_mps else 0.0
    return tg is not None and tg.range_m <= cfg.trigger_distance_m(obs.level, obs.v_d_mps, abs(v))


BRAKED_FRACTION = 1.15  # the forward speed must be down to this multiple of v_A before q1 ends


def _braked(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """The slowdown has reached (about) v_A, so a sidestep starts from the speed it was identified at.

    Beyond the paper (``braking_gate``): entering q3/q4 while still fast makes the vehicle coast on
    toward the obstacle. With the option off, or without a speed estimate, this is always true.
    """
    if not cfg.braking_gate or obs.v_along_mps != obs.v_along_mps:
        return True
    return obs.v_along_mps <= BRAKED_FRACTION * mem.v_a_mps




def _at_edge(tg: RadarTarget, cfg: AvoidanceConfig) -> bool:
    """[edge trigger] The threat is at the edge of the radar's FoV, about to leave it.

    Beyond the paper (``edge_trigger``): a threat beside the line (lateral offset under d_s)
    leaves the FoV at d0 ≈ |d_b| / sin φ_max and can slip past without ever reading d0 ≤ d_S1,
    so it would be passed closer than d_s without an avoidance. Such a threat is beside the
    vehicle, not ahead, so the sidestep starts without waiting for the braking gate.
    """
    return cfg.edge_trigger and abs(tg.azimuth_rad) >= cfg.half_fov_rad - cfg.fov_edge_margin_rad


def threat_within_s1(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """threat with d0 ≤ d_S1 [and braked to v_A], or [edge trigger] at the FoV edge"""
    tg = obs.nearest
    if tg is None:
        return False
    return (tg.range_m <= cfg.first_safe_distance_m and _braked(mem, obs, cfg)) or _at_edge(tg, cfg)


def no_threat(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """no threat any more (a valid radar scan with no target in the corridor [widened by a hysteresis])"""
    return obs.radar_ok and obs.nearest is None and obs.nearest_wide is None


def _front_clear(obs: Observation) -> bool:
    return not obs.hit[0] and not obs.hit[2]


def clear_obstacle_left(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S1 and S3 both read max and d_b ≥ 0 (obstacle left or centred → go right)"""
    return _front_clear(obs) and mem.avoided_lateral_m >= 0.0


def clear_obstacle_right(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S1 and S3 both read max and d_b < 0 (obstacle right → go left)"""
    return _front_clear(obs) and mem.avoided_lateral_m < 0.0


def _side_blocked(mem: Memory, obs: Observation, cfg: AvoidanceConfig, right: bool) -> bool:
    """[memory] Another remembered obstacle lies where a sidestep to this side would go: ahead
    within d_S1 + d_s (or beside, an arm's length behind) and within 2 d_s + l_DA to that side."""
    reach = 2.0 * cfg.safe_distance_m + cfg.arm_length_m
    ahead = cfg.first_safe_distance_m + cfg.safe_distance_m
    for ext in obs.remembered:
        if mem.avoided and ext.track_id == mem.avoided_id:
            continue
        if ext.forward_max_m < -cfg.arm_length_m or ext.forward_min_m > ahead:
            continue
        if right and ext.lateral_min_m < 0.0 and ext.lateral_max_m > -reach:
            return True
        if not right and ext.lateral_max_m > 0.0 and ext.lateral_min_m < reach:
            return True
    return False


def right_blocked(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[memory] another remembered obstacle blocks the right side and the left one is free (go left)"""
    return cfg.safety_layer and _side_blocked(mem, obs, cfg, True) and not _side_blocked(mem, obs, cfg, False)


def left_blocked(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[memory] another remembered obstacle blocks the left side and the right one is free (go right)"""
    return cfg.safety_layer and _side_blocked(mem, obs, cfg, False) and not _side_blocked(mem, obs, cfg, True)


def d3_ge_d1(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """otherwise d3 ≥ d1 (the left front laser is closer → go right)"""
    return not _front_clear(obs) and obs.d[2] >= obs.d[0]


def d3_lt_d1(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """otherwise d3 < d1 (the right front laser is closer → go left)"""
    return not _front_clear(obs) and obs.d[2] < obs.d[0]


STEADY_FRACTION = 0.9  # share of v_A the lateral speed must reach before q3/q4 may end


def _steady(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """The sidestep runs at (nearly) v_A, so stopping it drifts the identified d_DR.

    Beyond the paper (``steady_sidestep``): the paper's q3/q4 exits assume steady flight at v_A;
    a short sidestep stopped while still accelerating drifts less than d_DR and leaves the
    vehicle closer than d_s to a corner that was already beside the arm tip. With the option
    off, or without a lateral speed estimate, this is always true.
    """
    if not cfg.steady_sidestep or obs.v_lat_mps != obs.v_lat_mps:
        return True
    return _away_speed(mem, obs) >= STEADY_FRACTION * mem.v_a_mps


def _away_speed(mem: Memory, obs: Observation) -> float:
    """Lateral speed in the direction of the sidestep (right for q3, left for q4), m/s; a lateral
    speed the other way (a gust, the end of a previous manoeuvre) counts as negative."""
    return -obs.v_lat_mps if mem.right else obs.v_lat_mps


def _stop_keeps_d_s(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[steady sidestep] At (nearly) v_A, or stopping now still ends at least d_s beside the obstacle.

    Predicted final offset = the obstacle's smallest lateral offset + t_TR v_A (q5) + d_DR (v_lat /
    v_A)² (the braking distance grows with the square of the speed; d_DR is the identified drift
    at v_A). So a sidestep around an obstacle that is already nearly d_s aside ends early instead
    of always running up to v_A (less detour, more coverage), while a corner beside the arm tip
    still gets the full sidestep.
    """
    if _steady(mem, obs, cfg):
        return True
    tg = obs.assoc
    if tg is None or mem.v_a_mps <= 0.0:
        return False
    ratio = min(max(_away_speed(mem, obs) / mem.v_a_mps, 0.0), 1.0)
    predicted = tg.min_abs_lateral_m + mem.t_tr_s * mem.v_a_mps + cfg.drift_m * ratio * ratio
    return predicted >= cfg.safe_distance_m




def _extent_clears(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[memory] The avoided obstacle's whole remembered extent ahead ends up at least d_s aside.

    Beyond the paper: the paper's sidestep ends when the nearest return (d_b) or the front laser
    is clear, which is right for a thin pole; a wide tree or a low one that no laser sees is
    still in the way when the pass starts. With the obstacle memory, the sidestep also waits
    until the predicted final offset (the remaining lateral travel: t_TR v_A in q5 plus the
    drift d_DR (v_lat / v_A)² of the stop) puts the obstacle's nearest remembered edge on the
    passing side at least d_s away. Without a memory extent this is always true.
    """
    ext = obs.avoided_extent
    if not cfg.safety_layer or ext is None or not mem.v_a_mps > 0.0:
        return True
    v_lat = obs.v_lat_mps
    ratio = 1.0 if v_lat != v_lat else min(max(_away_speed(mem, obs) / mem.v_a_mps, 0.0), 1.0)
    delta = mem.t_tr_s * mem.v_a_mps + cfg.drift_m * ratio * ratio
    need = cfg.safe_distance_m - cfg.extent_tolerance_m
    if mem.right:
        return ext.lateral_min_m + delta >= need
    return ext.lateral_max_m - delta <= -need


def q3_corner_clear(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S1 never touched and (d_b ≥ l_DA sin α or the radar lost it) [and the stop keeps d_s] [and the extent clears]"""
    return (
        not mem.touched[0]
        and (obs.avoided_lost or mem.avoided_lateral_m >= cfg.arm_tip_lateral_m)
        and _stop_keeps_d_s(mem, obs, cfg)
        and _extent_clears(mem, obs, cfg)
    )


def s1_clear(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S1 touched and d1 = max [and at v_A] [and the remembered extent clears]"""
    return mem.touched[0] and obs.at_max[0] and _steady(mem, obs, cfg) and _extent_clears(mem, obs, cfg)


def q4_corner_clear(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S3 never touched and (−d_b ≥ l_DA sin α or the radar lost it) [and the stop keeps d_s] [and the extent clears]"""
    return (
        not mem.touched[2]
        and (obs.avoided_lost or -mem.avoided_lateral_m >= cfg.arm_tip_lateral_m)
        and _stop_keeps_d_s(mem, obs, cfg)
        and _extent_clears(mem, obs, cfg)
    )


def s3_clear(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S3 touched and d3 = max [and at v_A] [and the remembered extent clears]"""
    return mem.touched[2] and obs.at_max[2] and _steady(mem, obs, cfg) and _extent_clears(mem, obs, cfg)




def shield_holds(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[safety] the collision shield has held the vehicle still for shield_hold_s (1 s) in this state"""
    return cfg.safety_layer and obs.shield_held_s >= cfg.shield_hold_s and mem.state_time_s >= cfg.shield_hold_s


def shield_holds_with_threat(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[safety] the collision shield has held the vehicle still for shield_hold_s (1 s) while a threat is ahead (decide now)"""
    return obs.nearest is not None and shield_holds(mem, obs, cfg)


def t_tr_elapsed_went_right(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """t_TR elapsed and came from q3"""
    return mem.state_time_s >= mem.t_tr_s and mem.right


def t_tr_elapsed_went_left(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """t_TR elapsed and came from q4"""
    return mem.state_time_s >= mem.t_tr_s and not mem.right




def _not_ahead(mem: Memory, cfg: AvoidanceConfig) -> bool:
    """[safety] The avoided obstacle is beside or behind the vehicle (radar reading, dead-reckoned).

    Beyond the paper: a single spurious side-laser return (a false echo, spray drift) would
    otherwise end the pass while the obstacle is still ahead, and the return would cut into it.
    """
    return not cfg.safety_layer or max(mem.avoided_forward_m, mem.avoided_far_m) <= cfg.pass_ahead_m


def s2_passed(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S2 touched and d2 = max [and the obstacle is not ahead any more]"""
    return mem.touched[1] and obs.at_max[1] and _not_ahead(mem, cfg)


def passed_by_dead_reckoning(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """[safety] the avoided obstacle's whole known extent is d_s + l_DA behind (dead reckoning) and no side laser sees anything"""
    # Beyond the paper: an obstacle lower than the flight altitude, or beyond the laser's range,
    # never touches S2/S4 and q6/q7 would fly on forever. Once the obstacle's farthest known
    # point (its remembered outline, dead-reckoned since it was last seen) is well behind the
    # vehicle, the pass is over — but never while a side laser still returns from something
    # (a long or rotated box still beside the vehicle).
    far = max(mem.avoided_forward_m, mem.avoided_far_m)
    side_sees = obs.raw_hit[1] or obs.raw_hit[3]
    return cfg.safety_layer and not side_sees and far < -(cfg.safe_distance_m + cfg.arm_length_m)


def s4_passed(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """S4 touched and d4 = max [and the obstacle is not ahead any more]"""
    return mem.touched[3] and obs.at_max[3] and _not_ahead(mem, cfg)


def _line_is_left(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """True when the leg line is to the vehicle's left (the return goes left, q9).

    Paper flow: after q6 (sidestep right) the line is on the left. In general the signed
    lateral timer (or, in ``position`` mode, the cross-track error) tells, so that the return
    also goes the right way after a safety-layer re-decision.
    """
    ct = obs.cross_track_m
    if cfg.recovery == "position" and ct == ct and abs(ct) > cfg.recovery_tolerance_m:
        return ct < 0.0
    if mem.offset_s != 0.0:
        return mem.offset_s < 0.0
    return mem.right


def t_tr_elapsed_line_left(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """t_TR elapsed and the leg line is on the left (came from q6)"""
    return mem.state_time_s >= mem.t_tr_s and _line_is_left(mem, obs, cfg)


def t_tr_elapsed_line_right(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """t_TR elapsed and the leg line is on the right (came from q7)"""
    return mem.state_time_s >= mem.t_tr_s and not _line_is_left(mem, obs, cfg)


def _use_timer(obs: Observation, cfg: AvoidanceConfig) -> bool:
    ct = obs.cross_track_m
    return cfg.recovery == "timer" or ct != ct


def q9_timer_done(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery timer: lateral timer ≤ 0 (also the fallback without cross-track data)"""
    return _use_timer(obs, cfg) and mem.offset_s >= 0.0


def q9_on_line(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery position: cross-track error ≥ −recovery_tolerance_m"""
    return not _use_timer(obs, cfg) and obs.cross_track_m >= -cfg.recovery_tolerance_m


def q10_timer_done(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery timer: lateral timer ≤ 0 (also the fallback without cross-track data)"""
    return _use_timer(obs, cfg) and mem.offset_s <= 0.0


def q10_on_line(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery position: cross-track error ≤ +recovery_tolerance_m"""
    return not _use_timer(obs, cfg) and obs.cross_track_m <= cfg.recovery_tolerance_m


# --- actions --------------------------------------------------------------------------------


def start_avoidance(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """Freeze v_A(P_LQ) and t_TR for this avoidance; touched flags start from this tick."""
    v_a = cfg.v_a_mps(obs.level)
    return replace(
        mem,
        v_a_mps=v_a,
        t_tr_s=cfg.trigger_time_s(v_a),
        touched=obs.hit,
        offset_s=0.0,
        right=True,
        avoided=False,
        avoided_id=-1,
        avoided_lateral_m=0.0,
        avoided_forward_m=0.0,
        avoided_far_m=0.0,
        known_ids=frozenset(),
        safety_stop=False,
    )


def _avoid(mem: Memory, tg, safety_stop: bool) -> Memory:
    known = mem.known_ids | {tg.track_id} if tg.track_id >= 0 else mem.known_ids
    return replace(
        mem,
        avoided=True,
        avoided_id=tg.track_id,
        avoided_lateral_m=tg.lateral_m,
        avoided_forward_m=tg.forward_m,
        avoided_far_m=tg.far_forward_m if math.isfinite(tg.far_forward_m) else tg.forward_m,
        known_ids=known,
        safety_stop=safety_stop,
    )


def select_obstacle(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """The nearest threat becomes the avoided obstacle (its d_b decides the side)."""
    return _avoid(mem, obs.nearest, safety_stop=False)


def safety_stop(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """The new threat becomes the avoided obstacle; hover in q2, then decide again.

    The signed lateral timer is kept, so the return still ends on the original leg line. The
    touched flags restart when q2 decides (see :func:`go_right`).
    """
    return _avoid(mem, obs.new_threat, safety_stop=True)


def _go(mem: Memory, obs: Observation, right: bool) -> Memory:
    # After a safety stop the manoeuvre restarts around the new obstacle: what the lasers touched
    # before (or while hovering) belongs to the old one, so the touched flags restart from now.
    # The side lasers S2/S4 watch the avoided obstacle while passing it (q6/q7); what they saw
    # during the slowdown was something else beside the line, so they restart at the decision.
    touched = obs.hit if mem.safety_stop else (mem.touched[0], obs.hit[1], mem.touched[2], obs.hit[3])
    return replace(mem, right=right, safety_stop=False, touched=touched)


def start_pass(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """The side lasers S2/S4 watch the obstacle from now on (what they saw while sidestepping was not the pass)."""
    # A side laser touched during the sidestep (the obstacle's flank seen from behind the arm)
    # and clear again when q6/q7 starts would end the pass at once, beside a deep obstacle.
    t = mem.touched
    return replace(mem, touched=(t[0], obs.hit[1], t[2], obs.hit[3]))


def go_right(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """Remember the side: right (q3); after a safety stop, touched flags restart."""
    return _go(mem, obs, True)


def go_left(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """Remember the side: left (q4); after a safety stop, touched flags restart."""
    return _go(mem, obs, False)


def sidestep_more(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """Back to the sidestep on the same side: the front lasers' touched flags restart from now."""
    t = mem.touched
    return replace(mem, touched=(obs.hit[0], t[1], obs.hit[2], t[3]))


def switch_side(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """The sidestep is blocked on this side: go the other way (the signed timer keeps counting)."""
    t = mem.touched
    return replace(mem, right=not mem.right, touched=(obs.hit[0], t[1], obs.hit[2], t[3]))


def end_avoidance(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> Memory:
    """Back on the reference path: reset timers, touched flags and the avoided obstacle."""
    return Memory(
        state=mem.state, state_time_s=mem.state_time_s, last_t_s=mem.last_t_s, last_data_t_s=mem.last_data_t_s, hover=mem.hover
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
