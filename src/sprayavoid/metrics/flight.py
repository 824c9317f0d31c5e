"""Flight metrics of docs/method.md §9 / paper Tables 4 and 6: time, lengths, altitude fall, cross-track, roll.

Definitions
-----------
- mission time: from the first sample (t = 0, takeoff start) to ``end_time_s`` (completion
  of the last leg, given by the simulation; default the last sample), s.
- actual length: 3-D length of the sampled path up to the end time, takeoff included, m.
- ideal length: the waypoint polyline's 3-D length (:attr:`Mission.ideal_length_m`), m.
- z fall: ``max(0, z_ref − z)`` while spraying, where ``z_ref`` is the current leg's reference
  altitude at the sample's along-track position. The average is over time (trapezoid rule
  over the intervals between consecutive spraying samples on a leg, so for a uniformly
  sampled log it is the sample mean up to the two ends of each run); both in cm.
- y max move: largest |cross-track distance| from the current leg's line over the samples
  that belong to a leg (``1 ≤ leg ≤ N_wp − 2``), cm.
- roll max positive / negative: the largest roll to either side over the whole flight, as
  magnitudes (both ≥ 0, like the paper's Table 4), deg.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..mission.waypoints import Mission
from .trajectory import Trajectory


@dataclass(frozen=True)
class FlightMetrics:
    """Time, length, altitude, cross-track and roll figures of one flight (units in the names)."""

    mission_time_s: float
    actual_length_m: float
    ideal_length_m: float
    increased_length_m: float
    avg_z_fall_cm: float
    max_z_fall_cm: float
    y_max_move_cm: float
    roll_max_pos_deg: float
    roll_max_neg_deg: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def path_length(pos: np.ndarray) -> float:
    """3-D length of a sampled path (N, 3), m."""
    p = np.asarray(pos, dtype=float)
    if len(p) < 2:
        return 0.0
    d = np.diff(p, axis=0)
    return float(np.sum(np.sqrt(np.einsum("ij,ij->i", d, d))))


def sample_weights(t: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Trapezoid-rule time weight of each sample, s: half of every adjacent interval.

    With ``mask``, only intervals whose both ends are in the mask count, so the weights
    integrate over the masked phase only (a masked sample with no masked neighbour weighs 0).
    """
    t = np.asarray(t, dtype=float)
    w = np.zeros_like(t)
    if len(t) < 2:
        return np.ones_like(t) if mask is None else np.asarray(mask, dtype=float)
    half = 0.5 * np.diff(t)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        half = half * (m[:-1] & m[1:])
    w[:-1] += half
    w[1:] += half
    return w


def _leg_arrays(traj: Trajectory, mission: Mission) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(valid mask, cross-track m, reference z m) per sample, from each sample's leg.

    Works on the runs of equal leg index (a handful per mission) with array slices.
    """
    n = len(traj)
    legs = mission.legs
    valid = (traj.leg >= 1) & (traj.leg <= len(legs))
    cross = np.zeros(n)
    zref = np.full(n, np.nan)
    if not legs:
        return valid, cross, zref
    bounds = np.concatenate(([0], np.flatnonzero(np.diff(traj.leg)) + 1, [n]))
    x, y = traj.pos[:, 0], traj.pos[:, 1]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        k = int(traj.leg[a])
        if not 1 <= k <= len(legs):
            continue
        leg = legs[k - 1]
        ux, uy = leg.direction_xy
        rx, ry = x[a:b] - leg.start[0], y[a:b] - leg.start[1]
        cross[a:b] = -rx * uy + ry * ux
        frac = np.clip((rx * ux + ry * uy) / leg.horizontal_length_m, 0.0, 1.0)
        zref[a:b] = leg.start[2] + frac * (leg.end[2] - leg.start[2])
    return valid, cross, zref


def z_fall_m(traj: Trajectory, mission: Mission) -> tuple[np.ndarray, np.ndarray]:
    """(fall m, mask): ``max(0, z_ref − z)`` per sample and the mask of samples it is taken over
    (spraying and on a leg)."""
    valid, _, zref = _leg_arrays(traj, mission)
    mask = valid & traj.spraying
    fall = np.zeros(len(traj))
    fall[mask] = np.maximum(0.0, zref[mask] - traj.pos[mask, 2])
    return fall, mask


def cross_track_m(traj: Trajectory, mission: Mission) -> tuple[np.ndarray, np.ndarray]:
    """(signed cross-track m, positive left of the leg; mask of samples on a leg)."""
    valid, cross, _ = _leg_arrays(traj, mission)
    return cross, valid


def flight_metrics(traj: Trajectory, mission: Mission, end_time_s: float | None = None) -> FlightMetrics:
    """Flight metrics of ``traj`` flown for ``mission``; samples after ``end_time_s`` are ignored."""
    if end_time_s is not None:
        traj = traj.until(end_time_s)
    t_end = float(traj.t[-1]) if end_time_s is None else float(end_time_s)
    mission_time = t_end - float(traj.t[0])
    actual = path_length(traj.pos)
    ideal = mission.ideal_length_m

    valid, cross, zref = _leg_arrays(traj, mission)
    fmask = valid & traj.spraying
    fall = np.zeros(len(traj))
    fall[fmask] = np.maximum(0.0, zref[fmask] - traj.pos[fmask, 2])
    if np.any(fmask):
        w = sample_weights(traj.t, fmask)
        avg = float(np.sum(w * fall) / np.sum(w)) if np.sum(w) > 0.0 else float(np.mean(fall[fmask]))
        mx = float(np.max(fall[fmask]))
    else:
        avg = mx = 0.0
    y_max = float(np.max(np.abs(cross[valid]))) if np.any(valid) else 0.0
    roll = traj.euler[:, 0]
    roll_pos = max(0.0, float(np.max(roll)))
    roll_neg = max(0.0, -float(np.min(roll)))
    return FlightMetrics(
        mission_time_s=mission_time,
        actual_length_m=actual,
        ideal_length_m=ideal,
        increased_length_m=actual - ideal,
        avg_z_fall_cm=100.0 * avg,
        max_z_fall_cm=100.0 * mx,
        y_max_move_cm=100.0 * y_max,
        roll_max_pos_deg=math.degrees(roll_pos),
        roll_max_neg_deg=math.degrees(roll_neg),
    )
