"""Hypothesis: random perception streams (including NaN, inf, dropouts, time going backwards) and
random starting memories never crash the machine, never give NaN, and never command faster than
max(v_D, v_A)."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sprayavoid.avoidance.config import AvoidanceConfig, default_config
from sprayavoid.avoidance.machine import Memory, initial_memory, step, visited_states
from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.avoidance.table import STATE_NAMES, TRANSITION_BY_NAME
from sprayavoid.avoidance.velocity import PAPER_REFERENCE
from sprayavoid.messages import LaserFrame, Perception, RadarFrame, RadarTarget
from sprayavoid.vehicle.params import default_vehicle

V = default_vehicle()
CONFIGS = [
    default_config(),
    AvoidanceConfig.from_vehicle(V, AvoidanceOptions(recovery="position"), PAPER_REFERENCE),
    AvoidanceConfig.from_vehicle(V, AvoidanceOptions(safety_layer=False), PAPER_REFERENCE),
    AvoidanceConfig.from_vehicle(V, AvoidanceOptions(enabled=False), PAPER_REFERENCE),
    AvoidanceConfig.from_vehicle(
        V, AvoidanceOptions(safe_distance_multiplier=4.0, drift_m=1.2, corridor_half_width_m=3.0), PAPER_REFERENCE
    ),
]
V_A_MAX = max(PAPER_REFERENCE.v_a)

odd = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e9])
dist = st.one_of(st.floats(0.0, 6.0), st.just(5.0), odd)
small = st.one_of(st.floats(-3.0, 3.0), odd)


@st.composite
def targets(draw):
    rng = draw(st.one_of(st.floats(0.0, 8.0), odd))
    az = draw(st.one_of(st.floats(-0.5, 0.5), odd))
    if draw(st.booleans()) and math.isfinite(rng) and math.isfinite(az):
        lat, fwd = rng * math.sin(az), rng * math.cos(az)
        mal = abs(lat) * draw(st.floats(0.0, 1.0))
    else:
        lat, fwd, mal = draw(small), draw(st.one_of(st.floats(-1.0, 8.0), odd)), draw(small)
    return RadarTarget(rng, az, lat, fwd, mal, draw(st.integers(-1, 3)))


@st.composite
def perceptions(draw, t: float):
    rt = draw(st.one_of(st.just(t), st.floats(t - 1.0, t), odd))
    radar = RadarFrame(rt, tuple(draw(st.lists(targets(), max_size=3))), draw(st.booleans() | st.just(True)))
    mx = draw(st.sampled_from([5.0, 5.0, 5.0, math.nan, 0.0]))
    lasers = LaserFrame(
        draw(st.one_of(st.just(t), odd)), draw(dist), draw(dist), draw(dist), draw(dist), mx, draw(st.booleans() | st.just(True))
    )
    return Perception(
        t_s=t,
        radar=radar,
        lasers=lasers,
        speed_along_mps=draw(st.one_of(st.floats(-1.0, 6.0), odd)),
        liquid_level=draw(st.one_of(st.floats(-0.2, 1.2), odd)),
        mission_speed_mps=draw(st.one_of(st.floats(0.0, 6.0), odd)),
        cross_track_m=draw(st.one_of(st.floats(-3.0, 3.0), odd)),
    )


@st.composite
def streams(draw):
    n = draw(st.integers(1, 25))
    t = draw(st.floats(0.0, 100.0))
    out = []
    for _ in range(n):
        step_kind = draw(st.sampled_from(["tick", "tick", "tick", "gap", "back", "nan", "same"]))
        if step_kind == "tick":
            t += draw(st.floats(0.001, 0.2))
        elif step_kind == "gap":
            t += draw(st.floats(0.2, 5.0))
        elif step_kind == "back":
            t -= draw(st.floats(0.0, 1.0))
        if step_kind == "nan":
            p = draw(perceptions(t))
            p = Perception(math.nan, p.radar, p.lasers, p.speed_along_mps, p.liquid_level, p.mission_speed_mps, p.cross_track_m)
        else:
            p = draw(perceptions(t))
        out.append(p)
    return out


@st.composite
def memories(draw):
    if draw(st.booleans()):
        return initial_memory()
    state = draw(st.sampled_from(STATE_NAMES))
    return Memory(
        state=state,
        right=draw(st.booleans()),
        offset_s=draw(st.floats(-5.0, 5.0)),
        state_time_s=draw(st.floats(0.0, 3.0)),
        touched=tuple(draw(st.lists(st.booleans(), min_size=4, max_size=4))),
        v_a_mps=draw(st.sampled_from([*PAPER_REFERENCE.v_a, 0.0, math.nan])),
        t_tr_s=draw(st.floats(0.0, 0.2)),
        avoided=draw(st.booleans()),
        avoided_id=draw(st.integers(-1, 3)),
        avoided_lateral_m=draw(st.floats(-2.0, 2.0)),
        avoided_forward_m=draw(st.floats(0.0, 5.0)),
        known_ids=frozenset(draw(st.lists(st.integers(0, 3), max_size=3))),
        safety_stop=draw(st.booleans()),
        hover=draw(st.booleans()),
        last_t_s=draw(st.one_of(st.none(), st.floats(0.0, 100.0))),
        last_data_t_s=draw(st.one_of(st.none(), st.floats(0.0, 100.0))),
    )


def _speed_limit(p: Perception) -> float:
    v_d = abs(p.mission_speed_mps) if math.isfinite(p.mission_speed_mps) else 0.0
    return max(v_d, V_A_MAX)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mem0=memories(), stream=streams(), cfg_index=st.integers(0, len(CONFIGS) - 1))
def test_random_streams_never_crash_nan_or_overspeed(mem0, stream, cfg_index):
    cfg = CONFIGS[cfg_index]
    mem = mem0
    for p in stream:
        before = mem.state
        mem, dec = step(mem, p, cfg)
        assert dec.state in STATE_NAMES and mem.state == dec.state
        assert math.isfinite(mem.offset_s) and math.isfinite(mem.state_time_s) and mem.state_time_s >= 0.0
        for name in dec.events:
            assert name in TRANSITION_BY_NAME
        visited_states(dec, before)  # events chain from the previous state
        if dec.events:
            assert TRANSITION_BY_NAME[dec.events[0]].source == before
        if not cfg.enabled:
            assert dec.state == "q0" and dec.command is None
        if dec.command is None:
            assert dec.state == "q0"
        else:
            f, lat = dec.command.forward_mps, dec.command.lateral_mps
            assert math.isfinite(f) and math.isfinite(lat)
            speed = math.hypot(f, lat)
            assert speed <= _speed_limit(p) + 1e-9
            assert speed <= max(mem.v_a_mps, 0.0) + 1e-9 if dec.state != "q0" else speed == 0.0
        if dec.state != "q0":
            assert mem.v_a_mps > 0.0 and math.isfinite(mem.v_a_mps)


@settings(max_examples=200, deadline=None)
@given(stream=streams())
def test_from_q0_v_a_is_from_the_profile(stream):
    mem = initial_memory()
    for p in stream:
        mem, dec = step(mem, p, CONFIGS[0])
        if dec.state != "q0":
            assert PAPER_REFERENCE.v_a[0] - 1e-12 <= mem.v_a_mps <= V_A_MAX + 1e-12
