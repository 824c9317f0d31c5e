"""Rule 2 (v_A per level), the Eq 28 fit and its fallback, grid and d_DR validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sprayavoid.errors import ConfigError
from sprayavoid.sysid.identify import (
    avoidance_velocity,
    check_drift_choice,
    check_grid,
    check_speed_range,
    fit_double_exponential,
    identify,
)
from sprayavoid.sysid.profile import double_exponential

SPEEDS = (0.5, 1.0, 1.5, 2.0)
LEVELS = np.array([0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0])


# --- Rule 2 ---------------------------------------------------------------------------------
def test_v_a_interpolates_linearly_between_measured_points():
    r = avoidance_velocity(0.5, SPEEDS, [0.2, 0.4, 0.8, 1.6], d_dr_m=0.6, v_min_mps=0.3, v_max_mps=2.5)
    assert r.v_a_mps == pytest.approx(1.25)
    assert not r.clipped and r.clip_reason == "" and r.monotone


def test_v_a_below_the_first_speed_uses_the_origin():
    r = avoidance_velocity(0.0, SPEEDS, [0.8, 1.0, 1.2, 1.4], d_dr_m=0.4, v_min_mps=0.1, v_max_mps=2.5)
    assert r.v_a_mps == pytest.approx(0.25)  # on the chord from (0, 0) to (0.5, 0.8)


def test_v_a_clipped_to_v_min_is_reported():
    r = avoidance_velocity(1.0, SPEEDS, [0.8, 1.0, 1.2, 1.4], d_dr_m=0.4, v_min_mps=0.3, v_max_mps=2.5)
    assert r.v_raw_mps == pytest.approx(0.25)
    assert r.v_a_mps == 0.3 and r.clipped and r.clip_reason == "v_min"


def test_v_a_clipped_to_v_max_is_reported():
    r = avoidance_velocity(0.0, SPEEDS, [0.1, 0.2, 0.3, 0.8], d_dr_m=0.59, v_min_mps=0.3, v_max_mps=1.2)
    assert r.v_raw_mps == pytest.approx(1.5 + 0.29 / 0.5 * 0.5)
    assert r.v_a_mps == 1.2 and r.clip_reason == "v_max"


def test_v_a_beyond_the_grid_is_reported():
    r = avoidance_velocity(0.0, SPEEDS, [0.1, 0.2, 0.3, 0.4], d_dr_m=0.59, v_min_mps=0.3, v_max_mps=2.5)
    assert r.v_a_mps == 2.0 and r.clipped and r.clip_reason == "grid"


def test_non_monotone_drift_uses_the_safe_running_maximum():
    # drift dips at 1.5 m/s: a second crossing would allow 1.5+ m/s, but the safe answer is the first
    r = avoidance_velocity(0.0, SPEEDS, [0.3, 0.7, 0.5, 0.9], d_dr_m=0.59, v_min_mps=0.3, v_max_mps=2.5)
    assert not r.monotone
    assert r.v_a_mps == pytest.approx(0.5 + 0.29 / 0.4 * 0.5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.01, 3.0), min_size=4, max_size=4), st.floats(0.05, 1.0))
def test_v_a_never_has_interpolated_drift_above_d_dr(drifts, d_dr):
    r = avoidance_velocity(0.0, SPEEDS, drifts, d_dr_m=d_dr, v_min_mps=0.01, v_max_mps=5.0)
    env = np.maximum.accumulate(np.r_[0.0, drifts])
    on_curve = float(np.interp(r.v_a_mps, np.r_[0.0, SPEEDS], env))
    if r.clip_reason == "v_min":  # the configured floor overrides Rule 2 (and is reported)
        assert r.v_raw_mps < r.v_a_mps and on_curve > d_dr
        return
    assert on_curve <= d_dr + 1e-9
    # and it is the largest such speed: a little faster exceeds d_DR unless at the end of the grid
    if r.clip_reason != "grid":
        assert float(np.interp(r.v_a_mps + 1e-6, np.r_[0.0, SPEEDS], env)) > d_dr - 1e-6


# --- Eq 28 fit ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "params",
    [(0.5, 1.2, 0.9, -3.0), (1.3, -0.2, -0.6, -4.5), (0.8, 0.3, 0.4, -8.0)],
)
def test_fit_recovers_known_parameters(params):
    y = double_exponential(LEVELS, *params)
    f = fit_double_exponential(LEVELS, y)
    assert not f.fallback, f.reason
    assert f.rmse < 1e-8
    got = sorted([(f.b, f.a), (f.d, f.c)])
    want = sorted([(params[1], params[0]), (params[3], params[2])])
    for (gb, ga), (wb, wa) in zip(got, want, strict=True):
        assert gb == pytest.approx(wb, abs=1e-4)
        assert ga == pytest.approx(wa, abs=1e-4)


def test_fit_of_the_papers_v_a_is_good():
    f = fit_double_exponential(LEVELS, [0.75, 0.92, 1.10, 1.17, 1.17, 1.17, 1.17])
    assert not f.fallback and f.rmse < 0.02


def test_fit_with_noise_reports_its_rmse():
    rng = np.random.default_rng(3)
    y = double_exponential(LEVELS, 0.5, 1.2, 0.9, -3.0) + rng.normal(0, 0.005, LEVELS.size)
    f = fit_double_exponential(LEVELS, y)
    resid = double_exponential(LEVELS, f.a, f.b, f.c, f.d) - y
    assert f.rmse == pytest.approx(math.sqrt(np.mean(resid**2)))
    assert 0.0 < f.rmse < 0.01 and not f.fallback


def test_fallback_on_data_the_double_exponential_cannot_fit():
    f = fit_double_exponential(LEVELS, [1.0, 0.5, 1.0, 0.5, 1.0, 0.5, 1.0])
    assert f.fallback
    assert "RMSE" in f.reason


def test_fallback_on_too_few_levels():
    f = fit_double_exponential([0.0, 0.5, 1.0], [1.0, 1.1, 1.2])
    assert f.fallback and "fewer than" in f.reason


def test_fallback_is_used_by_the_profile(vehicle):
    """A profile whose fit is poor evaluates v_A by monotone interpolation of its table."""
    p = identify(vehicle, speeds=(0.5, 1.0, 1.5), levels=(0.0, 1.0), workers=1)
    assert p.fit.fallback
    for lv, va in zip(p.levels, p.v_a_table, strict=True):
        assert p.v_a(lv) == pytest.approx(va)
    mid = p.v_a(0.5)
    assert min(p.v_a_table) <= mid <= max(p.v_a_table)


# --- validation -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "speeds, levels, field, fragment",
    [
        ((), (0.0,), "speeds", "at least one"),
        ((-0.5, 1.0), (0.0,), "speeds", "(0, 20]"),
        ((0.0, 1.0), (0.0,), "speeds", "(0, 20]"),
        ((math.nan,), (0.0,), "speeds", "(0, 20]"),
        ((1.0, 1.0), (0.0,), "speeds", "distinct"),
        ((1.0,), (), "levels", "at least one"),
        ((1.0,), (1.3,), "levels", "[0, 1]"),
        ((1.0,), (-0.1,), "levels", "[0, 1]"),
    ],
)
def test_bad_grids_are_rejected(speeds, levels, field, fragment):
    with pytest.raises(ConfigError) as exc:
        check_grid(speeds, levels)
    assert exc.value.field == field
    assert fragment in exc.value.message


def test_grid_is_sorted():
    assert check_grid((1.0, 0.5), (1.0, 0.0)) == ((0.5, 1.0), (0.0, 1.0))


def test_d_dr_must_be_below_d_dr_max(vehicle):
    d, d_max = check_drift_choice(vehicle, 0.59, 2.0)
    assert d_max == pytest.approx(1.0 - 0.5 * math.cos(math.radians(45)))
    with pytest.raises(ConfigError) as exc:
        check_drift_choice(vehicle, 0.65, 2.0, field="--d-dr")
    assert exc.value.field == "--d-dr" and "0.6464" in exc.value.message
    # a larger safe distance allows a larger drift
    assert check_drift_choice(vehicle, 0.65, 3.0)[0] == 0.65


def test_speed_range_is_checked():
    with pytest.raises(ConfigError, match="v_min"):
        check_speed_range(0.0, 2.0)
    with pytest.raises(ConfigError) as exc:
        check_speed_range(1.0, 0.5, ("--v-min", "--v-max"))
    assert exc.value.field == "--v-max"


def test_identify_checks_before_flying(vehicle, monkeypatch):
    import sprayavoid.sysid.identify as ident

    def boom(*a, **k):
        raise AssertionError("flew before checking the inputs")

    monkeypatch.setattr(ident, "run_grid", boom)
    with pytest.raises(ConfigError):
        identify(vehicle, d_dr_m=0.7)
