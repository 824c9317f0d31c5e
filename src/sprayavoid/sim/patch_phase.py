"""The sprayer during flight and the patch phase of a run (issue 11, docs/patch.md).

:class:`SprayTracker` follows the dense log as it is written: the mission's spray command per
sample (a spray leg or its alignment, or a patch pass), the pump's state
(:class:`~sprayavoid.sim.sprayer.Sprayer`) and the live sprayed region — each finished spraying
run's swath (:func:`~sprayavoid.mission.swath.swath`, the same rule the coverage metric uses)
is merged into the region as soon as the pump stops, so the uncovered pieces are known the
moment the last line is done.

:class:`PatchPhase` then (``mission.patch = "end"``) plans the patch route over those pieces
(:func:`~sprayavoid.mission.patch.plan_patch`) and appends it to the flight's waypoints: the
same closed loop flies it (avoidance machine, obstacle memory and shield on). Patch legs are the
legs after the mission's own; the logs flag them (``patch``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..control.guidance import (
    GP_POS_TOL,
    GP_SH_LAG,
    GP_SPEED,
    GP_YAW_TOL,
    GS_DONE_T,
    GS_LEG,
    GS_PHASE,
    GS_TGT_ON,
    LT_COS,
    LT_L,
    LT_PSI,
    LT_SIN,
    PH_ALIGN,
    PH_DONE,
    leg_table,
)
from ..mission.patch import PatchPlan, plan_patch
from ..mission.swath import DEFAULT_TOLERANCE_M, swath
from ..mission.waypoints import SPRAY_PHASES, leg_flag_table, sprayer_on
from .core import L_LEG, L_X, L_Y, RC_OK
from .leg_end import frame_within, leg_progress
from .run_up import along_track_acceleration, dry_start_m
from .sprayer import Sprayer

#: alignment tolerances of the patch legs (position m, heading deg)
PATCH_POS_TOL_M = 0.25
PATCH_YAW_TOL_DEG = 5.0
#: the shield's response lag on patch legs at least this, s (its stop prediction, 0.5 s lag and
#: braking at the tilt limit, fell 0.2 m short on short connections ending toward an obstacle)
PATCH_SHIELD_LAG_S = 0.8
#: a connection between passes no longer than this is flown at the heading of the pass it leads
#: to (sideways or backwards), m: the turn to the pass is made once, at the connection's start,
#: instead of a turn to face the connection and another to the pass at its end
CRAB_MAX_M = 12.0
#: a patch connection held this long with its end within the shield's discs ends where the
#: vehicle is, and its pass is flown from there (:meth:`PatchPhase.end_held_connection`), s
PATCH_END_HELD_S = 2.0
#: the patch legs' speed limit, m/s (the passes rarely reach it; the connections end near obstacles)
PATCH_SPEED_MPS = 2.5
# dense-log columns used here (sprayavoid.sim.core.LOG_COLUMNS)


@dataclass(frozen=True)
class PatchSettings:
    """What the patch phase needs: the mode, the piece size threshold, the ideal region, the
    obstacle footprints the route keeps d_s from, d_s, the swath width and the line direction."""

    mode: str  # "off" | "end"
    min_area_m2: float
    ideal: BaseGeometry
    footprints: tuple
    safe_distance_m: float
    width_m: float
    line_direction_rad: float = 0.0
    pump_min_speed_mps: float = 0.0  # the sprayer's minimum speed (0: the paper's rule)
    pump_on_delay_s: float = 0.0
    keep_out: tuple = ()  # keep-out zones, kept d_s from like footprints
    bounds: BaseGeometry | None = None  # the field grown by half a swath: the patch stays inside


def track_acceleration(flight) -> float:
    """The guidance's along-track acceleration and braking at the flight's liquid level
    (:func:`~sprayavoid.sim.run_up.along_track_acceleration`), m/s²."""
    return along_track_acceleration(flight.gp, flight.model)


def run_up_m(flight, min_speed_mps: float, on_delay_s: float) -> float:
    """Dry start of a pass from a standstill at the flight's level (:func:`~sprayavoid.sim.run_up.dry_start_m`), m."""
    return dry_start_m(track_acceleration(flight), min_speed_mps, on_delay_s)


