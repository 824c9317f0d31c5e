"""The pure avoidance step: ``step(memory, perception, config) -> (memory, decision)`` (docs/method.md §6.3).

One step, in this order (:func:`_observe`, :func:`_advance`, :func:`_fire`, then the command):

1. **Observe** — turn the perception into "no data"-safe values: lasers (NaN, negative or
   invalid → no data), the nearest threat in the corridor (docs/method.md §6.2), the avoided obstacle in
   this scan (by the radar's ``track_id``, else by gating around its predicted position), a new
   close threat (safety layer), data age, liquid level and mission speed.
2. **Advance** the memory by dt = perception.t_s − memory.last_t_s, spent under the previous
   decision's command: the time in the current state (q5/q8 phase, q2 settle), the signed
   lateral timer (q3/q4/q5 count away from the line, q9/q10 back; frozen while hovering), the
   touched flags (S1..S4 read < max during this avoidance) and the avoided obstacle's latest
   reading.
3. **Transition** — the first row of :data:`~sprayavoid.avoidance.table.TRANSITIONS` for the
   current state whose guard is true fires (action, then target). q2 is instantaneous: entered
   from q1, its rows are evaluated in the same step, so a step can fire q1→q2 and q2→q3 (both are
   listed in ``decision.events``). Entered by a safety stop, q2 hovers at least until the next
   step (and for ``safety_settle_s``) before it decides again.
4. **Command** from the last fired row (or the state's own command): q0 → ``None`` (mission
   guidance), others (forward, lateral) = multiples of the v_A frozen at q1 entry.

v_A is evaluated once, at q1 entry, from the liquid level then, and kept for the whole
manoeuvre (as is t_TR): the tank drains slowly, and a v_A changing mid-manoeuvre would make the
lateral timer (time × v_A = distance) asymmetric.

No clock, no I/O, no printing: the same memory and perception always give the same result.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..messages import Decision, LaserFrame, Perception, RadarTarget, VelocityCommand
from .config import AvoidanceConfig
from .corridor import in_corridor, is_usable
from .machine_state import Memory, Observation, initial_memory  # noqa: F401 (initial_memory: the machine's API)
from .table import (
    AVOIDING_STATES,
    MANOEUVRE_STATES,
    ROWS_BY_STATE,
    STATE_BY_NAME,
    TRANSITION_BY_NAME,
)

_isfinite = math.isfinite
_INF = math.inf
_NO_HITS = (False, False, False, False)
_HOVER = VelocityCommand(0.0, 0.0)
# lateral direction of each state's command (+1 left, −1 right); q5 uses the side
_LATERAL_SIGN = {"q3": -1.0, "q4": 1.0, "q9": 1.0, "q10": -1.0}


def step(memory: Memory, perception: Perception, config: AvoidanceConfig) -> tuple[Memory, Decision]:
    """Advance the avoidance machine by one tick.

    Parameters
    ----------
    memory: the machine's memory after the previous step (start with :func:`initial_memory`)
    perception: the latest sensor frames, speeds and liquid level at ``perception.t_s``
    config: thresholds and switches (:class:`~sprayavoid.avoidance.config.AvoidanceConfig`)

    Returns
    -------
    (memory, decision): the new memory, and the decision: the state after this step, the
    velocity command in the heading frame (``None`` in q0: mission guidance in charge), the
    name of the last transition fired (or None) and every transition fired in order (events).
    """
    mem = memory
    t = perception.t_s
    last_t = mem.last_t_s
    if _isfinite(t):
        dt = t - last_t if (last_t is not None and t > last_t) else 0.0
        new_last_t = t
    else:
        dt = 0.0
        new_last_t = last_t

    if not config.enabled:  # always q0: the mission guidance flies blind
        if mem.state != "q0" or new_last_t != last_t:
            mem = Memory(last_t_s=new_last_t, last_data_t_s=mem.last_data_t_s)
        return mem, Decision("q0", None)

    state = mem.state
    obs, data_t, raw_hits, usable = _observe(mem, perception, config, state, dt)
    mem = _advance(mem, obs, perception, config, state, dt, new_last_t, data_t, raw_hits, usable)
    mem, state, kind, fired = _fire(mem, obs, config, state)
    # command: from the last fired row (or the state's own)
    hover = kind == "hover"
    if hover != mem.hover:
        mem = replace(mem, hover=hover)
    cmd = _command(kind, mem)
    return mem, Decision(state, cmd, fired[-1] if fired else None, tuple(fired))


def _observe(
    mem: Memory, perception: Perception, cfg: AvoidanceConfig, state: str, dt: float
) -> tuple[Observation, float | None, tuple[bool, bool, bool, bool], list[RadarTarget]]:
    """Step 1, observe: the perception as "no data"-safe values (:class:`Observation`), the time
    of the newest sensor data, the raw laser hits and the usable radar targets."""
    t = perception.t_s
    obs = Observation()
    obs.dt_s = dt
    radar = perception.radar
    lasers = perception.lasers
    data_t = mem.last_data_t_s
    radar_ok = radar.valid
    obs.radar_ok = radar_ok
    if radar_ok and _isfinite(radar.t_s) and (data_t is None or radar.t_s > data_t):
        data_t = radar.t_s
    data_t = _observe_lasers(obs, lasers, data_t)
    raw_hits = obs.hit
    obs.raw_hit = raw_hits
    if cfg.safety_layer and (raw_hits[0] or raw_hits[1] or raw_hits[2] or raw_hits[3]):
        # Beyond the paper: a laser return counts only when it is confirmed by the previous
        # reading too, so one spurious echo (spray, dust, a false return) can neither decide the
        # side in q2 nor mark a laser as touched. A real obstacle in a laser's beam gives returns
        # on consecutive readings.
        p = mem.raw_hits
        ok = (raw_hits[0] and p[0], raw_hits[1] and p[1], raw_hits[2] and p[2], raw_hits[3] and p[3])
        obs.hit = ok
        obs.d = tuple(obs.d[i] if ok[i] else _INF for i in range(4))
    if data_t is None and _isfinite(t):
        data_t = t  # start the sensor-loss clock at the first tick
    obs.data_lost = data_t is not None and _isfinite(t) and (t - data_t) > cfg.sensor_loss_timeout_s

    lvl = perception.liquid_level
    obs.level = (0.0 if lvl < 0.0 else 1.0 if lvl > 1.0 else lvl) if _isfinite(lvl) else math.nan
    v_d = perception.mission_speed_mps
    if not _isfinite(v_d):
        v_d = perception.speed_along_mps if _isfinite(perception.speed_along_mps) else 0.0
    obs.v_d_mps = abs(v_d)
    ct = perception.cross_track_m
    obs.cross_track_m = ct if _isfinite(ct) else math.nan
    vl = perception.speed_lateral_mps
    obs.v_lat_mps = vl if _isfinite(vl) else math.nan
    va = perception.speed_along_mps
    obs.v_along_mps = va if _isfinite(va) else math.nan
    obs.remembered = perception.remembered
    held = perception.shield_held_s
    obs.shield_held_s = held if _isfinite(held) and held > 0.0 else 0.0

    # radar: nearest threat, and the avoided obstacle in this scan
    half_width = cfg.corridor_half_width_m
    usable = [tg for tg in radar.targets if is_usable(tg)] if radar_ok else []
    nearest = None
    for tg in usable:
        if in_corridor(tg, half_width) and (nearest is None or tg.range_m < nearest.range_m):
            nearest = tg
    obs.nearest = nearest
    if cfg.safety_layer and nearest is None and state == "q1":
        # hysteresis: a threat at the corridor's edge stays one while slowing down (its smallest
        # lateral offset moves with the ray grid), so q1 does not flicker back to q0
        wide = half_width + cfg.corridor_hysteresis_m
        for tg in usable:
            if in_corridor(tg, wide) and (obs.nearest_wide is None or tg.range_m < obs.nearest_wide.range_m):
                obs.nearest_wide = tg
    else:
        obs.nearest_wide = nearest

    return obs, data_t, raw_hits, usable


def _observe_lasers(obs: Observation, lasers: LaserFrame, data_t: float | None) -> float | None:
    """The four laser readings into ``obs`` (``hit``, ``at_max``, ``d``; NaN, negative or an
    invalid frame → no data); returns the newest data time, advanced by this frame if it had any."""
    mx = lasers.max_range_m
    d1, d2, d3, d4 = lasers.d1_m, lasers.d2_m, lasers.d3_m, lasers.d4_m
    if lasers.valid and 0.0 < mx < _INF and 0.0 <= d1 < _INF and 0.0 <= d2 < _INF and 0.0 <= d3 < _INF and 0.0 <= d4 < _INF:
        # fast path: four good readings (NaN and inf fail the comparisons above)
        h1, h2, h3, h4 = d1 < mx, d2 < mx, d3 < mx, d4 < mx
        obs.hit = (h1, h2, h3, h4)
        obs.at_max = (not h1, not h2, not h3, not h4)
        obs.d = (d1 if h1 else _INF, d2 if h2 else _INF, d3 if h3 else _INF, d4 if h4 else _INF)
        if _isfinite(lasers.t_s) and (data_t is None or lasers.t_s > data_t):
            data_t = lasers.t_s
    elif lasers.valid and 0.0 < mx < _INF:
        hits = []
        at_max = []
        d = []
        any_data = False
        for r in (d1, d2, d3, d4):
            if _isfinite(r) and r >= 0.0:
                any_data = True
                h = r < mx
                hits.append(h)
                at_max.append(not h)
                d.append(r if h else _INF)
            else:
                hits.append(False)
                at_max.append(False)
                d.append(_INF)
        obs.hit = tuple(hits)
        obs.at_max = tuple(at_max)
        obs.d = tuple(d)
        if any_data and _isfinite(lasers.t_s) and (data_t is None or lasers.t_s > data_t):
            data_t = lasers.t_s
    return data_t


def _advance(
    mem: Memory, obs: Observation, perception: Perception, cfg: AvoidanceConfig, state: str, dt: float,
    new_last_t: float | None, data_t: float | None, raw_hits: tuple[bool, bool, bool, bool],
    usable: list[RadarTarget],
) -> Memory:
    """Step 2, advance the memory by dt under the previous decision's command: time in state, the
    signed lateral timer, the touched flags and the avoided obstacle's latest reading."""
    radar_ok = obs.radar_ok
    v_a = mem.v_a_mps
    if state in AVOIDING_STATES and not (v_a > 0.0 and v_a < _INF):
        v_a = cfg.v_a_min_mps  # inconsistent memory: never command a NaN or zero v_A
    hovering = mem.hover
    state_time = mem.state_time_s + (dt if (not hovering or state == "q2") else 0.0)
    offset = mem.offset_s
    if not hovering and dt > 0.0:
        sign = _LATERAL_SIGN.get(state)
        if state == "q5":
            sign = -1.0 if mem.right else 1.0
        if sign is not None:
            offset += sign * dt
    touched = mem.touched
    if state in AVOIDING_STATES:
        h = obs.hit
        if h[0] or h[1] or h[2] or h[3]:
            touched = (touched[0] or h[0], touched[1] or h[1], touched[2] or h[2], touched[3] or h[3])
    av_lat = mem.avoided_lateral_m
    av_fwd = mem.avoided_forward_m
    av_far = mem.avoided_far_m
    if mem.avoided and not radar_ok:
        va = perception.speed_along_mps
        if _isfinite(va) and dt > 0.0:
            av_fwd -= va * dt
            av_far -= va * dt
    if mem.avoided and radar_ok:
        assoc = _associate(mem, usable, perception, v_a, hovering, dt, cfg)
        obs.assoc = assoc
        if assoc is None:
            obs.avoided_lost = True
            # not seen: dead-reckon its forward distance with the vehicle's own speed along the leg
            # (the lateral reading is kept as the paper's d_b)
            va = perception.speed_along_mps
            if _isfinite(va) and dt > 0.0:
                av_fwd -= va * dt
                av_far -= va * dt
        else:
            av_lat = assoc.lateral_m
            av_fwd = assoc.forward_m
            av_far = _far(assoc)
    if cfg.safety_layer and state in MANOEUVRE_STATES and usable:
        obs.new_threat = _new_threat(mem, usable, obs.assoc, cfg)
    if mem.avoided and mem.avoided_id >= 0 and perception.remembered:
        for ext in perception.remembered:
            if ext.track_id == mem.avoided_id:
                obs.avoided_extent = ext
                if _isfinite(ext.forward_max_m):
                    av_far = ext.forward_max_m  # the memory knows it: no dead reckoning needed
                break

    mem = Memory(
        state, mem.right, offset, state_time, touched, v_a, mem.t_tr_s, mem.avoided, mem.avoided_id,
        av_lat, av_fwd, mem.known_ids, mem.safety_stop, hovering, new_last_t, data_t, raw_hits, av_far,
    )  # fmt: skip

    return mem


