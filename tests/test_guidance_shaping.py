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



@pytest.mark.parametrize(("level", "speed"), [(0.1, 0.8), (1.0, 0.8), (1.0, 0.3), (1.0, 2.5)])
def test_a_limited_request_is_reached_along_the_straight_line(level, speed):
    """When the shield limits the request (here a sidestep toward a face beside the leg, slid along
    it), the reference takes one guidance step along the straight line to the limited request — the
    path the shield's stop model assumes — at a creep as at speed, and neither axis moves away from
    it (a priority along the limiting row's normal had held, and even raised, 0.8 m/s toward another
    box while a sidestep slid along the first: a rotor 2 cm from it, campaign seed 20261251)."""
    from sprayavoid.control.cascade import C_G, C_TAN_TILT
    from sprayavoid.control.guidance import (
        GP_SHAPE_FRAC,
        GS_SH_KIND,
        GS_SH_OUT_X,
        GS_SH_OUT_Y,
        GS_VX_REF,
        GS_VY_REF,
        guidance_step,
    )

    f = Flight(default_vehicle(), level, WP, 3.5, max_time_s=60.0, shield=True)
    f.x[2] = 3.0 + f.plant[5]
    f.start_track(1)
    nav = f.nav().copy()
    nav[3], nav[4] = speed, 0.0
    f.gs[GS_VX_REF], f.gs[GS_VY_REF] = speed, 0.0
    cmd = np.array([0.3, -0.76])  # on at a creep and sidestep right (−y), toward the wall
    # a face 1.25 m off, to the right and turned 30° toward the path ahead (a disc of 1000 m whose
    # edge runs along it): inside 1.1 m + the stop, the shield slides the request along it
    n_out = np.array([0.5, -math.sqrt(3.0) / 2.0])
    on_face = nav[:2] + np.array([0.5, -1.15])
    wall = np.array([[*(on_face + 1000.0 * n_out), 1000.0 + 1.1]])
    g, tan_tilt, dt = float(f.model[C_G]), float(f.model[C_TAN_TILT]), 0.002
    before = np.array([speed, 0.0])
    guidance_step(f.t, nav, f.waypoints, f.legs, f.gp, f.gs, MODE_VELOCITY, cmd, g, tan_tilt, dt, wall)
    assert f.gs[GS_SH_KIND] != 0  # limited
    out = np.array([f.gs[GS_SH_OUT_X], f.gs[GS_SH_OUT_Y]])
    step = np.array([f.gs[GS_VX_REF], f.gs[GS_VY_REF]]) - before
    to_go = out - before
    lim = f.gp[GP_SHAPE_FRAC] * g * tan_tilt * dt
    assert np.linalg.norm(step) == pytest.approx(min(lim, np.linalg.norm(to_go)), rel=1e-9)
    assert float(step @ to_go) == pytest.approx(np.linalg.norm(step) * np.linalg.norm(to_go), rel=1e-9)