def hold_pass_headings(legs: np.ndarray, first_leg: int, spray, max_m: float) -> int:
    """Give each chain of connection legs (route legs ``i`` with ``spray[i]`` False, flight leg
    ``first_leg + i``) no longer than ``max_m`` the heading of the pass it leads to, in the leg
    table ``legs`` (its ``LT_PSI``, ``LT_COS``, ``LT_SIN``; the direction ``LT_UX``, ``LT_UY`` stays):
    the guidance then turns to the pass at the connection's start and flies the connection at that
    heading, and the pass starts aligned. The chains are planned d_s clear of every surveyed
    footprint and the shield keeps its clearance from everything remembered; a longer chain faces
    where it flies. Returns the number of legs changed."""
    changed, i, n = 0, 0, len(spray)
    while i < n:
        if spray[i]:
            i += 1
            continue
        j = i
        while j < n and not spray[j]:
            j += 1
        if j < n and sum(float(legs[first_leg + k, LT_L]) for k in range(i, j)) <= max_m:
            row = legs[first_leg + j]
            for k in range(i, j):
                legs[first_leg + k, LT_PSI], legs[first_leg + k, LT_COS], legs[first_leg + k, LT_SIN] = (
                    row[LT_PSI], row[LT_COS], row[LT_SIN])
                changed += 1
        i = j
    return changed


class SprayTracker:
    """Spray command, pump state and live sprayed region along the dense log."""

    def __init__(self, sprayer: Sprayer, width_m: float, spray_legs: tuple[bool, ...] | None, n_mission_legs: int):
        self.sprayer = sprayer
        self.width_m = width_m
        self.flags: list[bool] | None = None if spray_legs is None else list(spray_legs)
        self.n_mission_legs = n_mission_legs
        self.patch_flags: tuple[bool, ...] = ()  # per patch leg (legs n_mission_legs + 1 …): set_patch_flags
        self._set_flags()
        self.pump: list[np.ndarray] = []
        self.command_rows: list[np.ndarray] = []
        self.fed = 0
        self.region: BaseGeometry = Polygon()
        self._run: list[np.ndarray] = []  # the open spraying run's samples
        self._closed: list[np.ndarray] = []  # closed runs not merged into ``region`` yet

    def set_patch_flags(self, flags) -> None:
        """The sprayer flag of each patch leg (appended after the mission's legs)."""
        self.patch_flags = tuple(bool(f) for f in flags)
        self._set_flags()

    def _set_flags(self) -> None:
        # every leg's flag and their lookup table (leg_flag_table), kept: read at every tick and batch
        mission = self.flags if self.flags is not None else [True] * self.n_mission_legs
        self._flags = (*mission, *self.patch_flags)
        self._table = leg_flag_table(self._flags)

    def leg_flags(self) -> tuple[bool, ...]:
        """The sprayer flag of every leg flown: the mission's, then the patch legs'."""
        return self._flags

    def command(self, phase: int, leg: int) -> bool:
        """The spray command at a phase and leg (:func:`~sprayavoid.mission.waypoints.sprayer_on`)."""
        flags = self.leg_flags()
        return leg <= len(flags) and sprayer_on(phase, leg, flags)

    def feed(self, dense: np.ndarray) -> None:
        """Process the dense-log rows written since the last call."""
        rows = dense[self.fed :]
        self.fed = len(dense)
        if len(rows) == 0:
            return
        cmd, on, edges = self.sprayer.update_log(rows, self._table, SPRAY_PHASES)
        self.pump.append(on)
        self.command_rows.append(cmd)
        xy = rows[:, L_X:L_Y + 1]
        # split into runs; a run that ends inside this chunk is closed and merged
        bounds = [0, *edges.tolist(), len(on)]
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if on[a]:
                self._run.append(xy[a:b])
                if b < len(on):
                    self._close()
            elif self._run:
                self._close()

    def _close(self) -> None:
        if not self._run:
            return
        self._closed.append(np.vstack(self._run))
        self._run = []

    def sprayed(self) -> BaseGeometry:
        """The region sprayed so far (an open run is closed first). The closed runs are kept as
        samples and their swaths built and merged here, on demand, in one pass: a union per run
        during the flight cost more than the rest of the loop's bookkeeping."""
        self._close()
        if self._closed:
            self.region = shapely.union(self.region, swath(self._closed, self.width_m, DEFAULT_TOLERANCE_M))
            self._closed = []
        return self.region

    def pump_flags(self) -> np.ndarray:
        return np.concatenate(self.pump) if self.pump else np.zeros(0, dtype=bool)