def _fire(mem: Memory, obs: Observation, cfg: AvoidanceConfig, state: str) -> tuple[Memory, str, str, list[str]]:
    """Step 3, fire: the first row of the current state whose guard holds fires (action, then
    target); q2 is instantaneous, so a step may chain q1 → q2 → q3/q4. Returns the memory, the
    state, the command kind of the last row fired (or of the state) and the rows fired."""
    fired: list[str] = []
    kind = STATE_BY_NAME[state].command_kind
    for _ in range(4):  # q1 → q2 → q3/q4 is the longest chain within one step
        row = None
        for r in ROWS_BY_STATE[state]:
            if r.guard(mem, obs, cfg):
                row = r
                break
        if row is None:
            break
        fired.append(row.name)
        kind = row.command_kind
        if row.action is not None:
            mem = row.action(mem, obs, cfg)
        if row.target == state:
            break
        state = row.target
        mem = replace(mem, state=state, state_time_s=0.0)
        if not STATE_BY_NAME[state].transient or row.layer != "paper":
            break  # a safety stop into q2 hovers at least this tick; q2 decides on a later one

    return mem, state, kind, fired


def _far(tg: RadarTarget) -> float:
    """The target's farthest-forward known extent from the drone centre (its nearest return
    when the radar gives no outline), m."""
    f = tg.far_forward_m
    return f if _isfinite(f) else tg.forward_m


