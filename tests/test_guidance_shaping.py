"""Velocity-reference shaping in the avoidance machine's mode (control/guidance.py): a hover brakes
forward and lateral speed together, a forward stop has priority over starting a sidestep, and a
lateral stop over speeding up along the leg."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sprayavoid.control.guidance import MODE_VELOCITY
from sprayavoid.sim.flight import Flight
from sprayavoid.vehicle.params import default_vehicle

WP = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [200.0, 0.0, 3.0]])


def flying(level: float, fwd: float, lat: float) -> Flight:
    """A vehicle on leg 1 (heading +x) flying steadily at (fwd, lat) in the machine's mode."""
    f = Flight(default_vehicle(), level, WP, 3.5, max_time_s=60.0)
    f.x[2] = 3.0 + f.plant[5]  # start at the line's altitude
    f.start_track(1)
    f.mode = MODE_VELOCITY
    f.cmd[:] = (fwd, lat)
    f.advance(12.0)
    return f


def speeds(f: Flight) -> tuple[float, float]:
    n = f.nav()
    return n[3], n[4]


@pytest.mark.parametrize("level", [0.1, 1.0])
def test_a_hover_brakes_both_axes_together(level):
    f = flying(level, 1.0, 1.0)
    vx0, vy0 = speeds(f)
    assert vx0 == pytest.approx(1.0, abs=0.05) and vy0 == pytest.approx(1.0, abs=0.05)
    f.cmd[:] = (0.0, 0.0)
    t_half = {}
    for _ in range(400):
        f.advance(0.01)
        vx, vy = speeds(f)
        for axis, v in (("x", vx), ("y", vy)):
            if axis not in t_half and abs(v) < 0.5:
                t_half[axis] = f.t
        if len(t_half) == 2:
            break
    # braked along the velocity vector: both halve at the same moment (lateral-first shaping
    # let the forward speed coast on for as long as the lateral stop took)
    assert abs(t_half["x"] - t_half["y"]) < 0.05


def test_a_forward_stop_comes_before_starting_a_sidestep():
    f = flying(1.0, 1.0, 0.0)
    f.cmd[:] = (0.0, -1.0)  # q2 → q3: stop forward, sidestep right
    x0 = f.nav()[0]
    t0 = f.t
    while f.t - t0 < 6.0:
        f.advance(0.01)
        if abs(speeds(f)[0]) < 0.02:
            break
    coast = f.nav()[0] - x0
    # at the tilt limit a = g tan θ_max the stop from 1 m/s takes ≈ v² / (2 a) plus the lag
    a = 9.8 * math.tan(f.model[5])
    assert coast < 1.0 / (2.0 * a) + 1.0 * 0.5
