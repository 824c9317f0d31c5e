"""AvoidanceConfig.from_vehicle and avoidance_params."""

from __future__ import annotations

import dataclasses
import math

import pytest

from sprayavoid.avoidance.config import AvoidanceConfig, avoidance_params, default_config
from sprayavoid.avoidance.options import AvoidanceOptions
from sprayavoid.avoidance.velocity import PAPER_REFERENCE, TabulatedVelocity
from sprayavoid.errors import ConfigError
from sprayavoid.vehicle.params import default_vehicle
from sprayavoid.vehicle.tank import effective_tilt_limit_rad

V = default_vehicle()
KEYS = ("d_s_m", "d_sd_m", "d_s1_m", "d_dr_m", "d_dr_max_m", "t_tr_s", "v_a_mps", "trigger_distance_m")


def test_resolved_paper_config():
    c = default_config()
    assert c.safe_distance_m == 1.0
    assert c.first_safe_distance_m == pytest.approx(1.0 / math.tan(math.radians(25.0)))
    assert c.max_drift_m == pytest.approx(1.0 - 0.5 * math.cos(math.radians(45.0)))
    assert c.arm_tip_lateral_m == pytest.approx(0.5 * math.sin(math.radians(45.0)))
    assert c.drift_m == 0.59 and c.corridor_half_width_m == 1.0
    assert c.recovery == "timer" and c.safety_layer and c.enabled and c.sensor_loss_timeout_s == 0.5
    assert c.v_a_min_mps == 0.75 and c.velocity is PAPER_REFERENCE


@pytest.mark.parametrize("level", [0.0, 0.1, 0.5, 1.0])
def test_tilt_limit_matches_vehicle_effective_limit(level):
    assert default_config().tilt_limit_rad(level) == pytest.approx(effective_tilt_limit_rad(V, level), rel=1e-12)


def test_options_are_applied():
    opts = AvoidanceOptions(safe_distance_multiplier=4.0, drift_m=1.0, recovery="position", recovery_tolerance_m=0.1,
                            safety_layer=False, sensor_loss_timeout_s=1.5, corridor_half_width_m=2.5, enabled=False)  # fmt: skip
    c = AvoidanceConfig.from_vehicle(V, opts, PAPER_REFERENCE)
    assert c.safe_distance_m == 2.0 and c.first_safe_distance_m == pytest.approx(2.0 / math.tan(math.radians(25.0)))
    assert c.corridor_half_width_m == 2.5 and c.recovery == "position" and c.recovery_tolerance_m == 0.1
    assert not c.safety_layer and not c.enabled and c.sensor_loss_timeout_s == 1.5 and c.drift_m == 1.0


def test_radar_fov_comes_from_the_vehicle():
    wide = V.model_copy(
        update={
            "sensors": V.sensors.model_copy(
                update={"radar": V.sensors.radar.model_copy(update={"half_fov_horizontal_deg": 45.0})}
            )
        }
    )
    assert AvoidanceConfig.from_vehicle(wide).first_safe_distance_m == pytest.approx(1.0)


def test_drift_not_below_max_is_a_config_error():
    with pytest.raises(ConfigError) as exc:
        AvoidanceConfig.from_vehicle(V, AvoidanceOptions(drift_m=0.65))
    assert exc.value.field == "avoidance.drift_m" and "0.6464" in exc.value.message
    with pytest.raises(ConfigError, match="drift_m"):
        AvoidanceConfig.from_vehicle(V, AvoidanceOptions(safe_distance_multiplier=0.5, drift_m=0.1))


def test_bad_velocity_is_a_config_error():
    with pytest.raises(ConfigError, match="avoidance_velocity"):
        AvoidanceConfig.from_vehicle(V, None, lambda level: 1.0 - 2.0 * level)
    with pytest.raises(ConfigError, match="cannot evaluate"):
        AvoidanceConfig.from_vehicle(V, None, lambda level: 1 / 0)


def test_any_callable_velocity_works():
    c = AvoidanceConfig.from_vehicle(V, None, lambda level: 0.5 + level)
    assert c.v_a_mps(0.5) == 1.0 and c.v_a_min_mps == 0.5 and c.v_a_mps(math.nan) == 0.5


def test_settle_and_gate_must_be_positive():
    with pytest.raises(ConfigError, match="safety_settle_s"):
        dataclasses.replace(default_config(), safety_settle_s=0.0)
    with pytest.raises(ConfigError, match="association_gate_m"):
        dataclasses.replace(default_config(), association_gate_m=-1.0)


def test_avoidance_params_hand_values_10_percent_3_5():
    p = avoidance_params(default_config(), 0.1, 3.5)
    assert all(k in p for k in KEYS)
    assert round(p["d_s1_m"], 2) == 2.14 and round(p["d_sd_m"], 2) == 0.69 and round(p["theta_max_deg"], 1) == 42.3
    assert p["d_s_m"] == 1.0 and p["d_dr_m"] == 0.59 and round(p["d_dr_max_m"], 3) == 0.646
    assert p["v_a_mps"] == pytest.approx(0.92)
    assert p["t_tr_s"] == pytest.approx((p["d_dr_max_m"] - 0.59) / p["v_a_mps"])
    assert p["trigger_distance_m"] == pytest.approx(p["d_sd_m"] + p["d_s1_m"])
    assert all(isinstance(p[k], float) and math.isfinite(p[k]) for k in KEYS)


def test_avoidance_params_uses_the_given_velocity():
    c = AvoidanceConfig.from_vehicle(V, None, TabulatedVelocity([0.0, 1.0], [0.5, 1.5], source="mine"))
    p = avoidance_params(c, 0.5, 2.0)
    assert p["v_a_mps"] == pytest.approx(1.0) and p["v_a_source"] == "mine"


BAD_INPUT = [
    (1.3, 3.5, "liquid_level"),
    (-0.1, 3.5, "liquid_level"),
    (math.nan, 3.5, "liquid_level"),
    (0.5, -1.0, "speed"),
    (0.5, math.inf, "speed"),
]


@pytest.mark.parametrize(("level", "speed", "field"), BAD_INPUT)
def test_avoidance_params_bad_input(level, speed, field):
    with pytest.raises(ConfigError) as exc:
        avoidance_params(default_config(), level, speed)
    assert exc.value.field == field