@dataclass
class PatchPhase:
    """Plans and appends the patch route once the mission's last leg is done."""

    settings: PatchSettings
    started: bool = False
    lines_done_t: float = math.nan
    first_leg: int = -1  # index of the first patch leg in the flight's waypoints
    plan: PatchPlan | None = None
    missed_before: BaseGeometry = field(default_factory=Polygon)
    skipped_legs: int = 0

    def sprayable(self) -> BaseGeometry:
        fps = [f for f in self.settings.footprints if not f.is_empty]
        return shapely.difference(self.settings.ideal, shapely.union_all(fps)) if fps else self.settings.ideal

    def start(self, flight, tracker: SprayTracker) -> bool:
        """At mission completion: plan the patch and append it to ``flight``; True when there is
        a patch to fly (the loop carries on), False otherwise."""
        if self.started or self.settings.mode != "end":
            return False
        self.started = True
        self.lines_done_t = flight.t
        s = self.settings
        self.missed_before = shapely.difference(self.sprayable(), tracker.sprayed())
        nav = flight.nav()
        run_up = run_up_m(flight, s.pump_min_speed_mps, s.pump_on_delay_s)
        plan = plan_patch(
            self.missed_before, list(s.footprints), width_m=s.width_m, safe_distance_m=s.safe_distance_m,
            start_xy=(float(nav[0]), float(nav[1])), min_area_m2=s.min_area_m2, line_direction_rad=s.line_direction_rad,
            run_up_m=run_up, min_pass_m=2.0 * run_up + 0.5, keep_out=s.keep_out, bounds=s.bounds,
        )
        self.plan = plan
        if not plan.route:
            return False
        wp = flight.waypoints
        z = float(wp[-1, 2])
        extra = np.array([(x, y, z) for x, y in plan.route], dtype=float)
        n_old = len(wp)
        flight.waypoints = np.ascontiguousarray(np.vstack((wp, extra)))
        flight.legs = np.ascontiguousarray(leg_table(flight.waypoints))
        tracker.set_patch_flags(plan.spray)
        self.first_leg = n_old - 1  # the leg from the last mission waypoint to the route's first point
        hold_pass_headings(flight.legs, self.first_leg, plan.spray, CRAB_MAX_M)
        # patch legs are short: start them within 0.25 m and 5° (the lines keep 0.1 m and 2°)
        flight.gp[GP_POS_TOL] = max(float(flight.gp[GP_POS_TOL]), PATCH_POS_TOL_M)
        flight.gp[GP_YAW_TOL] = max(float(flight.gp[GP_YAW_TOL]), math.radians(PATCH_YAW_TOL_DEG))
        # and flown at no more than PATCH_SPEED_MPS: short legs near obstacles, a short stop at their ends
        flight.gp[GP_SPEED] = min(float(flight.gp[GP_SPEED]), PATCH_SPEED_MPS)
        flight.gp[GP_SH_LAG] = max(float(flight.gp[GP_SH_LAG]), PATCH_SHIELD_LAG_S)
        gs = flight.gs
        gs[GS_PHASE] = PH_ALIGN
        gs[GS_LEG] = self.first_leg
        gs[GS_DONE_T] = -1.0
        gs[GS_TGT_ON] = 0.0
        flight.status_code = RC_OK
        return True

    def end_held_connection(self, flight, leg: int, held_s: float, join) -> bool:
        """End a patch connection the shield has held ``PATCH_END_HELD_S`` short of its end, the end
        within what the shield keeps clear (a remembered obstacle, grown by its points' radii, reaches
        over the pass start planned d_s + margin from the true footprint): the connection ends where
        the vehicle is and the pass it leads to is flown, its start moved along it out of the discs
        (:meth:`~sprayavoid.sim.join_phase.JoinPhase.give_up_leg_end`), instead of both being given
        up after ``blocked_after_s`` (:meth:`skip_leg`). Measured (Segment 3, 3 m gap, re-flown):
        every skipped patch leg was such a connection, held 0.12–0.36 m short of its end for the
        10 s, and its pass was lost with it (five at 100 % liquid, one at 10 % and at 75 %)."""
        if held_s < PATCH_END_HELD_S or not self.is_connection(leg):
            return False
        return join.give_up_leg_end(flight, leg, flight.shield_obstacles)

    def skip_leg(self, flight, leg: int) -> bool:
        """Give up a patch leg the vehicle is held on (the shield or the join planner found no
        way): on to the next pass, or the end. False for a mission leg."""
        if not self.is_patch_leg(leg):
            return False
        self.skipped_legs += 1
        gs = flight.gs
        spray = self.plan.spray if self.plan is not None else []
        i = leg - self.first_leg  # route leg i (i = 0: from the last mission waypoint)
        j = i + 1
        if i < len(spray) and not spray[i]:  # a connection: the pass it leads to is given up too
            while j < len(spray) and not spray[j]:
                j += 1
            j += 1
        if j >= len(spray):
            gs[GS_PHASE] = PH_DONE
            gs[GS_DONE_T] = flight.t
            return True
        gs[GS_PHASE] = PH_ALIGN  # the vehicle flies to the start of route leg j (joins planned as usual)
        gs[GS_LEG] = self.first_leg + j
        gs[GS_TGT_ON] = 0.0
        return True

    def pass_view(self, frame, flight, leg: int, nav: np.ndarray, mount_forward_m: float, clearance_m: float):
        """The radar frame the avoidance machine is shown on a patch pass before it engages:
        without the targets beyond where the pass stops — its end, plus the overshoot of a stop
        begun there (the shield's lag at the current along-track speed, then braking at the
        guidance's acceleration at this level), plus ``clearance_m`` (d_s). The planner ends
        every pass d_s and a margin short of the footprints it knows and the guidance stops at
        the end, so an obstacle past it is none of the pass's business; shown, it started an
        avoidance that crawled the pass at v_A with the pump off (measured at 100 % liquid on
        Segment 3: the halves of a pass split between a pole and a box, each flown from one
        toward the other). What is nearer stays, and the shield keeps its clearance from
        everything remembered in every case. Other legs (and connections): the frame unchanged."""
        if frame is None or not frame.targets or not self.is_patch_leg(leg) or self.is_connection(leg):
            return frame
        p = leg_progress(flight, leg, nav)
        if not p.accel_mps2 > 0.0:
            return frame
        return frame_within(frame, p.remaining_m + p.stop_m() + clearance_m, mount_forward_m)

    def is_connection(self, leg: int) -> bool:
        """A patch leg that does not spray (a connection between passes)."""
        if not self.is_patch_leg(leg) or self.plan is None:
            return False
        i = leg - self.first_leg
        return i < len(self.plan.spray) and not self.plan.spray[i]

    def is_patch_leg(self, leg: int) -> bool:
        return self.first_leg >= 0 and leg >= self.first_leg

    def report(self, end_t: float, dense: np.ndarray) -> dict:
        """Patch figures for the summary (route length planned and flown, time)."""
        plan = self.plan
        flown = math.nan
        if self.first_leg >= 0 and len(dense):
            rows = dense[dense[:, L_LEG] >= self.first_leg]
            flown = float(np.hypot(*np.diff(rows[:, L_X:L_Y + 1], axis=0).T).sum()) if len(rows) > 1 else 0.0
        patch_t = None if not self.started else 0.0
        if self.first_leg >= 0:
            patch_t = (end_t - self.lines_done_t) if math.isfinite(end_t) else None
        return {
            "mode": self.settings.mode,
            "lines_time_s": self.lines_done_t if self.started else None,
            "time_s": patch_t,
            "planned_length_m": plan.length_m if plan else None,
            "length_m": flown if math.isfinite(flown) else (0.0 if self.started else None),
            "pieces": plan.pieces if plan else 0,
            "passes": len(plan.passes) if plan else 0,
            "skipped_passes": plan.skipped_passes if plan else 0,
            "skipped_legs": self.skipped_legs,
            "small_m2": plan.small_m2 if plan else None,
            "unreachable_m2": plan.unreachable_m2 if plan else None,
        }