def _command(kind: str, mem: Memory) -> VelocityCommand | None:
    if kind == "mission":
        return None
    if kind == "hover":
        return _HOVER
    v_a = mem.v_a_mps
    if kind == "forward":
        return VelocityCommand(v_a, 0.0)
    if kind == "right" or (kind == "previous" and mem.right):
        return VelocityCommand(0.0, -v_a)
    return VelocityCommand(0.0, v_a)


def _associate(
    mem: Memory, usable: list[RadarTarget], p: Perception, v_a: float, hovering: bool, dt: float, cfg: AvoidanceConfig
):
    """The avoided obstacle in this scan: same track id, or the target nearest its predicted position."""
    if mem.avoided_id >= 0:
        for tg in usable:
            if tg.track_id == mem.avoided_id:
                return tg
        return None
    # predicted position relative to the vehicle: the obstacle moves opposite to the vehicle
    fwd_speed = p.speed_along_mps if _isfinite(p.speed_along_mps) else 0.0
    lat_speed = 0.0
    if not hovering:
        sign = _LATERAL_SIGN.get(mem.state)
        if mem.state == "q5":
            sign = -1.0 if mem.right else 1.0
        if sign is not None:
            lat_speed = sign * v_a
    pred_fwd = mem.avoided_forward_m - fwd_speed * dt
    pred_lat = mem.avoided_lateral_m - lat_speed * dt
    best = None
    best_d = cfg.association_gate_m
    for tg in usable:
        dd = math.hypot(tg.forward_m - pred_fwd, tg.lateral_m - pred_lat)
        if dd <= best_d:
            best, best_d = tg, dd
    return best


def _new_threat(mem: Memory, usable: list[RadarTarget], assoc: RadarTarget | None, cfg: AvoidanceConfig):
    """Nearest threat closer than d_S1 that is not an obstacle of this avoidance, or None."""
    best = None
    d_s1 = cfg.first_safe_distance_m
    half_width = cfg.corridor_half_width_m
    known = mem.known_ids
    for tg in usable:
        if tg is assoc or tg.range_m >= d_s1 or not in_corridor(tg, half_width):
            continue
        if tg.track_id >= 0 and tg.track_id in known:
            continue
        if best is None or tg.range_m < best.range_m:
            best = tg
    return best


def visited_states(decision: Decision, before: str) -> list[str]:
    """The states entered during one step, in order (e.g. ``["q2", "q3"]`` for q1→q2→q3).

    ``before`` is the state before the step. Self-loops (holds) add nothing.
    """
    out: list[str] = []
    cur = before
    for name in decision.events:
        tgt = TRANSITION_BY_NAME[name].target
        if tgt != cur:
            out.append(tgt)
            cur = tgt
    return out
