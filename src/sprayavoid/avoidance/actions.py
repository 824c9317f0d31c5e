"""The actions of the avoidance machine's transition table (docs/method.md §6.3).

Each action is a pure function ``action(memory, observation, config) -> memory`` applied when
its row fires (the rows are built in :mod:`sprayavoid.avoidance.table`); its name is printed in
the table's ``action`` column.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

from .machine_state import Memory, Observation

if TYPE_CHECKING:
    from .config import AvoidanceConfig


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
