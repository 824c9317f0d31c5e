"""What the avoidance machine is shown near the end of a leg (beyond the paper).

The guidance brakes every leg to a stop at its end (:func:`~sprayavoid.control.guidance.guidance_step`:
the speed profile v = √(2 a (L − s − v t_lag))), and the next leg starts from there, with a join
planned around what is remembered (:mod:`sprayavoid.sim.join_phase`). An obstacle beyond where the
leg's flight stops is none of this leg's business. The paper's machine does not know where a leg
ends: its trigger (d0 ≤ d_SD + d_S1, Eqs 17 and 22) is a distance from the vehicle, so a target
ahead past the end starts an avoidance, and the avoidance's velocity command (q1 slows to v_A and
holds it, q3–q10 sidestep, pass and return) replaces the guidance and carries the vehicle past the
leg's end at v_A. Measured on campaign fields at P_LQ 1.0 (d_SD + d_S1 ≈ 13 m): on the 3 m legs
joining two spray lines, a pole 13 m ahead started q1 at the leg's start; the vehicle crawled 11 m
past the leg's end, sidestepped, passed and returned, then flew back — ≈ 50 s of a 650 s mission,
six times in one field.

So, until an avoidance has begun, the machine is not shown the radar targets beyond the stop:

- on a mission leg, :func:`leg_end_view`: the stop is the leg's end or, when the vehicle is too fast
  to stop there, the stop from its speed (the shield's response lag, then braking at the guidance's
  acceleration at this level); targets farther ahead than the stop plus ``clearance_m`` (the
  shield's clearance plus d_s) are dropped;
- on a patch pass, :meth:`~sprayavoid.sim.patch_phase.PatchPhase.pass_view` (its planner ends every
  pass d_s and a margin short of the footprints it knows): the end plus the overshoot of a stop
  begun there, plus d_s.

Both read :func:`leg_progress` and filter with :func:`frame_within`. The obstacle memory, the
shield (in every phase, from everything remembered) and the join planner see everything.
``avoidance.leg_end_view = false`` shows the machine the whole frame (the paper).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..control.guidance import GP_SH_LAG, LT_AX, LT_AY, LT_L, LT_UX, LT_UY
from ..messages import RadarFrame
from .run_up import along_track_acceleration


class LegProgress(NamedTuple):
    """Where the vehicle is on its leg and how it can stop."""

    remaining_m: float  #: distance along the leg to its end (0 past it), m
    speed_mps: float  #: speed along the leg (0 when backing), m/s
    accel_mps2: float  #: the guidance's along-track acceleration and braking at this level, m/s²
    lag_s: float  #: the shield's response lag, s

    def stop_m(self) -> float:
        """Distance the vehicle covers before a stop begun now: lag, then braking, m."""
        v = self.speed_mps
        return v * self.lag_s + v * v / (2.0 * self.accel_mps2)


def leg_progress(flight, leg: int, nav: np.ndarray) -> LegProgress:
    """:class:`LegProgress` of the navigation estimate ``nav`` on leg ``leg`` of ``flight``."""
    lg = flight.legs[leg]
    along = (float(nav[0]) - lg[LT_AX]) * lg[LT_UX] + (float(nav[1]) - lg[LT_AY]) * lg[LT_UY]
    v = max(0.0, float(nav[3]) * lg[LT_UX] + float(nav[4]) * lg[LT_UY])
    return LegProgress(max(0.0, lg[LT_L] - along), v, along_track_acceleration(flight.gp, flight.model),
                       float(flight.gp[GP_SH_LAG]))


def frame_within(frame: RadarFrame, reach_m: float, mount_forward_m: float) -> RadarFrame:
    """``frame`` without the targets farther ahead of the drone centre than ``reach_m`` (the
    radar's targets are measured from its mount, ``mount_forward_m`` ahead of the centre)."""
    keep = tuple(tg for tg in frame.targets if tg.forward_m + mount_forward_m <= reach_m)
    return frame if len(keep) == len(frame.targets) else RadarFrame(frame.t_s, keep, frame.valid)


def leg_end_view(frame: RadarFrame | None, flight, leg: int, nav: np.ndarray, mount_forward_m: float,
                 clearance_m: float) -> RadarFrame | None:
    """The radar frame the machine is shown on mission leg ``leg`` before it engages: without the
    targets farther ahead than where the vehicle stops — the leg's end, or the stop from its
    speed (:meth:`LegProgress.stop_m`) if that is farther — plus ``clearance_m``."""
    if frame is None or not frame.targets or leg < 1:
        return frame
    p = leg_progress(flight, leg, nav)
    if not p.accel_mps2 > 0.0:
        return frame
    return frame_within(frame, max(p.remaining_m, p.stop_m()) + clearance_m, mount_forward_m)
