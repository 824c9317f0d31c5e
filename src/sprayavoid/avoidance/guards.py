"""The guards of the avoidance machine's transition table (docs/method.md §6.3).

Each guard is a small named pure function ``guard(memory, observation, config) -> bool``; its
docstring's first line is the condition printed by ``sprayavoid avoidance table``. The rows
that use them are built in :mod:`sprayavoid.avoidance.table`.

Conventions (docs/method.md §1): commands are (forward, lateral) in the heading frame, lateral positive to
the left; "right" is −y. d_b > 0: obstacle on the left.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .machine_state import Memory, Observation

if TYPE_CHECKING:
    from ..messages import RadarTarget
    from .config import AvoidanceConfig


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


#: [safety] a timer return that has carried the vehicle this far (as a fraction of d_s) past the
#: leg line ends there: the timer counts the commanded sidestep, and when the shield held or slowed
#: that sidestep the count runs long (a return flying on past the line moves sideways into what
#: only a single-point side laser watches)
OVERSHOOT_FRACTION = 0.5


def _overshot(obs: Observation, cfg: AvoidanceConfig, sign: float) -> bool:
    ct = obs.cross_track_m
    return cfg.safety_layer and ct == ct and sign * ct > OVERSHOOT_FRACTION * cfg.safe_distance_m


def q9_timer_done(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery timer: lateral timer ≤ 0 (fallback without cross-track data) [safety: or 0.5 d_s past the line]"""
    return _use_timer(obs, cfg) and (mem.offset_s >= 0.0 or _overshot(obs, cfg, 1.0))


def q9_on_line(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery position: cross-track error ≥ −recovery_tolerance_m"""
    return not _use_timer(obs, cfg) and obs.cross_track_m >= -cfg.recovery_tolerance_m


def q10_timer_done(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery timer: lateral timer ≤ 0 (fallback without cross-track data) [safety: or 0.5 d_s past the line]"""
    return _use_timer(obs, cfg) and (mem.offset_s <= 0.0 or _overshot(obs, cfg, -1.0))


def q10_on_line(mem: Memory, obs: Observation, cfg: AvoidanceConfig) -> bool:
    """recovery position: cross-track error ≤ +recovery_tolerance_m"""
    return not _use_timer(obs, cfg) and obs.cross_track_m <= cfg.recovery_tolerance_m
