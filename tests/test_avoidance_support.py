"""Shared helpers for the avoidance tests: perception builders and a synthetic kinematic replay.

The replay is deliberately independent of ``sprayavoid.sensors``: a point vehicle (first-order
velocity lag) flies with the machine's commands past circular poles, and the radar/laser frames
are computed here by elementary geometry (docs/method.md §4 mounting: radar at (0.2, 0), lasers at the arm
tips (±l cos α, ±l sin α)). Heading is +x, so the heading frame equals the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from sprayavoid.avoidance.config import AvoidanceConfig, default_config
from sprayavoid.avoidance.machine import Memory, initial_memory, step, visited_states
from sprayavoid.messages import Decision, LaserFrame, Perception, RadarFrame, RadarTarget

L_DA = 0.5
ALPHA = math.radians(45.0)
AX, AY = L_DA * math.cos(ALPHA), L_DA * math.sin(ALPHA)
RADAR_X = 0.2
FOV = math.radians(25.0)
RADAR_RANGE = 30.0
LASER_MAX = 5.0


# --- perception builders ---------------------------------------------------------------------


def target(range_m: float, azimuth_deg: float = 0.0, min_abs_lateral_m: float | None = None, track_id: int = 1) -> RadarTarget:
    """A radar target at range d0 and azimuth φ (positive left)."""
    az = math.radians(azimuth_deg)
    lat = range_m * math.sin(az)
    return RadarTarget(
        range_m=range_m,
        azimuth_rad=az,
        lateral_m=lat,
        forward_m=range_m * math.cos(az),
        min_abs_lateral_m=abs(lat) if min_abs_lateral_m is None else min_abs_lateral_m,
        track_id=track_id,
    )


def lasers(
    t: float = 0.0, d1: float = LASER_MAX, d2: float = LASER_MAX, d3: float = LASER_MAX, d4: float = LASER_MAX, valid: bool = True
) -> LaserFrame:
    return LaserFrame(t, d1, d2, d3, d4, LASER_MAX, valid)


def perception(
    t: float = 0.0,
    targets: tuple[RadarTarget, ...] = (),
    laser: LaserFrame | None = None,
    *,
    radar_valid: bool = True,
    level: float = 0.1,
    v_d: float = 3.5,
    speed: float = 1.0,
    cross_track: float = 0.0,
    lateral_speed: float = math.nan,
    remembered: tuple = (),
    shield_held: float = 0.0,
) -> Perception:
    return Perception(
        t_s=t,
        radar=RadarFrame(t, tuple(targets), radar_valid),
        lasers=lasers(t) if laser is None else laser,
        speed_along_mps=speed,
        liquid_level=level,
        mission_speed_mps=v_d,
        cross_track_m=cross_track,
        speed_lateral_mps=lateral_speed,
        remembered=remembered,
        shield_held_s=shield_held,
    )


def avoiding_memory(state: str, **kw) -> Memory:
    """A consistent memory in the middle of an avoidance of track 1 (v_A = 0.92 m/s at 10 %)."""
    cfg = default_config()
    v_a = 0.92
    base = dict(
        state=state,
        v_a_mps=v_a,
        t_tr_s=cfg.trigger_time_s(v_a),
        avoided=state not in ("q0", "q1"),
        avoided_id=1 if state not in ("q0", "q1") else -1,
        known_ids=frozenset({1}) if state not in ("q0", "q1") else frozenset(),
        last_t_s=0.0,
        last_data_t_s=0.0,
        # every laser returned at the previous reading too, so one reading is enough here (the
        # safety layer's two-reading confirmation is tested on its own)
        raw_hits=(True, True, True, True),
    )
    base.update(kw)
    return Memory(**base)


# --- synthetic kinematic replay -----------------------------------------------------------------


@dataclass(frozen=True)
class Pole:
    x: float
    y: float
    radius: float = 0.1
    track_id: int = 1


def radar_scan(t: float, px: float, py: float, poles: tuple[Pole, ...], with_ids: bool = True) -> RadarFrame:
    rx, ry = px + RADAR_X, py
    out = []
    for pole in poles:
        dx, dy = pole.x - rx, pole.y - ry
        dist = math.hypot(dx, dy)
        rng = max(dist - pole.radius, 0.0)
        az = math.atan2(dy, dx)
        if abs(az) > FOV or rng > RADAR_RANGE or dx <= 0.0:
            continue
        lo, hi = pole.y - py - pole.radius, pole.y - py + pole.radius
        min_abs = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
        out.append(RadarTarget(rng, az, rng * math.sin(az), rng * math.cos(az), min_abs, pole.track_id if with_ids else -1))
    return RadarFrame(t, tuple(out))


def _ray(ox: float, oy: float, ux: float, uy: float, poles: tuple[Pole, ...]) -> float:
    best = LASER_MAX
    for pole in poles:
        # distance along the unit ray (ux, uy) to the circle
        cx, cy = pole.x - ox, pole.y - oy
        along = cx * ux + cy * uy
        perp = -cx * uy + cy * ux
        if abs(perp) > pole.radius:
            continue
        d = along - math.sqrt(pole.radius**2 - perp**2)
        if 0.0 <= d < best:
            best = d
    return best


def laser_scan(t: float, px: float, py: float, poles: tuple[Pole, ...]) -> LaserFrame:
    d1 = _ray(px + AX, py + AY, 1.0, 0.0, poles)  # S1 front-left, facing forward
    d2 = _ray(px - AX, py + AY, 0.0, 1.0, poles)  # S2 back-left, facing left
    d3 = _ray(px + AX, py - AY, 1.0, 0.0, poles)  # S3 front-right, facing forward
    d4 = _ray(px - AX, py - AY, 0.0, -1.0, poles)  # S4 back-right, facing right
    return LaserFrame(t, d1, d2, d3, d4, LASER_MAX)


@dataclass
class Replay:
    states: list[str] = field(default_factory=list)  # every state entered, in order (starts with q0)
    ticks: list[tuple[float, float, float, Decision, Memory]] = field(default_factory=list)  # (t, x, y, decision, memory)
    min_clearance_m: float = math.inf  # vehicle centre to the nearest pole surface
    min_arm_tip_clearance_m: float = math.inf  # any arm tip to the nearest pole surface (< 0: collision, docs/method.md §9)

    def time_in(self, *states: str, dt: float) -> float:
        """Time the machine ended a tick in one of ``states`` (tick count × dt)."""
        return sum(dt for (_, _, _, d, _) in self.ticks if d.state in states)


def replay(
    poles: tuple[Pole, ...],
    *,
    config: AvoidanceConfig | None = None,
    start: tuple[float, float] = (-20.0, 0.0),
    v_d: float = 3.5,
    level: float = 0.1,
    dt: float = 0.02,
    tau_s: float = 0.0,
    duration_s: float = 30.0,
    with_ids: bool = True,
) -> Replay:
    """Fly a point vehicle along +x at v_D with the machine in the loop, for ``duration_s``.

    ``tau_s`` is the first-order velocity lag (0: the vehicle follows commands instantly). In
    q0 the test's guidance flies (v_D, −y) (back to the line y = 0).
    """
    cfg = default_config() if config is None else config
    mem = initial_memory()
    x, y = start
    u, v = v_d, 0.0
    out = Replay(states=["q0"])
    n = int(round(duration_s / dt))
    for k in range(n):
        t = k * dt
        p = Perception(
            t_s=t,
            radar=radar_scan(t, x, y, poles, with_ids),
            lasers=laser_scan(t, x, y, poles),
            speed_along_mps=u,
            liquid_level=level,
            mission_speed_mps=v_d,
            cross_track_m=y,
        )
        before = mem.state
        mem, dec = step(mem, p, cfg)
        out.states.extend(visited_states(dec, before))
        out.ticks.append((t, x, y, dec, mem))
        cu, cv = (v_d, max(-1.0, min(1.0, -y))) if dec.command is None else (dec.command.forward_mps, dec.command.lateral_mps)
        if tau_s > 0.0:
            a = min(1.0, dt / tau_s)
            u += (cu - u) * a
            v += (cv - v) * a
        else:
            u, v = cu, cv
        x += u * dt
        y += v * dt
        for pole in poles:
            out.min_clearance_m = min(out.min_clearance_m, math.hypot(pole.x - x, pole.y - y) - pole.radius)
            for sx, sy in ((AX, AY), (AX, -AY), (-AX, AY), (-AX, -AY)):
                tip = math.hypot(pole.x - x - sx, pole.y - y - sy) - pole.radius
                out.min_arm_tip_clearance_m = min(out.min_arm_tip_clearance_m, tip)
    return out


# --- sanity of the synthetic geometry ---------------------------------------------------------------


def test_synthetic_radar_sees_a_centred_pole_ahead():
    frame = radar_scan(0.0, -5.0, 0.0, (Pole(0.0, 0.0),))
    (tg,) = frame.targets
    assert tg.range_m == pytest.approx(5.0 - RADAR_X - 0.1)
    assert tg.lateral_m == 0.0 and tg.min_abs_lateral_m == 0.0


def test_synthetic_lasers_hit_only_what_their_ray_crosses():
    pole = (Pole(2.0, AY),)  # on the S1 ray
    f = laser_scan(0.0, 0.0, 0.0, pole)
    assert f.d1_m == pytest.approx(2.0 - AX - 0.1)
    assert f.d2_m == f.d3_m == f.d4_m == LASER_MAX
    side = laser_scan(0.0, 0.0, 0.0, (Pole(-AX, 1.0),))  # beside S2
    assert side.d2_m == pytest.approx(1.0 - AY - 0.1) and side.d4_m == LASER_MAX
