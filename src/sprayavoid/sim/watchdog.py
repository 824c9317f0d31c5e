"""Progress watchdog of the flight loop (beyond the paper): a mission that makes no progress ends
``blocked`` with a reason instead of running into its time limit.

The avoidance and the shield can hold a vehicle between obstacles that leave a gap about as wide
as the safe distance on both sides: it slides, hovers, re-plans, sidesteps back — no single hold
lasts ``blocked_after_s``, yet it goes nowhere. The watchdog measures progress as the best
along-track position reached on the current leg; when that has not grown by ``PROGRESS_M`` for
``STALL_AFTER_S`` (and the leg has not changed), the flight is stalled.
"""

from __future__ import annotations

import math

from ..control.guidance import LT_AX, LT_AY, LT_UX, LT_UY

#: progress along the current leg that resets the watchdog, m
PROGRESS_M = 1.0
#: time without that progress after which the flight is stalled, s (an avoidance at full tank
#: with shield holds takes well under a minute)
STALL_AFTER_S = 120.0


class ProgressWatchdog:
    """Best along-track position per leg and the time it was reached."""

    def __init__(self, stall_after_s: float = STALL_AFTER_S, progress_m: float = PROGRESS_M):
        self.stall_after_s = stall_after_s
        self.progress_m = progress_m
        self.reset()

    def reset(self) -> None:
        self.leg = -1
        self.best_m = -math.inf
        self.since_s = 0.0

    def stalled(self, t_s: float, leg: int, leg_row, nav) -> bool:
        """Record the along-track position of ``nav`` (x, y first, m) on ``leg`` (its leg-table
        row ``leg_row``) at ``t_s``; True when the flight has made no progress for
        ``stall_after_s``."""
        along_m = (nav[0] - leg_row[LT_AX]) * leg_row[LT_UX] + (nav[1] - leg_row[LT_AY]) * leg_row[LT_UY]
        if leg != self.leg or along_m >= self.best_m + self.progress_m:
            self.leg, self.best_m, self.since_s = leg, along_m, t_s
            return False
        return t_s - self.since_s >= self.stall_after_s
