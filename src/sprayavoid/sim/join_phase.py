"""The join to the next leg, planned around remembered obstacles, flown in the alignment phase
(beyond the paper; :mod:`sprayavoid.mission.join` plans, this module keeps the plan current
and hands its via points to the guidance).
"""

from __future__ import annotations

import math

import numpy as np

from ..control.guidance import (
    GS_DONE_T,
    GS_LEG,
    GS_PHASE,
    GS_TGT_FINAL,
    GS_TGT_ON,
    GS_TGT_X,
    GS_TGT_Y,
    LT_AX,
    LT_AY,
    LT_L,
    LT_UX,
    LT_UY,
    PH_ALIGN,
    PH_DONE,
    PH_TRACK,
)
from ..mission.join import PLAN_MARGIN_M, free_leg_start, plan_join, point_free, segment_clear
from .flight import Flight

#: a via point of a planned join is reached within this distance, m
VIA_TOLERANCE_M = 0.5


class JoinPhase:
    """The join to the next leg, planned around remembered obstacles (beyond the paper).

    At a leg's alignment the loop asks for a plan once per leg: the leg start moved along the
    leg out of every disc (:func:`~sprayavoid.mission.join.free_leg_start`) and, when the
    straight way there is not clear, via points (:func:`~sprayavoid.mission.join.plan_join`).
    The guidance flies them as alignment targets (``GS_TGT_*``); a new obstacle across the
    remaining way triggers a new plan.
    """

    def __init__(self) -> None:
        self.leg = -1
        self.via: list[tuple[float, float]] = []
        self.goal: tuple[float, float] | None = None
        self.planned = 0
        self.moved = 0
        self.skipped = 0
        self.ends_given_up = 0
        self.no_path_s = 0.0
        self._last_t = None

    def update(self, flight: Flight, leg: int, nav: np.ndarray, discs: np.ndarray) -> None:
        gs = flight.gs
        pos = (float(nav[0]), float(nav[1]))
        t = flight.t
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        if leg != self.leg:
            self.leg = leg
            self.via = []
            self.no_path_s = 0.0
            self._replan(flight, pos, discs)
        elif not self.via or not segment_clear(pos, self.via[0], discs) or not self._goal_free(discs):
            self._replan(flight, pos, discs)
            if not self.via:
                self.no_path_s += dt
        if int(flight.gs[GS_LEG]) != leg:
            return  # the leg was skipped: the next one is planned at the next tick
        while len(self.via) > 1 and math.hypot(self.via[0][0] - pos[0], self.via[0][1] - pos[1]) < VIA_TOLERANCE_M:
            self.via.pop(0)
        if self.via:
            gs[GS_TGT_ON] = 1.0
            gs[GS_TGT_X], gs[GS_TGT_Y] = self.via[0]
            gs[GS_TGT_FINAL] = 1.0 if len(self.via) == 1 else 0.0
        elif self.goal is not None:
            # no way found (yet): hold where the vehicle is rather than fly straight at the goal
            gs[GS_TGT_ON] = 1.0
            gs[GS_TGT_X], gs[GS_TGT_Y] = pos
            gs[GS_TGT_FINAL] = 0.0

    def give_up_leg_end(self, flight: Flight, leg: int, discs: np.ndarray) -> bool:
        """The end of the leg (a line or a connection) the vehicle is held on lies within what the shield keeps clear
        (``discs``: its rows x, y, radius + clearance, m — a remembered obstacle, often its assumed
        unseen depth, reaches over the end): it cannot be reached, so the leg ends where the
        vehicle is, and the join to the next leg is planned as usual (its start moved out of the
        discs); after the last leg the mission ends. Returns whether it was given up (counted in
        ``ends_given_up``). Measured (safety campaign, seed 20261244): every one of six blocked
        missions examined was held by depth-prior discs over its leg's end, 1.3–2.7 m from the
        true obstacle."""
        gs = flight.gs
        if leg < 1 or int(gs[GS_PHASE]) != PH_TRACK or len(discs) == 0:
            return False
        if point_free(flight.waypoints[leg + 1], discs):  # the leg's end: its waypoint
            return False
        self.ends_given_up += 1
        if leg + 2 < len(flight.waypoints):
            gs[GS_PHASE] = PH_ALIGN
            gs[GS_LEG] = leg + 1
            gs[GS_TGT_ON] = 0.0
        else:
            gs[GS_PHASE] = PH_DONE
            gs[GS_DONE_T] = flight.t
        return True

    def note(self) -> str:
        """What the completed mission's reason adds about legs skipped and leg ends given up."""
        out = f" but {self.skipped} skipped (within an obstacle's safe distance)" if self.skipped else ""
        if self.ends_given_up:
            out += f"; {self.ends_given_up} leg end(s) given up (within a remembered obstacle's clearance)"
        return out

    def _goal_free(self, discs: np.ndarray) -> bool:
        return self.goal is not None and point_free(self.goal, discs, PLAN_MARGIN_M)

    def _replan(self, flight: Flight, pos, discs: np.ndarray) -> None:
        """Plan from ``pos`` to the leg start, moved along the leg out of every disc; a leg that
        lies wholly within obstacles' safe distance is skipped (it cannot be sprayed)."""
        leg = self.leg
        lg = flight.legs[leg]
        start = (float(lg[LT_AX]), float(lg[LT_AY]))
        goal = free_leg_start(start, (lg[LT_UX], lg[LT_UY]), float(lg[LT_L]), discs)
        if goal is None:
            self.via = []
            self.skipped += 1
            if leg + 2 < len(flight.waypoints):  # not the last leg: go on with the next one
                flight.gs[GS_LEG] = leg + 1
            else:  # the last leg: the mission ends here
                flight.gs[GS_PHASE] = PH_DONE
                flight.gs[GS_DONE_T] = flight.t
            self.goal = None
            return
        if math.hypot(goal[0] - start[0], goal[1] - start[1]) > 1e-9 and goal != self.goal:
            self.moved += 1
        self.goal = goal
        path = plan_join(pos, goal, discs)
        if path is None:
            self.via = []
            return
        if len(path) > 1:
            self.planned += 1
        self.via = path

