"""Distance and time rules (Eqs 16–22, 29) against hand-computed values for the paper vehicle."""

from __future__ import annotations

import math

import pytest

from sprayavoid.avoidance.distances import (
    check_drift,
    first_safe_distance,
    forward_offset,
    lateral_offset,
    max_drift,
    safe_distance,
    slowdown_distance,
    slowdown_distance_for,
    trigger_time,
)
from sprayavoid.errors import ConfigError
from sprayavoid.vehicle.params import default_vehicle
from sprayavoid.vehicle.tank import effective_tilt_limit_rad, tilt_limit, tilt_limit_rad

V = default_vehicle()
A45 = math.radians(45.0)


def test_safe_distance_eq16():
    assert safe_distance(0.5, 2.0) == 1.0
    assert safe_distance(0.5, 4.0) == 2.0  # Segment 4: d_s = 2 m


def test_first_safe_distance_eq22_hand_value():
    # d_S1 = 1 / tan 25° = 2.1445 m
    assert first_safe_distance(1.0, math.radians(25.0)) == pytest.approx(2.1445, abs=5e-5)
    assert round(first_safe_distance(1.0, math.radians(25.0)), 2) == 2.14
    with pytest.raises(ValueError):
        first_safe_distance(1.0, 0.0)


def test_tilt_limit_eq18_hand_value_at_10_percent():
    # M = 23.2 kg, M g / u_Tmax = 227.36 / 529.2 = 0.42963; acos(sqrt) = 49.05°; × 20/23.2 = 42.28°
    theta = tilt_limit(20.0, 23.2, 529.2, 9.8)
    assert math.degrees(theta) == pytest.approx(42.28, abs=0.01)
    assert round(math.degrees(theta), 1) == 42.3


@pytest.mark.parametrize("level", [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0])
def test_float_tilt_limit_matches_the_vehicle_module(level):
    m = V.frame.mass_kg + V.tank.capacity_kg * level
    assert tilt_limit(V.frame.mass_kg, m, V.max_total_thrust_n, V.gravity_mps2) == pytest.approx(
        tilt_limit_rad(V, level), rel=1e-12
    )


def test_tilt_limit_cannot_hover():
    with pytest.raises(ValueError):
        tilt_limit(20.0, 60.0, 529.2, 9.8)


def test_slowdown_distance_eq17_hand_value():
    # d_SD = 3.5² / (2 · 9.8 · tan 42.28°) = 12.25 / 17.822 = 0.687 m
    assert slowdown_distance_for(V, 0.1, 3.5) == pytest.approx(0.6873, abs=1e-3)
    assert round(slowdown_distance_for(V, 0.1, 3.5), 2) == 0.69
    assert slowdown_distance(0.0, 0.5) == 0.0
    assert slowdown_distance(2.0, math.radians(45.0), 10.0) == pytest.approx(0.2)


def test_slowdown_distance_uses_the_capped_tilt():
    # empty tank: θ_max (Eq 18) = 49.05° > 45° cap → d_SD uses 45°
    assert math.degrees(tilt_limit_rad(V, 0.0)) > 45.0
    assert effective_tilt_limit_rad(V, 0.0) == pytest.approx(math.radians(45.0))
    assert slowdown_distance_for(V, 0.0, 3.5) == pytest.approx(3.5**2 / (2 * 9.8 * 1.0))
    # the paper's 10 % case is below the cap, so unchanged
    assert effective_tilt_limit_rad(V, 0.1) == tilt_limit_rad(V, 0.1)


def test_slowdown_distance_grows_with_liquid_and_speed():
    d = [slowdown_distance_for(V, p, 3.5) for p in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert d == sorted(d) and d[-1] > 3 * d[0]
    assert slowdown_distance_for(V, 0.5, 5.0) > slowdown_distance_for(V, 0.5, 2.5)


def test_max_drift_rule1_hand_value():
    # 1 − 0.5 cos 45° = 0.64645 m
    assert max_drift(1.0, 0.5, A45) == pytest.approx(0.64645, abs=1e-5)
    assert round(max_drift(1.0, 0.5, A45), 3) == 0.646


def test_trigger_time_eq29_hand_value():
    # t_TR = (0.646 − 0.59) / v_A; at 10 % v_A = 0.92 m/s → 0.0614 s
    assert trigger_time(1.0, 0.5, A45, 0.59, 0.92) == pytest.approx((0.6464466 - 0.59) / 0.92, rel=1e-6)
    assert trigger_time(1.0, 0.5, A45, 0.59, 0.92) == pytest.approx(0.06136, abs=1e-5)
    with pytest.raises(ValueError):
        trigger_time(1.0, 0.5, A45, 0.59, 0.0)


def test_check_drift_accepts_inside_and_names_field_and_range():
    assert check_drift(0.59, 0.6464) == 0.59
    for bad in (0.6464, 0.7, 0.0, -0.1, math.nan):
        with pytest.raises(ConfigError) as exc:
            check_drift(bad, 0.6464)
        assert exc.value.field == "avoidance.drift_m"
        assert "(0, 0.6464)" in str(exc.value)
    with pytest.raises(ConfigError, match="safe_distance_multiplier"):
        check_drift(0.1, -0.2)


def test_eqs_20_21_lateral_and_forward_offsets():
    assert lateral_offset(2.0, math.radians(30.0)) == pytest.approx(1.0)
    assert forward_offset(2.0, math.radians(60.0)) == pytest.approx(1.0)
    assert lateral_offset(2.0, math.radians(-30.0)) < 0.0  # negative: obstacle on the right
