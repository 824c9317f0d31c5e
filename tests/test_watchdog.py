"""Progress watchdog (sim/watchdog.py): a flight that goes nowhere ends ``blocked``."""

from __future__ import annotations

import numpy as np

from sprayavoid.control.guidance import leg_table
from sprayavoid.sim.watchdog import PROGRESS_M, ProgressWatchdog

LEGS = leg_table(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [30.0, 0.0, 3.0], [30.0, 3.0, 3.0]]))


def test_dithering_in_place_stalls_after_the_limit_and_progress_resets_it():
    wd = ProgressWatchdog(stall_after_s=60.0)
    assert not wd.stalled(0.0, 1, LEGS[1], (10.0, 0.0))
    # back and forth by less than PROGRESS_M along the leg, sideways by metres: no progress
    for i in range(1, 600):
        x = 10.0 + 0.4 * PROGRESS_M * np.sin(i)
        assert wd.stalled(0.1 * i, 1, LEGS[1], (x, 2.0 * np.cos(i))) is False
    assert wd.stalled(60.0, 1, LEGS[1], (10.2, 0.0))
    # progress along the leg restarts the clock
    assert not wd.stalled(60.1, 1, LEGS[1], (10.0 + PROGRESS_M, 0.0))
    assert not wd.stalled(119.0, 1, LEGS[1], (10.0 + PROGRESS_M, 0.0))
    assert wd.stalled(120.2, 1, LEGS[1], (10.0 + PROGRESS_M, 0.0))


def test_a_new_leg_restarts_the_clock():
    wd = ProgressWatchdog(stall_after_s=60.0)
    wd.stalled(0.0, 1, LEGS[1], (29.5, 0.0))
    assert wd.stalled(61.0, 1, LEGS[1], (29.5, 0.0))
    assert not wd.stalled(61.1, 2, LEGS[2], (30.0, 0.2))  # the connecting leg, along +y
    assert not wd.stalled(100.0, 2, LEGS[2], (30.0, 0.2 + PROGRESS_M))
